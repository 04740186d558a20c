"""Undo and redo by journals: exact (ids and node objects included) after random edit sequences, bounded by
the size of the change, and patched on the GPU side rather than rebuilt."""

from __future__ import annotations

import numpy as np
import pytest
from random_scenes import random_primitive, random_scene

from copper.app.document import Document
from copper.app.history import ENTRY_BYTES, NODE_BYTES, STEP_BYTES, History, snapshot
from copper.app.messages import Messages
from copper.app.recent import RecentFiles
from copper.bench import scenes
from copper.gpu import grid as world_grid
from copper.gpu.device import device as default_device
from copper.gpu.program import encode
from copper.gpu.scene_buffers import SceneBuffers
from copper.scene import Group, Primitive, Sphere, transform


def _document(tmp_path, scene) -> Document:
    doc = Document(Messages(), recovery_dir=tmp_path, recent=RecentFiles(tmp_path / "recent.json"))
    doc.start(scene)
    return doc


def _state(scene) -> tuple:
    """The scene's text and the identity of every node object in fold order."""
    return snapshot(scene), [id(n) for n in scene.root.walk()]


def _edit(rng, doc: Document) -> None:
    """One random undoable edit of the modeler's kinds, through the document."""
    scene = doc.scene
    nodes = list(scene.nodes())
    prims = [n for n in nodes if isinstance(n, Primitive)]
    node = prims[rng.integers(len(prims))]
    what = rng.choice(["move", "drag", "rotate", "colour", "op", "add", "delete", "group", "reparent",
                       "duplicate", "floor", "light", "rename", "sort"])
    if what == "move":
        doc.edit("move", lambda: setattr(node, "position", tuple(np.add(node.position, rng.normal(0, 0.3, 3)))))
    elif what == "drag":  # many frames, one step
        for _ in range(4):
            doc.begin_edit("drag")
            node.position = tuple(np.add(node.position, (0.1, 0.0, -0.05)))
        doc.end_edit()
    elif what == "rotate":
        q = transform.multiply(transform.axis_angle(rng.normal(size=3), 20.0), node.rotation)
        doc.edit("rotate", lambda: setattr(node, "rotation", q))
    elif what == "colour":
        doc.edit("colour", lambda: setattr(node, "color", tuple(rng.uniform(0, 1, 3))))
    elif what == "op":
        doc.edit("op", lambda: setattr(node, "op", str(rng.choice(["union", "subtract", "intersect"]))))
    elif what == "add":
        doc.select(node.id)
        doc.add_primitive(str(rng.choice(["sphere", "box", "torus"])))
    elif what == "delete" and len(prims) > 3:
        doc.select(node.id)
        doc.selected.add(prims[rng.integers(len(prims))].id)
        doc.delete_selected()
    elif what == "group":
        doc.select(node.id)
        doc.group_selection()
    elif what == "reparent":
        groups = [g for g in nodes if isinstance(g, Group)] + [scene.root]
        doc.move_node(node, groups[rng.integers(len(groups))], 0)
    elif what == "duplicate":
        doc.select(node.id)
        doc.duplicate_selected()
    elif what == "floor":
        doc.edit("floor", lambda: setattr(scene, "floor", not scene.floor))
    elif what == "light":
        doc.edit("light", lambda: setattr(scene.light, "position", tuple(rng.uniform(-3, 3, 3))))
    elif what == "rename":
        doc.edit("rename", lambda: setattr(node, "name", f"n{rng.integers(100)}"))
    elif what == "sort":  # a whole list of children rewritten
        g = scene.root
        doc.edit("reverse", lambda: g.children.reverse())


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_undo_and_redo_restore_exactly_after_random_edits(tmp_path, seed):
    rng = np.random.default_rng(seed)
    doc = _document(tmp_path, random_scene(rng, n=8, depth=2))
    scene = doc.scene
    states = [_state(scene)]
    for _ in range(30):
        before = len(doc.history.undo_stack)
        _edit(rng, doc)
        if len(doc.history.undo_stack) > before:
            states.append(_state(scene))
        assert _state(scene) == states[-1]
    assert len(states) > 15
    for expected in reversed(states[:-1]):  # undo all the way: each state in turn, the same objects
        doc.undo()
        assert doc.scene is scene and _state(scene) == expected
    assert not doc.history.can_undo()
    for expected in states[1:]:
        doc.redo()
        assert _state(scene) == expected
    for _ in range(5):  # and after a redo, undo again
        doc.undo()
    assert _state(scene) == states[-6]


