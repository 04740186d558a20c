"""Incremental updates: after random edits, the patched instructions and world grid are byte for byte a
full rebuild's, in memory and in the GPU buffers, and most edits of a few nodes are patched."""

from __future__ import annotations

import numpy as np
import pytest
from random_scenes import random_primitive, random_scene

from copper.bench import scenes
from copper.gpu import grid as world_grid
from copper.gpu import specialise
from copper.gpu.device import device as default_device
from copper.gpu.program import encode
from copper.gpu.scene_buffers import SceneBuffers, materials
from copper.scene import Group, Plane, Primitive, Sphere, transform


def _all(scene, kind):
    return [n for n in scene.nodes() if isinstance(n, kind)]


def _edit(rng, scene, selected: set, stretch: bool = False) -> str:
    """One random edit of the modeler's kinds; its name (``stretch``: non-uniform scales too)."""
    prims, groups = _all(scene, Primitive), _all(scene, Group)
    what = rng.choice(["move", "move", "rotate", "scale", "colour", "size", "op", "k", "group", "select",
                       "add", "delete", "hide", "id"] + ["stretch", "stretch group"] * stretch)
    node = prims[rng.integers(len(prims))]
    if what == "move":
        node.position = tuple(np.add(node.position, rng.normal(0, 0.3, 3)))
    elif what == "rotate":
        node.rotation = transform.multiply(transform.axis_angle(rng.normal(size=3), 20.0), node.rotation)
    elif what == "scale":
        f = float(rng.uniform(0.8, 1.25))
        node.scale = node.scale * f if isinstance(node.scale, float) else tuple(c * f for c in node.scale)
    elif what == "stretch":
        node.scale = tuple(float(v) for v in rng.uniform(0.6, 1.6, 3))
    elif what == "stretch group" and groups:
        groups[rng.integers(len(groups))].scale = tuple(float(v) for v in rng.uniform(0.6, 1.6, 3))
    elif what == "colour":
        node.color = tuple(rng.uniform(0, 1, 3))
    elif what == "size" and node.SIZES:  # (a plane has none)
        name = node.SIZES[0]
        value = getattr(node, name)
        setattr(node, name, tuple(np.multiply(value, 1.1)) if isinstance(value, tuple) else value * 1.1)
    elif what == "op":
        node.op = str(rng.choice(["union", "subtract", "intersect"]))
    elif what == "k":
        node.k = float(rng.choice([0.0, rng.uniform(0.05, 0.4)]))
    elif what == "group" and groups:
        g = groups[rng.integers(len(groups))]
        g.position = tuple(np.add(g.position, rng.normal(0, 0.3, 3)))
    elif what == "select":
        selected.symmetric_difference_update({node.id})
    elif what == "add":
        scene.add(random_primitive(rng))
    elif what == "delete" and len(prims) > 2:
        scene.remove(node)
    elif what == "hide":
        node.visible = not node.visible
    elif what == "id":
        node.id = 2**30 - int(rng.integers(1 << 20))  # far above the ids the scene gives
    return str(what)


