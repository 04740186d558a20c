"""Experiment (not part of the suite): time variants of render.wgsl side by side on one device.

Usage: python3 benchmarks/gpu_variants.py [--size 1920x1080] [--frames 30]
"""
import argparse
import os
import sys

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from copper.bench import scenes  # noqa: E402
from copper.bench.timing import time_frames  # noqa: E402
from copper.gpu import grid, shaders  # noqa: E402
from copper.gpu.renderer import Renderer  # noqa: E402

SKIP_TEST = "    if (scene_info.cull == 0u) {\n        return false;"
TESTED = "    return code == CODE_PUSH || (HINTS && code != CODE_POP);"
VARIANTS = {
    "current": [],
    "no-skip": [(SKIP_TEST, "    if (true) {\n        return false;")],
    # primitives' boxes tested too, in the grid's cell lists (before 2026-12-15)
    "test-primitives": [(TESTED, "    return code != CODE_POP;")],
    # what the private stacks' zero-initialisation costs (the benchmark's scenes nest at most STACK_4 deep)
    "stack-4": [("const STACK: i32 = 16;", "const STACK: i32 = 4;")],
    # a finer world grid (the shader as it is)
    "cells-32": [],
    # without the box floor of primitives below a non-uniform scale (FLAG_BOXED): what its test costs
    "unboxed": [("return boxed_distance(i, own_distance(i, kind, p), p);", "return own_distance(i, kind, p);")],
}
# over-relaxed sphere tracing (Keinert et al. 2014): march steps of 1.2 d, back to the plain step where the
# stride's sphere and the last one part (lavapipe's counts: 12 % fewer march steps, 4 % fewer evaluations)
MARCH_HIT = """            if (march_hits(d, t, steps, t_end, pixel_angle, size)) {"""
MARCH_ON = """            } else {
                t += d;
                missed = t > t_end || steps >= params.max_steps;
            }"""
VARIANTS["relaxed"] = [
    ("    var missed = t > t_end;\n", "    var missed = t > t_end;\n    var omega = 1.2;\n    var stride = 0.0;\n"
     "    var prev_d = 0.0;\n"),
    (MARCH_HIT, """            if (d + prev_d < stride) {
                t += prev_d - stride;
                stride = 0.0;
                omega = 1.0;
            } else if (march_hits(d, t, steps, t_end, pixel_angle, size)) {"""),
    (MARCH_ON, """            } else {
                stride = select(d, omega * d, t + omega * d <= t_end);
                prev_d = d;
                t += stride;
                missed = t > t_end || steps >= params.max_steps;
            }"""),
]
# shadow rays past what reach() keeps: where the scene is d > 2 reach away, every point of the next d -
# reach is at least reach away and darkens nothing, so the step may be that long instead of reach
VARIANTS["shadow-far"] = [("    (*sh).t += clamp(near, 0.02 * reach(), reach());",
                           "    (*sh).t += max(clamp(near, 0.02 * reach(), reach()), d - reach());")]
CELLS = {"cells-32": 32}  # grid.CELLS_PER_PRIMITIVE for a variant
DEFAULT_CELLS = grid.CELLS_PER_PRIMITIVE
STACK_4 = 3


def renderer(edits, count=False):
    r = Renderer(accelerate=True, count=count)
    r.specialiser = None  # (every variant interprets: a specialised pipeline would not be the variant)
    code = shaders.source("render.wgsl")
    for a, b in edits:
        assert a in code, a
        code = code.replace(a, b)
    m = r.device.create_shader_module(code=code)
    r.pipeline = r.device.create_compute_pipeline(layout="auto", compute={
        "module": m, "entry_point": "render",
        "constants": {**r.scene.constants, "COUNT_EVALUATIONS": float(count)}})
    return r


def _depth(node) -> int:
    kids = getattr(node, "children", None)
    return 1 + max((_depth(c) for c in kids), default=0) if kids is not None else 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--cases", default="row:200,mixed:1000,clustered:1000,mixed:10000")
    ap.add_argument("--variants", default=",".join(VARIANTS), help="which of VARIANTS to time")
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    cases = [(c.split(":")[0], int(c.split(":")[1])) for c in a.cases.split(",")]
    rs = {name: renderer(VARIANTS[name]) for name in a.variants.split(",")}
    for kind, n in cases:
        scene = scenes.build(kind, n, True, size)
        depth = max(_depth(scene.root) - 1, 0)  # the root group is not pushed
        assert depth <= STACK_4, f"{kind} {n} nests {depth} deep: stack-4 would not hold it"
        line = [f"{kind:>9} {n:>6}"]
        for name, r in rs.items():
            grid.CELLS_PER_PRIMITIVE = CELLS.get(name, DEFAULT_CELLS)
            r.resize(size)
            r.update(scene)
            t = time_frames(r.device, lambda e, tw, r=r: r.encode(e, tw), a.frames)
            rc = renderer(VARIANTS[name], count=True)
            evals = rc.render(scene, size).depth.mean()
            grid.CELLS_PER_PRIMITIVE = DEFAULT_CELLS
            line.append(f"{name} {t.median:8.3f} ms ({t.method}) {evals:6.1f} ev/px")
        print("  ".join(line), flush=True)


if __name__ == "__main__":
    main()
