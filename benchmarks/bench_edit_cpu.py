"""The CPU side of an edit's latency, as `copper bench` measures edits (copper.bench.edits): per edit kind the
scene's own call (``Scene.add``, ``Scene.remove``, a field assignment) and ``Renderer.update`` (change
detection, the patch of the instructions and the grid, the uploads), each followed by a frame that is not
timed here (at a small size, so that a software driver's frame stays short). The sequence is the bench's:
a full build, then a move, an add and a delete (at the end of the root's list), a delete from the middle
of it and the object put back there, ``--reps`` times; then a drag of ``--drag`` frames with the
object selected; then a sphere put above the scene's box and dragged on up (``drag out``: the bounds move
every frame). Latency on a GPU is about these plus the frame there.

Usage: python benchmarks/bench_edit_cpu.py [--n 10000,100000] [--scenes mixed] [--reps 5] [--size 160x90]
Run it with another checkout's ``src`` on PYTHONPATH, alternately, to compare two versions: its lines are
those benchmarks/interleave.py compares (``python benchmarks/interleave.py --rounds 3 BASE HEAD --
benchmarks/bench_edit_cpu.py``, each tree holding this script)."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from copper.bench import scenes
from copper.bench.edits import drag_target, edit_steps
from copper.gpu.device import sync
from copper.gpu.renderer import Renderer
from copper.scene import Primitive, Sphere


def measure(kind: str, n: int, reps: int, drag: int, size) -> dict[str, dict[str, float]]:
    scene = scenes.build(kind, n, True, size)
    r = Renderer()
    r.resize(size)

    def frame() -> None:
        enc = r.device.create_command_encoder()
        r.encode(enc)
        r.device.queue.submit([enc.finish()])
        sync(r.device)

    kinds = ("rebuild", "move", "add", "delete", "delete inside", "add inside", "drag", "drag out")
    times: dict[str, dict[str, list[float]]] = {k: {"edit": [], "update": []} for k in kinds}
    how: dict[str, set] = {k: set() for k in times}

    def step(name, edit, selected=frozenset()):
        t0 = time.perf_counter()
        out = edit()
        t1 = time.perf_counter()
        r.update(scene, selected)
        t2 = time.perf_counter()
        times[name]["edit"].append(t1 - t0)
        times[name]["update"].append(t2 - t1)
        how[name].add(r.scene.last_update)
        frame()
        return out

    r.update(scene)
    frame()
    target = drag_target(scene)
    start = target.position
    deletes = 0
    for kind, edit in edit_steps(r, scene, reps):
        step(kind, edit)
        if kind != "delete":
            continue
        rep, deletes = deletes, deletes + 1
        # the modeler's delete of a selected object, from the middle of the list, and its undo
        # (none where the top level holds groups alone: the clustered scene's clusters)
        kids = scene.root.children
        at = next((k for k in range(len(kids) // 2 + 7 * rep, len(kids))
                   if isinstance(kids[k], Primitive) and kids[k].op != "intersect"), None)
        if at is None:
            continue
        inside = kids[at]
        step("delete inside", lambda inside=inside: scene.remove(inside))
        step("add inside", lambda inside=inside, at=at: scene.add(inside, index=at))
    selected = frozenset({target.id})
    r.update(scene, selected)
    frame()
    for i in range(drag):
        step("drag", lambda i=i: setattr(target, "position", (start[0] + 0.05 * (i + 1), *start[1:])), selected)
    target.position = start
    # a drag out of the scene: a sphere put above its box and dragged on up (the bounds move every frame)
    top = r.scene.program.bounds[1]
    ball = scene.add(Sphere(0.5, position=(float(scene.camera.target[0]), float(top[1]) + 1.0,
                                           float(scene.camera.target[2]))))
    r.update(scene)
    frame()
    for i in range(drag):
        step("drag out", lambda i=i: setattr(ball, "position", (ball.position[0], ball.position[1] + 0.3,
                                                                 ball.position[2])), frozenset({ball.id}))
    scene.remove(ball)
    out = {}
    for name, parts in times.items():
        if not parts["edit"]:  # (a row the scene has no place for)
            continue
        total = np.add(parts["edit"], parts["update"])
        out[name] = {"edit": float(np.median(parts["edit"])) * 1e3, "update": float(np.median(parts["update"])) * 1e3,
                     "cpu": float(np.median(total)) * 1e3, "max": float(np.max(total)) * 1e3,
                     "how": ",".join(sorted(how[name]))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", default="10000,100000")
    ap.add_argument("--scenes", default="mixed")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--drag", type=int, default=10)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--json", help="append each row as a JSON line to this file")
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    for kind in args.scenes.split(","):
        for n in map(int, args.n.split(",")):
            res = measure(kind, n, args.reps, args.drag, size)
            for name, row in res.items():
                print(f"{kind} n={n} {name} cpu: median {row['cpu']:.2f} ms (edit {row['edit']:.2f}, update "
                      f"{row['update']:.2f}; slowest {row['max']:.2f}) [{row['how']}]", flush=True)
            if args.json:
                with open(args.json, "a") as fh:
                    fh.write(json.dumps({"scene": kind, "n": n, **res}) + "\n")


if __name__ == "__main__":
    main()