def _check(buffers: SceneBuffers, scene, selected, device) -> None:
    full = encode(scene, frozenset(selected), flat=True)
    # (over the patched grid's cells, which may have grown past the bounds: test_a_grid_grows...)
    cells = world_grid.build(full, frame=buffers.cells.frame)
    if cells.plan is not None:  # its cells hold the bounds (to a float's rounding of a fresh layout's edge)
        lo, hi = full.bounds
        eps = 1e-6 * cells.cell
        top = cells.origin + np.multiply(cells.dims, cells.cell)
        assert (cells.origin <= lo + eps).all() and (top >= hi - eps).all()
    assert buffers.program.data.tobytes() == full.data.tobytes()
    assert buffers.program.unbounded == full.unbounded
    tree, fresh = buffers.program.tree, full.tree
    assert tree.nodes == fresh.nodes and tree.levels == fresh.levels
    for name, array in vars(fresh).items():  # (the patched tree's arrays too, for the next patch)
        if isinstance(array, np.ndarray):
            assert getattr(tree, name).tobytes() == array.tobytes(), name
    # (what the patcher keeps between patches: the typical size, the root's children, what the
    # specialiser's keys read)
    assert world_grid.typical_size(buffers.program) == world_grid.typical_size(full)
    assert specialise.codes_used(buffers.program) == specialise.codes_used(full)
    assert specialise.kinds_key(buffers.program) == specialise.kinds_key(full)
    assert [specialise._known_flags(buffers.program, m) for m in (False, True)] == [
        specialise._known_flags(full, m) for m in (False, True)]
    assert getattr(tree, "_all_shown", all(c.visible for c in scene.root.children)) == all(
        c.visible for c in scene.root.children)
    if "_item_of" in vars(tree):  # (kept through splices: the item of each tree index)
        from copper.gpu import incremental
        assert incremental._item_of(full).tobytes() == tree._item_of.tobytes()
    for name in ("start", "end", "parent", "group", "lo", "hi", "op", "k", "node"):
        assert getattr(buffers.program.items, name).tobytes() == getattr(full.items, name).tobytes(), name
    # (the patched words may hold dead runs, left where a cell's list grew: packed, they are the build's)
    assert world_grid.pack(buffers.cells).tobytes() == cells.words.tobytes()
    assert (buffers.cells.dims, buffers.cells.origin.tobytes()) == (cells.dims, cells.origin.tobytes())
    got = device.queue.read_buffer(buffers.insts, 0, full.data.nbytes) if full.count else b""
    assert bytes(got) == full.data.tobytes()
    words = buffers.cells.words
    assert bytes(device.queue.read_buffer(buffers.grid, 0, words.nbytes)) == words.tobytes()
    mats = materials(full)
    assert bytes(device.queue.read_buffer(buffers.materials, 0, mats.nbytes)) == mats.tobytes()


# (extra: primitives added at the top level; over incremental.WIDE, the root refolds by one child;
# stretch: non-uniform scales in the scene and among the edits; planes: the chance of a plane among the
# primitives)
@pytest.mark.parametrize("seed, extra, stretch, planes", [(1, 3, False, 0), (2, 3, False, 0), (3, 80, False, 0),
                                                          (4, 80, False, 0), (5, 3, True, 0), (6, 80, True, 0),
                                                          (7, 3, False, 0.2)])
def test_random_edits_match_a_full_rebuild(seed, extra, stretch, planes):
    rng = np.random.default_rng(seed)
    device = default_device()
    scene = random_scene(rng, n=12, depth=3, stretch=stretch, planes=planes)
    assert any(n.kind == "plane" for n in scene.nodes()) == bool(planes)
    for _ in range(extra):
        scene.add(random_primitive(rng).copy(op="union", k=float(rng.choice([0.0, 0.2]))))
    if extra:  # no intersections at the top, so that the root may be refolded by one child
        for c in scene.root.children:
            c.op = "subtract" if c.op == "intersect" else c.op
    buffers = SceneBuffers(device, grid=True)
    selected: set[int] = set()
    buffers.update(scene)
    how = []
    for _ in range(60):
        _edit(rng, scene, selected, stretch)
        before = buffers.program
        after = buffers.update(scene, selected)
        how.append(buffers.last_update)
        # a new object even when patched: the specialiser (copper.gpu.specialise) keys on its identity
        assert after is not before or how[-1] == "cached"
        _check(buffers, scene, selected, device)
    assert how.count("patched") >= 30, how


def test_a_drag_in_a_large_scene_is_patched_bit_for_bit():
    rng = np.random.default_rng(7)
    device = default_device()
    scene = scenes.build("mixed", 1500, True, (320, 180))
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    prims = _all(scene, Primitive)
    for step in range(12):
        if step % 4 == 0:
            node = prims[rng.integers(len(prims))]
        node.position = tuple(np.add(node.position, (0.37, -0.2, 0.11)))
        buffers.update(scene, {node.id})
        assert buffers.last_update == "patched"
        _check(buffers, scene, {node.id}, device)


