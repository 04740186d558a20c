"""Change tracking: a scene counts the edits of its node tree, not view state, and numbers its own nodes."""

from __future__ import annotations

import os

import numpy as np
import pytest

import copper
from copper.scene import Box, Group, Scene, Sphere

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")


def _scene() -> tuple[Scene, Sphere, Group]:
    a = Sphere(1.0)
    inner = Group(children=[Box(0.5, position=(2, 0, 0))])
    return Scene(Group(children=[a, inner])), a, inner


def test_view_state_is_not_an_edit():
    s, _, _ = _scene()
    r = s.revision
    s.camera.yaw += 10
    s.camera.distance = 4.0
    s.light.position = (1, 2, 3)
    s.render.shadows = False
    s.floor = False
    assert s.revision == r


def test_every_node_edit_counts_once_or_more():
    s, a, inner = _scene()
    steps = [lambda: setattr(a, "radius", 2.0), lambda: setattr(inner.children[0], "position", (3, 0, 0)),
             lambda: inner.children.append(Sphere(0.2)), lambda: inner.children.pop(),
             lambda: s.add(Sphere(0.3), parent=inner), lambda: s.remove(a),
             lambda: setattr(inner, "children", []), lambda: setattr(s, "root", Group())]
    for step in steps:
        before = s.revision
        step()
        assert s.revision > before
    # a node added below a group after it joined the scene reports to it too
    g = s.add(Group())
    deep = Sphere(1.0)
    g.children.append(deep)
    before = s.revision
    deep.radius = 0.5
    assert s.revision > before


def test_edits_elsewhere_and_of_copies_do_not_count():
    s, a, _ = _scene()
    other, b, _ = _scene()
    r = s.revision
    b.radius = 3.0
    moved = a.translated(1, 0, 0)  # a copy: the scene's own node is unchanged
    moved.radius = 5.0
    assert s.revision == r and a.radius == 1.0
    # a node shared by two scenes reports to both
    t = Scene(Group(children=[a]))
    r_s, r_t = s.revision, t.revision
    a.radius = 1.5
    assert s.revision > r_s and t.revision > r_t


def test_ids_do_not_depend_on_process_history():
    def build() -> list[int]:
        shape = copper.union(copper.sphere(1), copper.box(1).translated(2, 0, 0)) | copper.torus(1, 0.2)
        return [n.id for n in Scene.of(shape).root.walk()]

    first = build()
    for _ in range(50):  # other nodes made in between do not move the ids
        copper.sphere(1)
    assert build() == first == list(range(1, len(first) + 1))


def test_scene_numbers_after_given_ids():
    s = Scene(Group(children=[Sphere(1, id=40), Sphere(1)]))
    ids = [n.id for n in s.root.walk()]
    assert ids[1] == 40 and len(set(ids)) == 3 and min(ids[0], ids[2]) > 40
    assert s.add(Sphere(1)).id == max(ids) + 1


def test_camera_move_uploads_uniforms_only(monkeypatch):
    from copper.gpu import scene_buffers
    from copper.gpu.renderer import Renderer

    calls = []
    real = scene_buffers.encode
    monkeypatch.setattr(scene_buffers, "encode", lambda *a, **k: calls.append(1) or real(*a, **k))
    s, a, _ = _scene()
    r = Renderer()
    first = r.render(s, (48, 32))
    s.camera.yaw += 40
    s.light.position = (3.0, 4.0, 1.0)
    turned = r.render(s, (48, 32))
    assert len(calls) == 1  # the camera and the light moved: nothing was encoded again
    assert np.abs(first.color.astype(int) - turned.color.astype(int)).max() > 50  # and the image did change
    a.color = (0.1, 0.9, 0.2)  # (a size change that moves the scene's typical size rebuilds: gpu/grid.py)
    r.render(s, (48, 32))
    assert len(calls) == 1 and r.scene.last_update == "patched"  # an edit of one node is patched
    s.add(Sphere(0.25))
    r.render(s, (48, 32))
    assert len(calls) == 2  # a new child: encoded again


