"""The tiles' cones (render.wgsl's `cones`) on their own: a frame with them, their pass alone, a frame
without them, interleaved, GPU timestamps (ms, medians)."""
import argparse

from copper.bench import scenes
from copper.bench.timing import time_frames
from copper.gpu.renderer import WORKGROUP, Renderer

ap = argparse.ArgumentParser()
ap.add_argument("--cases", default="mixed:1000,clustered:10000,row:200")
ap.add_argument("--size", default="1920x1080")
ap.add_argument("--frames", type=int, default=50)
ap.add_argument("--rounds", type=int, default=2)
a = ap.parse_args()
size = tuple(int(v) for v in a.size.split("x"))
for case in a.cases.split(","):
    kind, n = case.split(":")
    scene = scenes.build(kind, int(n), True, size)
    on, off = Renderer(cones=True), Renderer(device=None, cones=False)
    for r in (on, off):
        r.resize(size)
        r.update(scene)
        r.settle()
        r.update(scene)

    def cones_alone(enc, ts):
        cp = enc.begin_compute_pass(**({"timestamp_writes": ts} if ts else {}))
        cp.set_pipeline(on.cone_pipeline())
        cp.set_bind_group(0, on._bind_group(on._coner))
        cols, rows = -(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP)
        cp.dispatch_workgroups(-(-cols // WORKGROUP), -(-rows // WORKGROUP), 1)
        cp.end()
    for i in range(a.rounds):
        t = {name: time_frames(r.device, f, a.frames).median for name, r, f in (
            ("with cones", on, on.encode), ("cones alone", on, cones_alone), ("without", off, off.encode))}
        print(f"{kind} {n} round {i}: " + ", ".join(f"{k} {v:.3f}" for k, v in t.items()), on.drawn_by(), flush=True)
