"""The cost of each part of a frame (docs/shading.md): the march alone, then the normal and the shading,
the soft shadow, the ambient occlusion; each row adds one part; the last row is the resolve pass alone
(the mean of the samples, sRGB, the outline), which frames with a selection also run (the others store the
mean in the render pass). Same device, one process.
``--count``: also the primitives evaluated per pixel in each row (one frame of the counting build), so the
difference between rows is what each part evaluates. ``--cells N``: the world grid with N cells a primitive
(``copper.gpu.grid.CELLS_PER_PRIMITIVE``) instead of its default, to time a finer or coarser grid;
``--max-cells N``: at most N cells (``grid.MAX_CELLS``), which large scenes reach.
Each row is drawn by the pipeline the modeler settles on for it (``--pipeline auto``: the specialised one
where it is built and faster, as ``copper.gpu.specialise`` chooses) or by the interpreter.

    python benchmarks/shading_parts.py [--scene mixed] [--n 1000] [--size 1920x1080] [--frames 30]
        [--pipeline auto|interp] [--count] [--cells N] [--max-cells N]
"""

import argparse

from copper.bench import scenes
from copper.bench.timing import time_frames
from copper.gpu import grid
from copper.gpu.renderer import WORKGROUP, Renderer


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="mixed")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--floor", choices=("on", "off"), default="on")
    ap.add_argument("--pipeline", choices=("auto", "interp"), default="auto")
    ap.add_argument("--count", action="store_true", help="also the evaluations per pixel of each row")
    ap.add_argument("--cells", type=int, default=grid.CELLS_PER_PRIMITIVE, help="the world grid's cells a primitive")
    ap.add_argument("--max-cells", type=int, default=grid.MAX_CELLS, help="the world grid's cells at most")
    args = ap.parse_args()
    if args.cells < 1 or args.max_cells < 1:
        ap.error(f"--cells and --max-cells must be at least 1, got {args.cells} and {args.max_cells}")
    grid.CELLS_PER_PRIMITIVE, grid.MAX_CELLS = args.cells, args.max_cells
    size = tuple(int(v) for v in args.size.split("x"))
    scene = scenes.build(args.scene, args.n, args.floor == "on", size)
    full, march = Renderer(), Renderer(device=None, shade=False)
    if args.pipeline == "interp":
        full.specialiser = march.specialiser = None
    parts = [("march", march, False, 0.0), ("+ normal, shading", full, False, 0.0),
             ("+ soft shadow", full, True, 0.0), ("+ occlusion (all)", full, True, 1.0)]
    print(f"{args.scene} n={args.n} floor {args.floor} {size[0]}x{size[1]}, {args.cells} cells a primitive "
          f"(at most {args.max_cells}), {full.device.adapter.info['device']}")
    counters = {shade: Renderer(full.device, count=True, shade=shade) for shade in (False, True)} if args.count else {}
    base = None
    for name, r, shadows, ao in parts:
        scene.render.shadows, scene.render.ambient_occlusion = shadows, ao
        r.resize(size)
        r.update(scene)
        r.settle()
        drawn = r.drawn_by()
        times = time_frames(r.device, r.encode, args.frames)
        base = base or times.median
        evals = ""
        if counters:
            counts = counters[r is full].render(scene, size).depth
            evals = f", {counts.mean():6.1f} evaluations a pixel"
        print(f"{name:>20}: {times.median:8.2f} ms median ({times.method}), {times.median / base:5.2f}x the march, "
              f"drawn by {drawn or 'interp'}{evals}")

    def resolve_alone(enc, timestamp_writes=None):
        cp = enc.begin_compute_pass(**({"timestamp_writes": timestamp_writes} if timestamp_writes else {}))
        cp.set_pipeline(full.resolver)
        cp.set_bind_group(0, full._bind_group(full.resolver))
        cp.dispatch_workgroups(-(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP), 1)
        cp.end()
    times = time_frames(full.device, resolve_alone, args.frames)
    print(f"{'resolve alone':>20}: {times.median:8.2f} ms median ({times.method})")


if __name__ == "__main__":
    main()