def test_changes_since_names_the_nodes_and_fields_edited():
    s, a, inner = _scene()
    box = inner.children[0]
    r = s.revision
    assert s.changes_since(r) == []
    a.radius = 2.0
    box.position = (3, 0, 0)
    box.color = (0.1, 0.2, 0.3)
    got = {n.id: names for n, names in s.changes_since(r)}
    assert got == {a.id: {"radius"}, box.id: {"position", "color"}}
    r2 = s.revision
    inner.children.append(Sphere(0.2))
    assert [(n is inner, names) for n, names in s.changes_since(r2)] == [(True, {"children"})]
    assert s.changes_since(s.revision + 1) is None  # a revision this scene never had
    s.root = Group(children=[Sphere(1.0)])  # a new tree: what came before is no longer known
    assert s.changes_since(r2) is None and s.changes_since(s.revision) == []


def test_the_log_is_bounded_and_says_when_it_no_longer_reaches():
    s, a, _ = _scene()
    r = s.revision
    for i in range(s._tracker.LOG_LIMIT + 10):
        a.radius = 1.0 + i * 1e-6
    assert len(s._tracker.log) <= s._tracker.LOG_LIMIT
    assert s.changes_since(r) is None
    assert [names for _, names in s.changes_since(s.revision - 3)] == [{"radius"}]


def test_validate_walks_the_tree_only_after_edits_of_its_shape(monkeypatch):
    from copper.scene import model
    s, a, inner = _scene()
    walks = []
    monkeypatch.setattr(model, "check_tree", lambda root: walks.append(root))
    a.position = (1, 2, 3)
    s.validate()
    assert walks == []
    inner.children.append(Sphere(0.3))
    s.validate()
    a.id = 99
    s.validate()
    assert len(walks) == 2


def test_add_and_remove_check_what_they_change_alone(monkeypatch):
    """Scene.add and Scene.remove in a checked tree without modifiers check the added subtree against the
    lookups (no walk of the tree), keep find and parent_of right, and refuse what a walk refuses."""
    from copper.scene import model
    from copper.scene.errors import SceneError
    s = Scene(Group(children=[Sphere(1.0, position=(i, 0, 0)) for i in range(20)] + [Group(children=[Box(0.5)])]))
    inner = s.root.children[-1]
    assert s.count() == 22  # (the lookups: made by a walk once)
    walks = []
    real_levels = model.levels
    monkeypatch.setattr(model, "levels", lambda root: walks.append(root) or real_levels(root))
    taken = s.root.children[0].id
    sub = Group(children=[Sphere(0.2, id=taken), Box(0.3)])  # an id the scene uses: numbered anew
    s.add(sub, parent=inner)
    b = s.add(Sphere(0.4))
    assert walks == []
    assert sub.children[0].id != taken and len({n.id for n in s.nodes()}) == s.count() == 26
    assert s.find(sub.children[1].id) is sub.children[1] and s.parent_of(sub) is inner
    assert s.parent_of(sub.children[0]) is sub and s.parent_of(b) is s.root
    s.remove(sub)
    s.remove(s.root.children[5])
    assert walks == [] and s.count() == 22
    assert s.find(sub.children[1].id) is None and s.parent_of(sub) is None
    assert [s.find(n.id) for n in s.nodes()] == list(s.nodes())
    # what the walk refuses is still refused: a node already in the tree, nesting too deep
    with pytest.raises(SceneError, match="twice"):
        s.add(b, parent=inner)
    s.remove(inner.children[-1])
    deep = g = Group()
    for _ in range(model.MAX_DEPTH):
        g.children.append(Group())
        g = g.children[0]
    with pytest.raises(SceneError, match="nested"):
        s.add(deep)


def test_add_walks_the_tree_where_it_has_modifiers(monkeypatch):
    from copper.scene import model
    s = Scene(Group(children=[Sphere(1.0).rounded(0.1), Sphere(0.5)]))
    s.validate()
    walks = []
    real = model.check_tree
    monkeypatch.setattr(model, "check_tree", lambda root: walks.append(1) or real(root))
    s.add(Sphere(0.3))
    assert walks == [1]


def _bracketed(before: list, after: list, window) -> bool:
    """Whether ``window`` (Tracker.children_window) brackets where ``after`` differs from ``before``."""
    a, old_end, new_end = window
    return (len(after) - len(before) == new_end - old_end and a <= old_end and a <= new_end
            and all(x is y for x, y in zip(before[:a], after[:a]))
            and all(x is y for x, y in zip(before[old_end:], after[new_end:])))


