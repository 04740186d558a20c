"""A 1,000,000-copy grid (one node with a repetition modifier) against the mixed scene of 1000, in one renderer,
interleaved; the primitives each evaluates per pixel (the counting build); then the export of a 10000-copy
grid (issue 12).

    python benchmarks/bench_repeat.py [WIDTHxHEIGHT] [FRAMES]
"""

import sys
import time

import copper
from copper.bench import scenes
from copper.bench.timing import time_frames
from copper.gpu.renderer import Renderer

size = tuple(int(v) for v in sys.argv[1].split("x")) if len(sys.argv) > 1 else (1920, 1080)
frames = int(sys.argv[2]) if len(sys.argv) > 2 else 50
r = Renderer()
mixed = scenes.build("mixed", 1000, True, size)
grid = copper.sphere(0.3, name="ball").repeated(count=(1000, 1, 1000), spacing=(1.0, 0, 1.0)).translated(0, 0.3, 0)
rep = copper.Scene.of(grid)
copper.frame_camera(rep, size)
rep.camera.pitch, rep.camera.distance = 25.0, 60.0
rep.camera.target = (0.0, 0.0, 0.0)
rows = (("mixed 1000", mixed), ("1M-copy grid", rep), ("mixed 1000 again", mixed), ("1M-copy grid again", rep))
for name, scene in rows:
    r.resize(size)
    r.update(scene)
    r.settle()
    t = time_frames(r.device, r.encode, frames)
    device = r.device.adapter.info["device"]
    print(f"{name:>20}: {t.median:8.2f} ms median ({t.method}) at {size[0]}x{size[1]}, {device}")
counter = Renderer(r.device, count=True)
for name, scene in rows[:2]:
    print(f"{name:>20}: {counter.render(scene, size).depth.mean():8.2f} primitives evaluated per pixel")
t0 = time.perf_counter()
m = copper.mesh(copper.sphere(0.3).repeated(count=(100, 1, 100), spacing=(1.0, 0, 1.0)), resolution=512)
took = time.perf_counter() - t0
print(f"export of a 10000-copy grid at 512: {len(m.faces)} faces, watertight {m.is_watertight}, {took:.1f} s")