def test_a_move_step_is_one_entry_whatever_the_scene_size():
    sizes = {}
    for n in (100, 5000):
        scene = scenes.build("mixed", n, True, (64, 36))
        h = History()
        node = scene.root.children[n // 2]
        for _ in range(10):  # a drag: one step of one entry
            h.begin(scene, "move")
            node.position = tuple(np.add(node.position, 0.1))
        assert h.end(scene)
        (step,) = h.undo_stack
        assert len(step.entries) == 1
        sizes[n] = step.nbytes
    assert sizes[100] == sizes[5000] < 2000


def test_a_deleted_subtree_costs_its_size_and_the_bound_drops_old_steps():
    scene = scenes.build("clustered", 200, True, (64, 36))
    h = History()
    cluster = next(c for c in scene.root.children if isinstance(c, Group))
    count = sum(1 for _ in cluster.walk())
    h.begin(scene, "delete")
    scene.remove(cluster)
    h.end(scene)
    assert count * NODE_BYTES < h.undo_stack[0].nbytes < (count + 2) * NODE_BYTES
    h.max_bytes = h.undo_stack[0].nbytes + 10 * (STEP_BYTES + ENTRY_BYTES)
    sphere = scene.root.children[0]
    for i in range(40):  # small steps: the bound keeps as many as fit
        h.begin(scene, "move")
        sphere.position = (i + 0.5, 0.0, 0.0)
        h.end(scene)
    assert sum(s.nbytes for s in h.undo_stack) <= h.max_bytes and len(h.undo_stack) == 40
    assert h.undo_stack[0].label == "move"  # the large step went first


def test_an_undone_edit_is_patched_bit_for_bit():
    device = default_device()
    scene = scenes.build("mixed", 800, True, (64, 36))
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    h = History()
    node = scene.root.children[300]
    h.begin(scene, "move")
    node.position = tuple(np.add(node.position, (0.4, 0.1, 0.0)))
    h.end(scene)
    buffers.update(scene)
    for go in (h.undo, h.redo, h.undo):
        go(scene)
        buffers.update(scene)
        assert buffers.last_update == "patched"
        full = encode(scene, flat=True)
        assert buffers.program.data.tobytes() == full.data.tobytes()
        assert world_grid.pack(buffers.cells).tobytes() == world_grid.build(
            full, frame=buffers.cells.frame).words.tobytes()


def test_a_failed_edit_is_undone_and_unsaved_follows_the_history(tmp_path):
    doc = _document(tmp_path, random_scene(np.random.default_rng(5), n=5, depth=1))
    scene = doc.scene
    path = tmp_path / "a.copper.json"
    assert doc.save_file(path) and not doc.unsaved
    state = _state(scene)

    def bad():
        scene.root.children[0].position = (5.0, 5.0, 5.0)
        scene.add(Sphere(0.5))
        scene.root.children[1].color = (0.0, 0.0, 1.0)
        raise ValueError("no")

    assert not doc.edit("bad", bad)
    assert _state(scene) == state and not doc.history.can_undo() and not doc.unsaved
    doc.add_primitive("box")
    assert doc.unsaved
    doc.undo()
    assert not doc.unsaved and _state(scene) == state
    doc.redo()
    assert doc.unsaved
    doc.edit("add", lambda: scene.add(random_primitive(np.random.default_rng(1))))
    assert not doc.history.can_redo() and doc.unsaved
