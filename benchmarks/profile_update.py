"""Where Renderer.update's time goes in an edit as the modeler makes it (the edit, the update, the frame
drawn and waited for), by cProfile around the updates only: ``--edit move`` moves the bench's drag target
(by 0.1 and back), ``add`` adds a sphere at the camera's target and deletes it again."""
import argparse
import cProfile
import pstats
import time

from copper.bench import scenes
from copper.bench.edits import drag_target
from copper.gpu.device import sync
from copper.gpu.renderer import Renderer
from copper.scene import Sphere

ap = argparse.ArgumentParser()
ap.add_argument("--scene", default="clustered")
ap.add_argument("--n", type=int, default=10000)
ap.add_argument("--size", default="1920x1080")
ap.add_argument("--edit", choices=("move", "add"), default="move")
ap.add_argument("--reps", type=int, default=20)
ap.add_argument("--top", type=int, default=25)
ap.add_argument("--frames", choices=("on", "off"), default="on", help="a frame drawn after each update")
a = ap.parse_args()
size = tuple(int(v) for v in a.size.split("x"))
scene = scenes.build(a.scene, a.n, True, size)
r = Renderer()


def frame():
    enc = r.device.create_command_encoder()
    r.encode(enc)
    r.device.queue.submit([enc.finish()])
    sync(r.device)


r.resize(size)
r.update(scene)
frame()
r.settle()
target, start = drag_target(scene), drag_target(scene).position
added = []


def edit(i):
    if a.edit == "move":
        target.position = (start[0] + (0.1 if i % 2 == 0 else 0.0), *start[1:])
    elif i % 2 == 0:
        added.append(scene.add(Sphere(0.5, position=tuple(scene.camera.target))))
    else:
        scene.remove(added.pop())




def run(profile):
    spent = []
    for i in range(4 + a.reps):
        edit(i)
        t0 = time.perf_counter()
        if i >= 4 and profile:
            prof.enable()
        r.update(scene)
        prof.disable()
        spent.append(time.perf_counter() - t0)
        if a.frames == "on":
            frame()
    spent = sorted(spent[4:])
    print(f"{a.scene} {a.n} {a.edit}, frames {a.frames}: update median {spent[len(spent) // 2] * 1e3:.2f} ms"
          f"{' (profiled)' if profile else ''}, least {spent[0] * 1e3:.2f}", flush=True)


prof = cProfile.Profile()
run(False)
run(True)
pstats.Stats(prof).sort_stats("cumulative").print_stats(a.top)
pstats.Stats(prof).sort_stats("tottime").print_stats(a.top)
