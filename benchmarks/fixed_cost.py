"""A frame's fixed cost (issue 18): Copper against the seed-compute mode and the original's shader on small
scenes, the modes interleaved round by round in one process, each round timed as `copper bench` times a
row (copper.bench.timing: GPU timestamps around the pass where the adapter has them, else the wall clock).

    python benchmarks/fixed_cost.py [--sizes 640x360,1280x800] [--cases row:1:off,row:1:on]
        [--modes copper,seed-compute,original] [--rounds 5] [--frames 5]

A mode copper:fused or copper:split forces Copper's frame to one fused pass or to the plain pass and the
listed tiles (copper alone: its measured choice); copper:generic builds no narrowed kinds pipeline
(copper.gpu.specialise.NARROW: what drew before it). The ratios are to the first copper mode named.
A case is scene:N:floor. Per mode: the median over rounds of each round's median frame (ms), the least and
the most of those, and Copper's ratio to each other mode within each round (median, least, most). Copper's
own parts, where its renderer has them: the plain pass alone (the sky and the floor, every pixel) and the
tiles that need the scene alone.
"""

import argparse

import numpy as np

from copper.bench import scenes
from copper.bench.modes import make
from copper.bench.timing import time_frames
from copper.gpu.renderer import WORKGROUP


def parts(renderer, size):
    """Copper's passes one at a time, as encode functions (where this renderer has them)."""
    if not hasattr(renderer, "plain_pipeline"):
        return {}
    groups = (-(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP), 1)
    n = groups[0] * groups[1]

    def plain(enc, timestamp_writes=None):
        enc.clear_buffer(renderer.tiles, 0, 4 * (n + 3))
        cp = enc.begin_compute_pass(**({"timestamp_writes": timestamp_writes} if timestamp_writes else {}))
        plain = renderer.plain_pipeline()
        cp.set_pipeline(plain)
        cp.set_bind_group(0, renderer._bind_group(plain))
        cp.dispatch_workgroups(*groups)
        cp.end()

    def listed(enc, timestamp_writes=None):  # after a plain pass, the list stays what it made
        pipeline = renderer.active_pipeline()
        cp = enc.begin_compute_pass(**({"timestamp_writes": timestamp_writes} if timestamp_writes else {}))
        cp.set_pipeline(pipeline)
        cp.set_bind_group(0, renderer._bind_group(pipeline))
        cp.dispatch_workgroups_indirect(renderer.tiles, 4 * (n + 1))
        cp.end()
    return {"plain pass": plain, "listed tiles": listed}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="640x360,1280x800")
    ap.add_argument("--cases", default="row:1:off,row:1:on")
    ap.add_argument("--modes", default="copper,seed-compute,original")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=5)
    a = ap.parse_args()
    names = a.modes.split(",")
    modes = {name: make(name.split(":")[0], None) for name in names}
    for name, mode in modes.items():  # copper:fused and copper:split force a frame's passes
        if name.endswith(("fused", "split")):
            mode.renderer.fused = name.split(":")[1] == "fused"
        elif name == "copper:generic":  # no narrowed kinds pipeline (scene.wgsl's UNIONS and TRANSLATED)
            mode.renderer.specialiser.narrow = False
    device = next(iter(modes.values())).renderer.device
    print(f"device: {device.adapter.info['device']}; rounds {a.rounds} x {a.frames} frames")
    for size in (tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")):
        for case in a.cases.split(","):
            kind, n, floor = case.split(":")
            scene = scenes.build(kind, int(n), floor == "on", size)
            encodes = {}
            for name, mode in modes.items():
                mode.prepare(scene, size)
                encodes[name] = mode.encode
            drawn = None
            ref = next((name for name in modes if name.startswith("copper")), None)  # the ratios' reference
            if ref is not None:
                r = modes[ref].renderer
                drawn = r.drawn_by()
                encodes.update(parts(r, size))
            times = {name: [] for name in encodes}
            methods = set()
            for i in range(a.rounds):
                order = list(encodes) if i % 2 == 0 else list(reversed(encodes))
                for name in order:
                    t = time_frames(device, encodes[name], a.frames)
                    times[name].append(t.median)
                    methods.add(t.method)
            print(f"\n{kind} n={n} floor {floor} {size[0]}x{size[1]} (copper drawn by {drawn}; "
                  f"{', '.join(sorted(methods))})")
            for name, ms in times.items():
                ms = np.array(ms)
                line = f"  {name:>22}: {np.median(ms):8.3f} ms (least {ms.min():8.3f}, most {ms.max():8.3f})"
                if ref is not None and name in modes and name != ref:
                    ratio = ms / np.array(times[ref])  # > 1: copper is faster
                    line += (f"   {ref} {np.median(ratio):5.2f}x its speed "
                             f"(rounds {ratio.min():.2f} to {ratio.max():.2f})")
                print(line)


if __name__ == "__main__":
    main()