def test_children_window_brackets_the_changes_of_a_list_of_children():
    """After random edits of a group's children (every method of the list, Scene.add and remove, undo by
    the journal) since a revision, the window the tracker gives holds every change, and is narrow; an
    edit that rewrites the list whole makes it unknown."""
    from copper.scene.nodes import replay
    rng = np.random.default_rng(5)
    kids = [Sphere(0.1 * (i + 1)) for i in range(40)]
    s = Scene(Group(children=kids))
    root = s.root
    edits = [lambda: root.children.append(Sphere(1.0)),
             lambda: root.children.insert(int(rng.integers(-5, len(root.children) + 5)), Sphere(1.0)),
             lambda: root.children.pop(int(rng.integers(len(root.children)))),
             lambda: root.children.__delitem__(int(rng.integers(-len(root.children), len(root.children)))),
             lambda: root.children.remove(root.children[int(rng.integers(len(root.children)))]),
             lambda: root.children.__setitem__(int(rng.integers(len(root.children))), Sphere(2.0)),
             lambda: root.children.extend([Sphere(3.0), Sphere(3.0)]),
             lambda: s.add(Sphere(1.0), index=int(rng.integers(len(root.children)))),
             lambda: s.remove(root.children[int(rng.integers(len(root.children)))])]
    widths = []
    for trial in range(30):
        before, revision = list(root.children), s.revision
        s._tracker.journal = []
        for _ in range(int(rng.integers(1, 4))):
            edits[int(rng.integers(len(edits)))]()
            root.children[0].radius = 0.5  # (edits of other fields and nodes in between)
        journal, s._tracker.journal = s._tracker.journal, None
        window = s.children_window(revision)
        assert _bracketed(before, list(root.children), window), (trial, window)
        widths.append(window[2] - window[0])
        if trial % 3 == 0:  # undone: the window since before the edits brackets nothing left changed
            replay(journal)
            assert [id(c) for c in root.children] == [id(c) for c in before]
            assert _bracketed(before, list(root.children), s.children_window(revision))
    assert np.median(widths) < 10, widths  # (the list holds 40 and more: the window is the edits' own)
    assert s.children_window(s.revision) == (0, 0, 0)
    revision = s.revision
    root.children[2:4] = [Sphere(1.0)]  # (a slice: not noted as a splice)
    assert s.children_window(revision) is None
    revision = s.revision
    root.children.reverse()
    assert s.children_window(revision) is None
    revision = s.revision
    s.root = Group(children=[Sphere(1.0)])
    assert s.children_window(revision) is None


def test_remove_finds_the_node_by_kept_positions():
    """Scene.remove in a long list of children finds its node from the positions it keeps, brought up to
    date by the tracker, after adds, deletes and edits of the list made behind the scene's back; it makes
    them again only where they do not tell (a node put in behind its back, a list reordered)."""
    rng = np.random.default_rng(8)
    s = Scene(Group(children=[Sphere(1.0, position=(i, 0, 0)) for i in range(300)]))
    want = list(s.root.children)
    s.remove(want.pop(150))  # (the first delete makes the positions)
    behind: set[int] = set()  # nodes put in behind the scene's back since the positions were made
    made = 0
    for step in range(80):
        kept = s._positions[id(s.root)]
        what = step % 4
        if what == 0:
            at = int(rng.integers(len(want) + 1))
            want.insert(at, s.add(Sphere(0.5), index=at))
        elif what == 1:  # behind the scene's back: the tracker still notes where, but not the node
            at = int(rng.integers(len(want) + 1))
            node = Sphere(0.7)
            s.root.children.insert(at, node)
            want.insert(at, node)
            behind.add(id(node))
        else:
            node = want.pop(int(rng.integers(len(want))))
            s.remove(node)
            again = s._positions[id(s.root)] is not kept
            assert again == (id(node) in behind), step
            if again:
                behind.clear()
                made += 1
        assert [id(c) for c in s.root.children] == [id(c) for c in want], step
    assert made <= 4, made
    kept = s._positions[id(s.root)]
    s.root.children.reverse()  # the tracker cannot tell where: made again
    want = list(s.root.children)
    s.remove(want.pop(7))
    assert [id(c) for c in s.root.children] == [id(c) for c in want]
    assert s._positions[id(s.root)] is not kept
