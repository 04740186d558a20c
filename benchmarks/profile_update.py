"""Where Renderer.update's time goes in an edit as the modeler makes it (the edit, the update, the frame
drawn and waited for), by cProfile around the updates only: the bench's edit sequence
(``copper.bench.edits.edit_steps``), its moves alone (``--edit move``) or its adds and deletes (``add``);
the first four are not counted."""
import argparse
import cProfile
import pstats
import time

from copper.bench import scenes
from copper.bench.edits import edit_steps
from copper.gpu.device import sync
from copper.gpu.renderer import Renderer

ap = argparse.ArgumentParser()
ap.add_argument("--scene", default="clustered")
ap.add_argument("--n", type=int, default=10000)
ap.add_argument("--size", default="1920x1080")
ap.add_argument("--edit", choices=("move", "add"), default="move")
ap.add_argument("--reps", type=int, default=20)
ap.add_argument("--top", type=int, default=25)
ap.add_argument("--frames", choices=("on", "off"), default="on", help="a frame drawn after each update")
a = ap.parse_args()
KINDS = {"move": ("move",), "add": ("add", "delete")}  # (edit_steps' kinds each --edit times)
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


def run(profile):
    spent = []
    for kind, edit in edit_steps(r, scene, 4 + a.reps):
        if kind not in KINDS[a.edit]:
            continue
        edit()
        t0 = time.perf_counter()
        if profile and len(spent) >= 4:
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
