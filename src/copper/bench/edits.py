"""Edit and orbit latency of Copper's renderer: from a change of the scene or the camera to the finished
frame that shows it."""

from __future__ import annotations

import time

import numpy as np

from ..gpu.renderer import Renderer
from ..scene import Group, Scene, Sphere
from .timing import sync


def _frame(renderer: Renderer, scene: Scene, selected=frozenset()) -> None:
    renderer.update(scene, selected)
    enc = renderer.device.create_command_encoder()
    renderer.encode(enc)
    renderer.device.queue.submit([enc.finish()])
    sync(renderer.device)


def drag_target(scene: Scene):
    """The object the edit and drag measurements move: the middle one of the top level."""
    movable = [c for c in scene.root.children if not isinstance(c, Group)] or scene.root.children
    return movable[len(movable) // 2]


def edit_steps(renderer: Renderer, scene: Scene, reps: int = 5):
    """The bench's edit sequence, ``reps`` times: a full rebuild of the encoding, a move of one object
    (``drag_target``, by 0.1 and back), an add of a sphere at the camera's target and its delete, as
    (kind, edit) pairs, each edit to be made and drawn before the next is asked for; the object is put
    back where it was at the end."""
    target = drag_target(scene)
    start = target.position
    for i in range(reps):
        yield "rebuild", renderer.scene.invalidate
        yield "move", lambda i=i: setattr(target, "position", (start[0] + (0.1 if i % 2 == 0 else 0.0), *start[1:]))
        added: list = []
        yield "add", lambda added=added: added.append(scene.add(Sphere(0.5, position=tuple(scene.camera.target))))
        yield "delete", lambda added=added: scene.remove(added.pop())
    target.position = start


def edit_latency(renderer: Renderer, scene: Scene, reps: int = 5) -> dict[str, float]:
    """Median milliseconds to move one object, add one and delete one (``edit_steps``), each through
    ``renderer.update`` and a rendered frame, and of the same frame after a full rebuild of the encoding
    (``rebuild``: what every edit cost before edits were patched); ``partial``: the share of the edits' frames
    that were partial (Renderer.partial: only what the edit changed redrawn). The scene is left as it was
    found."""
    times: dict[str, list[float]] = {"move": [], "add": [], "delete": [], "rebuild": []}
    partial = []
    for kind, edit in edit_steps(renderer, scene, reps):
        t0 = time.perf_counter()
        edit()
        _frame(renderer, scene)
        times[kind].append(time.perf_counter() - t0)
        if kind != "rebuild":
            partial.append(renderer.partial)
    return {**{k: float(np.median(v)) * 1e3 for k, v in times.items()}, "partial": float(np.mean(partial))}


def drag_latency(renderer: Renderer, scene: Scene, frames: int = 30, step: float = 0.05) -> dict[str, float]:
    """Milliseconds a frame of a drag takes as the modeler does it: the selected object moves by ``step``
    world units along x every frame while the camera stays, each frame from the edit through
    ``renderer.update`` to the finished frame. The median (``drag``) and the slowest (``drag_max``); the
    object is left where it was."""
    target = drag_target(scene)
    start = target.position
    selected = frozenset({target.id})
    _frame(renderer, scene, selected)
    times = []
    for i in range(frames):
        t0 = time.perf_counter()
        target.position = (start[0] + step * (i + 1), start[1], start[2])
        _frame(renderer, scene, selected)
        times.append(time.perf_counter() - t0)
    target.position = start
    return {"drag": float(np.median(times)) * 1e3, "drag_max": float(np.max(times)) * 1e3}


def drag_out_latency(renderer: Renderer, scene: Scene, frames: int = 10, step: float = 0.3) -> dict[str, float]:
    """Milliseconds a frame of a drag out of the scene takes: a sphere put just above the scene's box and
    dragged on up by ``step`` a frame, selected, the camera still (so the scene's bounds move every
    frame, which a grid laid out over them alone would have to follow). The median (``drag_out``) and the
    slowest (``drag_out_max``) frame; the sphere is taken out again."""
    _frame(renderer, scene)
    lo, hi = renderer.scene.program.bounds if renderer.scene.program.bounds is not None else ((0, 0, 0), (0, 0, 0))
    x, z = (float(lo[i] + hi[i]) / 2 for i in (0, 2))
    ball = scene.add(Sphere(0.5, position=(x, float(hi[1]) + 1.0, z)))
    selected = frozenset({ball.id})
    _frame(renderer, scene, selected)
    times = []
    for _ in range(frames):
        t0 = time.perf_counter()
        ball.position = (x, ball.position[1] + step, z)
        _frame(renderer, scene, selected)
        times.append(time.perf_counter() - t0)
    scene.remove(ball)
    _frame(renderer, scene)
    return {"drag_out": float(np.median(times)) * 1e3, "drag_out_max": float(np.max(times)) * 1e3}


def orbit_latency(renderer: Renderer, scene: Scene, frames: int = 10, degrees: float = 2.0) -> dict[str, float]:
    """Median milliseconds of a frame whose camera turns by ``degrees`` of yaw (``orbit``) and of one whose
    camera stays (``still``), each from ``renderer.update`` to the finished frame, the two interleaved so
    that they share the machine's state. Their ratio is what orbiting costs beyond drawing the view; the
    camera is left as it was found."""
    yaw = scene.camera.yaw
    times: dict[str, list[float]] = {"still": [], "orbit": []}
    _frame(renderer, scene)
    for i in range(frames):
        t0 = time.perf_counter()
        _frame(renderer, scene)
        times["still"].append(time.perf_counter() - t0)

        t0 = time.perf_counter()
        scene.camera.yaw = yaw + degrees * (i + 1)
        _frame(renderer, scene)
        times["orbit"].append(time.perf_counter() - t0)
    scene.camera.yaw = yaw
    return {k: float(np.median(v)) * 1e3 for k, v in times.items()}
