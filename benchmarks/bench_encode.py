"""CPU time of the full build's parts on the benchmark's scenes: the flat encoding, the world grid, the
materials and what ``incremental.prepare`` keeps for the patches (all that ``SceneBuffers.update`` does
without a patch but the uploads), optionally against another version of gpu/program.py, the two interleaved
in one process (CPU time, not wall time: on a shared machine the wall clock mostly measures the wait for a
core). Its ``median`` lines are those benchmarks/interleave.py compares between two checkouts.
Usage: python benchmarks/bench_encode.py [--scenes mixed] [--n 10000,100000] [--reps 5]
       [--against FILE]   (FILE: e.g. git show REV:src/copper/gpu/program.py > FILE)"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time

import numpy as np

from copper.bench import scenes
from copper.gpu import grid, incremental
from copper.gpu import program as current
from copper.gpu.scene_buffers import materials


def _cpu(fn, *args, **kw):
    t0 = time.process_time()
    out = fn(*args, **kw)
    return time.process_time() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", default="mixed")
    ap.add_argument("--n", default="10000,100000")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--against", default=None)
    args = ap.parse_args()
    other = None
    if args.against:
        spec = importlib.util.spec_from_file_location("copper.gpu._program_against", args.against)
        other = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = other
        spec.loader.exec_module(other)
    for kind in args.scenes.split(","):
        for n in map(int, args.n.split(",")):
            scene = scenes.build(kind, n, True, (320, 180))
            if other is not None:
                a, b = current.encode(scene, flat=True), other.encode(scene, flat=True)
                assert a.data.tobytes() == b.data.tobytes()
            times: dict[str, list[float]] = {}
            for _ in range(args.reps):
                if other is not None:
                    times.setdefault("encode against", []).append(_cpu(other.encode, scene, flat=True)[0])
                parts = {}
                parts["encode"], program = _cpu(current.encode, scene, flat=True)
                parts["grid"], cells = _cpu(grid.build, program)
                parts["materials"], _ = _cpu(materials, program)
                parts["prepare"], _ = _cpu(incremental.prepare, program, cells)
                parts["build"] = sum(parts.values())
                for name, t in parts.items():
                    times.setdefault(name, []).append(t)
                del program, cells
            for name, ts in times.items():
                print(f"{kind} n={n} {name}: median {np.median(ts) * 1e3:.1f} ms CPU (min {np.min(ts) * 1e3:.1f})",
                      flush=True)


if __name__ == "__main__":
    main()