def test_an_object_dragged_and_added_out_of_the_scene_grows_the_grid_without_building_it(monkeypatch):
    """A sphere added above the scene's box and dragged further up, a step at a time, and another added
    beyond its side: the grid grows by whole cells now and then (grid.regrid), is never built whole, and
    is bit for bit a full build over the same cells; the frame drawn then is a fresh renderer's (whose
    grid lies over the bounds alone) to within a level or two. Dragged far away, the grid is laid out
    again (built whole) rather than grown over the empty space."""
    (r,) = _renderers((False,))
    scene = scenes.build("mixed", 600, True, PARTIAL_SIZE)
    _drawn(r, scene)
    buffers = r.scene
    lo, hi = buffers.program.bounds
    calls, drawing = [], [False]  # (what the renderer's updates call: not _check's builds)
    for name in ("build", "regrid"):
        real = getattr(world_grid, name)
        monkeypatch.setattr(world_grid, name, lambda *a, _f=real, _n=name, **k: (
            drawing[0] and calls.append(_n)) or _f(*a, **k))

    def drawn(selected):
        drawing[0] = True
        out = _drawn(r, scene, selected)
        drawing[0] = False
        return out
    dims0 = buffers.cells.dims
    ball = scene.add(Sphere(0.5, position=(0.0, float(hi[1]) + 1.0, 0.0)))
    for step in range(16):
        if step:
            ball.position = tuple(np.add(ball.position, (0.0, 0.35, 0.0)))
        drawn({ball.id})
        assert buffers.last_update == "patched"
        _check(buffers, scene, {ball.id}, r.device)
    scene.add(Sphere(0.5, position=(float(hi[0]) + 2.0, 0.0, 0.0)))  # (beyond x's top, ...
    drawn({ball.id})
    _check(buffers, scene, {ball.id}, r.device)
    scene.add(Sphere(0.5, position=(0.0, 0.0, float(lo[2]) - 2.0)))  # ... below z's first cell)
    got = drawn({ball.id})
    _check(buffers, scene, {ball.id}, r.device)
    assert "build" not in calls and 2 <= calls.count("regrid") <= 6, calls
    assert all(np.greater(buffers.cells.dims, dims0)) and buffers.cells.origin[2] < lo[2]
    (fresh,) = _renderers((False,))
    want = _drawn(fresh, scene, {ball.id})
    assert fresh.scene.cells.dims != buffers.cells.dims  # (laid out over the bounds alone)
    diff = np.abs(got.color.astype(int) - want.color.astype(int)).max(axis=2)
    # (the cells' field differs beyond the margin, so a grazing ray's steps may: a few pixels differ)
    assert diff.max() < 64 and (diff > 2).mean() < 0.002, (diff.max(), (diff > 2).mean())
    assert (got.ids != want.ids).mean() < 0.002
    ball.position = (0.0, float(hi[1]) + 200.0, 0.0)
    drawn({ball.id})
    assert calls[-1] == "build"
    _check(buffers, scene, {ball.id}, r.device)


