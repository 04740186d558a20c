"""Undo and redo as whole-scene snapshots (the scene file's JSON without the camera).

A snapshot costs a few kilobytes per hundred nodes, so a bounded list of them is simpler and safer than
inverse operations: an undo restores exactly what was there, ids included. The camera is left out, as
looking around is not an edit.
"""

from __future__ import annotations

import json

from ..scene import Scene
from ..scene.files import from_dict, to_dict

MAX_STEPS = 200
MAX_BYTES = 64 * 1024 * 1024


def snapshot(scene: Scene) -> str:
    """The scene's state as text, camera excluded."""
    d = to_dict(scene)
    d.pop("camera")
    return json.dumps(d, separators=(",", ":"))


def restore(text: str, camera) -> Scene:
    scene = from_dict(json.loads(text), "<history>")
    scene.camera = camera
    return scene


class History:
    """Two stacks of snapshots. ``begin``/``end`` bracket an edit that may span many frames (a drag)."""

    def __init__(self, max_steps: int = MAX_STEPS, max_bytes: int = MAX_BYTES):
        self.max_steps, self.max_bytes = max_steps, max_bytes
        self.undo_stack: list[tuple[str, str]] = []  # (label, state before the edit)
        self.redo_stack: list[tuple[str, str]] = []  # (label, state after the edit)
        self._pending: tuple[str, str] | None = None

    # -- recording ------------------------------------------------------------------------------------
    def begin(self, scene: Scene, label: str) -> None:
        """Remember the state before an edit; a second ``begin`` before ``end`` keeps the first."""
        if self._pending is None:
            self._pending = (label, snapshot(scene))

    @property
    def pending(self) -> bool:
        return self._pending is not None

    def end(self, scene: Scene) -> bool:
        """Close the edit opened by :meth:`begin`; records a step only if the scene changed."""
        if self._pending is None:
            return False
        label, before = self._pending
        self._pending = None
        if snapshot(scene) == before:
            return False
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self._trim()
        return True

    def _trim(self) -> None:
        while len(self.undo_stack) > self.max_steps:
            self.undo_stack.pop(0)
        while len(self.undo_stack) > 1 and sum(len(s) for _, s in self.undo_stack) > self.max_bytes:
            self.undo_stack.pop(0)

    def cancel(self) -> None:
        """Forget an edit opened by :meth:`begin` (it was rolled back)."""
        self._pending = None

    # -- replay ---------------------------------------------------------------------------------------
    def can_undo(self) -> bool:
        return bool(self.undo_stack)

    def can_redo(self) -> bool:
        return bool(self.redo_stack)

    def undo(self, scene: Scene) -> Scene | None:
        """The scene as it was before the last edit (``None`` if there is none)."""
        self.end(scene)
        if not self.undo_stack:
            return None
        label, before = self.undo_stack.pop()
        self.redo_stack.append((label, snapshot(scene)))
        return restore(before, scene.camera)

    def redo(self, scene: Scene) -> Scene | None:
        if not self.redo_stack:
            return None
        label, after = self.redo_stack.pop()
        self.undo_stack.append((label, snapshot(scene)))
        return restore(after, scene.camera)

    def clear(self) -> None:
        self.undo_stack.clear()
        self.redo_stack.clear()
        self._pending = None
