"""Experiment (not part of the suite): the unrolled pipeline with each part of a sample in a loop of its own
(``straight``, copper.gpu.specialise.STRAIGHT) against the same code in the phases' one loop, both forced
(whatever the race says), in one process, rounds interleaved; and whether their images are the same bits.

    python benchmarks/unrolled_loops.py SIZE CASES [FRAMES] [ROUNDS]    (CASES: row:1:off,mixed:5:on,...)
"""
import sys

import numpy as np

from copper.bench import scenes
from copper.bench.timing import time_frames
from copper.gpu import specialise
from copper.gpu.renderer import Renderer

size = tuple(int(v) for v in sys.argv[1].split("x"))
frames = int(sys.argv[3]) if len(sys.argv) > 3 else 5
rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 3
specialise.STRAIGHT_INSTRUCTIONS = specialise.MAX_INSTRUCTIONS  # (every unrolled structure gets both)
for case in sys.argv[2].split(","):
    kind, n, floor = case.split(":")
    scene = scenes.build(kind, int(n), floor == "on", size)
    renderers = {}
    for variant in specialise.UNROLLED_KINDS:
        r = Renderer()
        r.specialiser.race = lambda special, base, r=r, v=variant: r.specialiser.variant(special) in (
            v, specialise.UNROLLED)
        r.resize(size)
        r.update(scene)
        r.settle()
        assert r.specialiser.variant(r.active_pipeline()) == variant
        r.specialiser.twin(r.active_pipeline(), build=True, timeout=None)  # (its fused twin, for short frames)
        renderers[variant] = r
    a, b = (r.render(scene, size) for r in renderers.values())
    same = np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth) and np.array_equal(a.ids, b.ids)
    times = {v: [] for v in renderers}
    for i in range(rounds):
        for v in specialise.UNROLLED_KINDS[::1 if i % 2 == 0 else -1]:
            times[v].append(time_frames(renderers[v].device, renderers[v].encode, frames).median)
    ratio = np.array(times[specialise.UNROLLED]) / np.array(times[specialise.STRAIGHT])
    print(f"{case}: the same bits {same}; straight {np.median(times[specialise.STRAIGHT]):.3f} ms, phases "
          f"{np.median(times[specialise.UNROLLED]):.3f} ms, straight's speed {np.median(ratio):.2f}x "
          f"({ratio.min():.2f} to {ratio.max():.2f})", flush=True)