def test_adds_and_deletes_at_the_top_are_spliced_bit_for_bit(monkeypatch):
    from copper.gpu import incremental
    rng = np.random.default_rng(11)
    device = default_device()
    whole_folds = []  # the root's box folded over all its children (else from the hull kept of them)
    fold = incremental._fold

    def counted(tree, g):
        if g == 0:
            whole_folds.append(g)
        fold(tree, g)
    monkeypatch.setattr(incremental, "_fold", counted)
    monkeypatch.setattr(world_grid, "CLEAR_CELLS", 2)  # (cells farther than 3 from an edit keep theirs)
    for kind in ("mixed", "clustered"):
        scene = scenes.build(kind, 1200, True, (320, 180))
        lo, hi = encode(scene, flat=True).bounds
        buffers = SceneBuffers(device, grid=True)
        buffers.update(scene)
        how, grids, shares, selected = [], [], [], set()
        kept = [buffers.program.data.base, buffers.program.tree.lo.base, buffers.program.items.start.base]

        def sphere(lo=lo, hi=hi):
            return Sphere(0.4, position=tuple(rng.uniform(lo + 1, hi - 1)), k=float(rng.choice([0.0, 0.2])))

        for step in range(9):
            kids = scene.root.children
            if step % 3 == 0:  # one appended (and selected)
                selected = {scene.add(sphere()).id}
            elif step % 3 == 1:  # one taken out of the middle of the list
                prims = [i for i, c in enumerate(kids) if isinstance(c, Primitive)]
                del kids[prims[len(prims) // 2]]
            else:  # a few put in at one place, and two hidden there
                at = int(rng.integers(len(kids)))
                for _ in range(3):
                    kids.insert(at, sphere())
                kids[at].visible = kids[at + 1].visible = False
            buffers.update(scene, selected)
            how.append(buffers.last_update)
            grids.append(buffers.last_grid)
            shares.append(buffers.uploaded / buffers.cells.words.nbytes)
            _check(buffers, scene, selected, device)
        assert how == ["patched"] * 9, how
        # the appended ones upload their cells, not the grid from them on (their tail moves on the GPU)
        assert max(shares[0::3]) < 0.2, shares
        assert grids.count("patched") >= 3, grids  # (else the count of primitives changed the grid's cells)
        # (moved in place: the buffers the full build's arrays were put in have room for these splices)
        now = [buffers.program.data.base, buffers.program.tree.lo.base, buffers.program.items.start.base]
        assert all(a is b for a, b in zip(now, kept))
        if kind == "mixed":  # (the clustered scene's root holds 60 clusters: folded whole, at no cost)
            assert len(whole_folds) == 1, whole_folds  # (the full build's, which keeps the hull)


def test_a_plane_put_in_and_taken_out_at_the_top_matches_a_full_rebuild():
    device = default_device()
    scene = scenes.build("mixed", 300, True, (320, 180))
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    how = []
    for step in range(4):
        if step % 2 == 0:
            scene.add(Plane(position=(0, -3, 0), rotation=transform.axis_angle((1, 0, 1), 10 * step)))
        else:
            del scene.root.children[-1]
        buffers.update(scene)
        how.append(buffers.last_update)
        assert buffers.program.unbounded == (step % 2 == 0)
        _check(buffers, scene, set(), device)
    assert how.count("patched") >= 2, how
    assert len(buffers.program.bounds[0]) == 3  # the view and the grid keep the bounded part


def test_structural_edits_rebuild():
    device = default_device()
    scene = random_scene(np.random.default_rng(4), n=6, depth=1)
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    scene.add(Sphere(0.5))  # a primitive at the top: spliced
    buffers.update(scene)
    assert buffers.last_update == "patched"
    _check(buffers, scene, set(), device)
    group = Group([Sphere(0.3)])
    for edit in (lambda: scene.add(group),  # a group put in
                 lambda: group.add(Sphere(0.2)),  # a child of a group other than the root
                 lambda: setattr(group.children[0], "visible", False),  # hidden below the root
                 lambda: scene.add(Sphere(0.5, op="intersect"))):  # an intersection at the top
        edit()
        buffers.update(scene)
        assert buffers.last_update == "built"
        _check(buffers, scene, set(), device)
    scene.nodes().__next__().color = (0.1, 0.2, 0.3) if isinstance(scene.root.children[0], Primitive) else None
    buffers.update(scene)
    assert buffers.last_update in ("patched", "cached")
    buffers.update(scene)
    assert buffers.last_update == "cached"


@pytest.mark.parametrize("cap", [1, world_grid.CLEAR_CELLS])
def test_a_box_of_cells_with_new_run_counts_is_spliced_without_moving_the_runs_after_it(cap, monkeypatch):
    """incremental._splice against the words packed again cell by cell, for boxes of cells whose runs grow,
    shrink or both: a cell whose list grew takes its runs after the table's end, so no run of a cell
    outside the box moves and the ranges to upload hold the box's cells and runs alone; the runs it leaves
    are counted dead, and once they outnumber a share of the live ones the words are packed again. The
    words keep their buffer while it has room. (cap: the empty cells a clear distance counts, which is how
    far from the box they change; at 1 most of the grid lies beyond.)"""
    from copper.gpu import incremental
    monkeypatch.setattr(world_grid, "CLEAR_CELLS", cap)
    monkeypatch.setattr(incremental, "DEAD_LEAST", 100)
    monkeypatch.setattr(incremental, "DEAD_SHARE", 0.0)
    rng = np.random.default_rng(3)
    program = encode(scenes.build("mixed", 300, True, (320, 180)), flat=True)
    cells = world_grid.build(program)
    plan, dims = cells.plan, cells.plan.dims
    n_cells = int(np.prod(dims))
    buffers = set()
    uploaded, packed, grown = 0, 0, 0
    for trial in range(24):
        head = cells.words[:4 * n_cells].reshape(n_cells, 4).astype(np.int64)
        runs = cells.words[4 * n_cells:].reshape(-1, 2).copy()  # (the splice writes them in place)
        old = [runs[head[c, 0]:head[c, 0] + head[c, 1]] for c in range(n_cells)]
        w0 = rng.integers(0, dims)
        wdims = np.minimum(rng.integers(1, 4, 3), dims - w0)
        counts = rng.integers(0, 5, int(np.prod(wdims))) * (trial % 3 != 0)  # (every third: all emptied)
        table = rng.integers(0, program.count, (int(counts.sum()), 2)).astype(np.uint32)
        box = np.stack(np.meshgrid(*(np.arange(a, a + w) for a, w in zip(w0, wdims)), indexing="ij"), -1).reshape(-1, 3)
        in_box = np.ravel_multi_index(box.T, tuple(dims))
        new = dict(zip(in_box.tolist(), np.split(table, np.cumsum(counts)[:-1])))
        lists = [new.get(c, old[c]) for c in range(n_cells)]
        before, dead_before = cells.words.copy(), cells.dead
        got, cleared = incremental._splice(cells, w0, wdims, counts, table)
        buffers.add(cells.words.base.ctypes.data if cells.words.base is not None else None)
        n = np.array([len(x) for x in lists])
        want_head = np.stack([np.cumsum(n) - n, n, world_grid.clearance(plan, n > 0).view(np.uint32),
                              np.zeros_like(n)], axis=1).astype(np.uint32)
        want = np.concatenate([want_head.ravel(), np.concatenate(lists).ravel().astype(np.uint32)])
        assert world_grid.pack(cells).tobytes() == want.tobytes(), trial
        now = cells.words[:4 * n_cells].reshape(n_cells, 4)
        live = int(now[:, 1].astype(np.int64).sum())
        assert (len(cells.words) - 4 * n_cells) // 2 == live + cells.dead, trial  # (every run live or dead)
        if cells.dead == 0 and dead_before:  # packed again: the build's words, uploaded whole
            assert cells.words.tobytes() == want.tobytes() and got == [(0, len(want))], trial
            packed += 1
        else:
            outside = np.setdiff1d(np.arange(n_cells), in_box)
            assert (now[outside, :2] == head[outside, :2]).all(), trial  # (no cell outside the box moved)
            grown += int(len(cells.words) > len(before))
        # the box of cells whose clear distance changed (where the pixels may change: Patch.region)
        at = np.stack(np.unravel_index(np.flatnonzero(head[:, 2] != want_head[:, 2]), tuple(dims)), axis=1)
        if len(at):
            assert cleared is not None and (cleared[0] == at.min(axis=0)).all() and (cleared[1] == at.max(axis=0)).all()
        else:
            assert cleared is None
        assert all(0 <= a < b <= len(cells.words) for a, b in got)
        # what the GPU does with it (SceneBuffers): the old words, the ranges written
        gpu = np.zeros(len(cells.words), np.uint32)
        gpu[:min(len(before), len(gpu))] = before[:len(gpu)]
        for a, b in got:
            gpu[a:b] = cells.words[a:b]
        assert gpu.tobytes() == cells.words.tobytes(), trial
        uploaded += sum(b - a for a, b in got)
    assert len(buffers) <= 3 + packed, buffers  # (grown with room: a new buffer where packed, not at every splice)
    assert packed >= 1 and grown >= 4, (packed, grown, cells.dead, len(cells.words))
    # the ranges hold the boxes' cells and runs (and the packed words once), not the runs after them
    assert uploaded < (packed + 1) * len(cells.words) + 0.1 * 24 * len(cells.words), uploaded


PARTIAL_SIZE = (128, 72)


def _drawn(renderer, scene, selected=frozenset()):
    renderer.update(scene, frozenset(selected))
    enc = renderer.device.create_command_encoder()
    renderer.encode(enc)
    renderer.device.queue.submit([enc.finish()])
    return renderer.read()


def _renderers(partial_frames=(True, False)):
    from copper.gpu.renderer import Renderer
    out = []
    for on in partial_frames:
        r = Renderer()
        r.specialiser = None  # (both draw with the interpreter: the same code, so the same bits)
        r.partial_frames = on
        r.resize(PARTIAL_SIZE)
        out.append(r)
    return out


def _same_frames(a, b, what):
    assert np.array_equal(a.color, b.color), (what, np.abs(a.color.astype(int) - b.color.astype(int)).max())
    assert np.array_equal(a.ids, b.ids), what
    assert np.array_equal(a.depth, b.depth), what


@pytest.mark.parametrize("seed", [0, 1])
def test_partial_frames_after_random_edits_are_the_full_frames(seed):
    """After each random edit (the modeler's kinds, the selection too), a first sample drawn partially
    (only the pixels whose rays pass near where the field changed) is bit for bit the full frame."""
    scene = scenes.build("mixed", 1200, True, PARTIAL_SIZE)
    partial, full = _renderers()
    rng = np.random.default_rng(seed)
    selected: set = set()
    _same_frames(_drawn(partial, scene), _drawn(full, scene), "first")
    kinds = []
    for _ in range(14):
        what = _edit(rng, scene, selected)
        _same_frames(_drawn(partial, scene, selected), _drawn(full, scene, selected), what)
        assert not full.partial
        if partial.partial:
            kinds.append(what)
    assert len(kinds) >= 6, kinds  # (most edits are patched, the view unchanged: drawn partially)


def test_moving_the_object_that_bounds_the_scene_a_little_keeps_the_grid_and_draws_partially():
    """The object at the scene's edge moved a little out and back (the bounds move each time): the grid
    keeps its cells (it was laid out with half a cell to spare), the view keeps its rounded box, so each
    frame is partial and bit for bit the full frame. Before, the move out regrew the grid and both moves
    redrew every pixel."""
    scene = scenes.build("mixed", 1200, True, PARTIAL_SIZE)
    lo, hi = encode(scene, flat=True).bounds
    # (its lowest x halfway between the view box's lattice lines, whatever their step from 1/4 to 1)
    edge = scene.add(Sphere(0.8, position=(np.floor(lo[0] - 1.3) + 0.925, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)))
    partial, full = _renderers()
    _same_frames(_drawn(partial, scene), _drawn(full, scene), "first")
    dims, box = partial.scene.cells.dims, partial.view.box_lo.copy()
    start = edge.position
    for dx in (-0.05, 0.0, 0.04):
        edge.position = (start[0] + dx, *start[1:])
        _same_frames(_drawn(partial, scene), _drawn(full, scene), dx)
        assert partial.scene.last_update == "patched" and partial.partial, dx
        assert partial.scene.cells.dims == dims and np.array_equal(partial.view.box_lo, box), dx


@pytest.mark.parametrize("lo, hi", [((-10000.0, -1.0, -1.0), (10000.0, 1.0, 1.0)),  # a long row
                                    ((0.3, -2e-3, 5.0), (0.7, 2e-3, 5.25)), ((1e4, 1e4, 1e4), (1e4, 1e4, 1e4))])
def test_the_views_box_holds_the_bounds_and_stays_as_thin_as_they_are(lo, hi):
    """Rounded along each axis by its own extent: a long row's box is not 300 units tall (rounded by the
    diagonal it was, and the row of 10000 drew 10 times slower); a point stays a point."""
    from copper.gpu.renderer import VIEW_STEPS, view_box
    lo, hi = np.array(lo), np.array(hi)
    box_lo, box_hi = view_box(lo, hi)
    extent = hi - lo
    assert (box_lo <= lo).all() and (box_hi >= hi).all()
    assert (lo - box_lo <= 1.5 * extent / VIEW_STEPS).all() and (box_hi - hi <= 1.5 * extent / VIEW_STEPS).all()


def test_a_partial_frame_redraws_every_pixel_an_edit_changed_and_few_others():
    """A move (its shadow on the floor and the objects below), an add and a delete: the pixels a partial
    frame keeps (marked beforehand) are none of those that differ from the frame before, and most of the
    image; the others are the full frame's."""
    scene = scenes.build("mixed", 1200, True, PARTIAL_SIZE)
    (r,) = _renderers((True,))
    (full,) = _renderers((False,))
    before = _drawn(r, scene)
    ids, counts = np.unique(before.ids[before.ids > 0], return_counts=True)
    seen = int(ids[np.argmax(counts)])  # (the object that covers the most pixels)
    target = next(n for n in scene.root.children if n.id == seen)
    mark = np.array([255, 0, 255, 255], np.uint8)
    w, h = PARTIAL_SIZE
    edits = [lambda: setattr(target, "position", tuple(np.add(target.position, (0.4, 0.0, 0.3)))),
             lambda: scene.add(Sphere(0.6, position=tuple(np.add(target.position, (0.0, 0.9, 0.0))))),
             lambda: scene.remove(scene.root.children[-1])]
    for edit in edits:
        edit()
        r.device.queue.write_texture({"texture": r.targets["color"]}, np.tile(mark, w * h).tobytes(),
                                     {"bytes_per_row": 4 * w, "rows_per_image": h}, (w, h, 1))
        got = _drawn(r, scene)
        assert r.partial
        want = _drawn(full, scene)
        kept = (got.color == mark).all(axis=2)
        changed = (want.color != before.color).any(axis=2)
        assert changed.sum() > 10  # (the edit shows)
        assert not (kept & changed).any(), int((kept & changed).sum())
        assert np.array_equal(got.color[~kept], want.color[~kept])
        assert kept.mean() > 0.5, kept.mean()
        before = want


def test_splices_found_by_the_tracker_and_their_undo_match_a_full_rebuild(monkeypatch):
    """Adds and deletes at random places of a long root list, then their undo and redo by the journal: the
    patch finds the place from where the scene's tracker noted the list changed (a window of the few
    children concerned, not a comparison of the list whole), bit for bit a full build."""
    from copper.scene import Scene
    from copper.scene.nodes import replay
    rng = np.random.default_rng(21)
    device = default_device()
    scene = scenes.build("mixed", 1200, True, (320, 180))
    lo, hi = encode(scene, flat=True).bounds
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    windows = []
    real = Scene.children_window
    monkeypatch.setattr(Scene, "children_window", lambda s, *a: windows.append(real(s, *a)) or windows[-1])
    how = []

    def update():
        buffers.update(scene)
        how.append(buffers.last_update)
        _check(buffers, scene, set(), device)

    steps = []
    for step in range(6):
        scene._tracker.journal = []
        kids = scene.root.children
        plain = [i for i, c in enumerate(kids[:-1]) if isinstance(c, Primitive) and c.op != "intersect"
                 and isinstance(kids[i + 1], Primitive) and kids[i + 1].op != "intersect"]
        at = plain[int(rng.integers(len(plain)))]  # (an intersection taken out at the top: built whole)
        if step % 3 == 0:
            scene.add(Sphere(0.4, position=tuple(rng.uniform(lo + 1, hi - 1))), index=at)
        elif step % 3 == 1:
            scene.remove(kids[at])
        else:
            kids.insert(at, Sphere(0.3, position=tuple(rng.uniform(lo + 1, hi - 1))))
            del kids[at + 1]
        update()
        steps.append(scene._tracker.journal)
        scene._tracker.journal = None
    redo = []
    for journal in steps[:-4:-1]:  # the last three undone, one step at a time, then done again
        redo.append(replay(journal))
        update()
    for journal in redo[::-1]:
        replay(journal)
        update()
    assert how == ["patched"] * 12, how
    assert None not in windows and max(w[2] - w[0] for w in windows[:6]) <= 2, windows


def test_runs_after_a_splice_are_renumbered_in_blocks_as_one_pass_would(monkeypatch):
    """incremental._renumber against the rule it keeps (starts from the place on and ends beyond it move by
    the splice's count; a negative count wraps around as the GPU's sums do), in blocks smaller than the
    table so that a block with nothing to move, the first moved run inside a later block and a table's
    last short block all occur."""
    from copper.gpu import incremental
    rng = np.random.default_rng(5)
    for block, past, delta in [(8, 300, 1), (8, 300, -3), (6, 0, 2), (1 << 19, 500, -1), (8, 10**6, 1)]:
        monkeypatch.setattr(incremental, "RENUMBER", block)
        starts = np.sort(rng.integers(0, 600, 101)).astype(np.uint32)  # (early runs first: blocks skipped)
        table = np.stack([starts, starts + rng.integers(1, 4, len(starts)).astype(np.uint32)], axis=1)
        if past >= 2:  # (a run ending at the place stays; one starting there moves)
            table[len(table) // 2:len(table) // 2 + 2] = [(past - 2, past), (past, past + 1)]
        want = table.astype(np.int64)
        want[:, 0] += np.where(table[:, 0] >= past, delta, 0)
        want[:, 1] += np.where(table[:, 1] > past, delta, 0)
        moved = np.flatnonzero((table[:, 0] >= past) | (table[:, 1] > past))
        got = incremental._renumber(table, past, delta)
        assert table.tobytes() == (want % (1 << 32)).astype(np.uint32).tobytes(), (block, past, delta)
        assert got == (int(moved[0]) if len(moved) else None), (block, past, delta)
    assert incremental._renumber(np.zeros((0, 2), np.uint32), 5, 1) is None  # (a grid that lists nothing)


def _with_intersections(scene):
    """``scene`` with two intersections near the end of the root's list, spheres over the whole scene (so
    that they cut nothing away and the bounds stay), as in a scene cut to a shape at the top."""
    lo, hi = encode(scene, flat=True).bounds
    radius = float(np.linalg.norm(np.subtract(hi, lo)))
    for at in (-3, -7):
        scene.add(Sphere(radius, position=tuple((np.add(lo, hi) / 2).tolist()), op="intersect"),
                  index=len(scene.root.children) + at)
    return scene


def test_the_cells_where_a_top_level_item_is_listed_lie_in_its_box_of_cells():
    """incremental._listed_box (where a splice looks for runs that join or part) against the run table
    itself: every cell holding a run over a top-level item's first or last instruction lies in the box, and
    a listed primitive's box is exactly the cells that list it. Groups opened in the grid and
    intersections (listed everywhere) are among the items."""
    from copper.gpu import incremental
    program = encode(_with_intersections(scenes.build("mixed", 600, True, (320, 180))), flat=True)
    cells = world_grid.build(program)
    plan, items = cells.plan, program.items
    n_cells = int(np.prod(plan.dims))
    head = cells.words[:4 * n_cells].reshape(n_cells, 4).astype(np.int64)
    table = cells.words[4 * n_cells:].reshape(-1, 2).astype(np.int64)
    cell_of_run = np.repeat(np.arange(n_cells), head[:, 1])
    top = np.flatnonzero(items.parent < 0)
    kinds = {"opened": top[~plan.leaf[top]], "intersection": top[items.op[top] == world_grid.INTERSECT],
             "primitive": top[plan.listed[top] & ~items.group[top]]}
    assert all(len(v) for v in kinds.values()), {k: len(v) for k, v in kinds.items()}
    for kind, rows in kinds.items():
        for i in rows[:40].tolist():
            lo, hi = incremental._listed_box(plan, items, i, i)
            for x in (int(items.start[i]), int(items.end[i]) - 1):
                at = np.stack(np.unravel_index(cell_of_run[(table[:, 0] <= x) & (table[:, 1] > x)], tuple(plan.dims)),
                              axis=1)
                assert len(at) and (at >= lo).all() and (at <= hi).all(), (kind, i, x)
                if kind == "primitive":
                    assert (at.min(axis=0) == lo).all() and (at.max(axis=0) == hi).all(), (i, x)
                    assert len(at) == np.prod(hi - lo + 1), (i, x)


def test_splices_beside_groups_and_intersections_at_the_top_match_a_full_rebuild(monkeypatch):
    """Deletes and inserts of one primitive just before and just after top-level groups (opened in the grid)
    and intersections, where the runs on either side of the place join or part in the cells both list. The
    runs after the place are renumbered on the GPU (in a dispatch of several rows of workgroups here), so
    that the upload is the cells listed again, not the run table from the first renumbered run on."""
    from copper.gpu import incremental, scene_buffers
    monkeypatch.setattr(scene_buffers, "MAX_GROUPS", 5)
    patches = []
    real = incremental.patch
    monkeypatch.setattr(incremental, "patch", lambda *a, **k: patches.append(real(*a, **k)) or patches[-1])
    device = default_device()
    scene = _with_intersections(scenes.build("mixed", 1200, True, (320, 180)))
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    lo, hi = encode(scene, flat=True).bounds
    rng = np.random.default_rng(8)
    how, beside, uploaded, renumbered = [], [], 0, 0
    for step in range(8):
        kids = scene.root.children
        plain = [isinstance(c, Primitive) and c.op != "intersect" for c in kids]
        special = [isinstance(c, Group) if step % 4 < 2 else (isinstance(c, Primitive) and c.op == "intersect")
                   for c in kids]
        # a plain primitive with the special one just before it (even steps) or just after it (odd ones)
        at = [i for i in range(1, len(kids) - 1) if plain[i] and special[i - 1 if step % 2 == 0 else i + 1]]
        assert at, step
        i = at[int(rng.integers(len(at)))]
        beside.append(type(kids[i - 1 if step % 2 == 0 else i + 1]).__name__)
        if step % 3 == 2:
            scene.add(Sphere(0.4, position=tuple(rng.uniform(lo + 1, hi - 1))), index=i)
        else:
            scene.remove(kids[i])
        buffers.update(scene)
        how.append(buffers.last_update)
        what = patches[-1][2]
        assert what.renumber is not None, step
        uploaded += buffers.uploaded
        renumbered += 4 * (len(buffers.cells.words) - what.renumber.first)  # (what uploading them would take)
        _check(buffers, scene, set(), device)
    assert how == ["patched"] * 8, how
    assert beside.count("Group") == 4, beside
    assert uploaded < 0.5 * renumbered, (uploaded, renumbered)
