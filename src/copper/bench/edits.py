"""Edit latency of Copper's renderer: from a change of the scene data to the finished frame that shows it."""

from __future__ import annotations

import time

import numpy as np

from ..gpu.renderer import Renderer
from ..scene import Group, Scene, Sphere
from .timing import sync


def _frame(renderer: Renderer, scene: Scene) -> None:
    renderer.update(scene)
    enc = renderer.device.create_command_encoder()
    renderer.encode(enc)
    renderer.device.queue.submit([enc.finish()])
    sync(renderer.device)


def edit_latency(renderer: Renderer, scene: Scene, reps: int = 5) -> dict[str, float]:
    """Median milliseconds to move one object, add one and delete one, each through
    ``renderer.update`` and a rendered frame. The scene is left as it was found."""
    movable = [c for c in scene.root.children if not isinstance(c, Group)] or scene.root.children
    target = movable[len(movable) // 2]
    start = target.position
    times: dict[str, list[float]] = {"move": [], "add": [], "delete": []}
    for i in range(reps):
        t0 = time.perf_counter()
        target.position = (start[0] + (0.1 if i % 2 == 0 else 0.0), start[1], start[2])
        _frame(renderer, scene)
        times["move"].append(time.perf_counter() - t0)

        t0 = time.perf_counter()
        added = scene.add(Sphere(0.5, position=tuple(scene.camera.target)))
        _frame(renderer, scene)
        times["add"].append(time.perf_counter() - t0)

        t0 = time.perf_counter()
        scene.remove(added)
        _frame(renderer, scene)
        times["delete"].append(time.perf_counter() - t0)
    target.position = start
    return {k: float(np.median(v)) * 1e3 for k, v in times.items()}
