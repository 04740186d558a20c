"""The array algorithms behind the flat encoding and the world grid (no GPU): each against a plain reference."""

import numpy as np
import pytest
from random_scenes import random_scene

from copper.gpu import grid
from copper.gpu.program import CODE_POP, CODE_PUSH, JUMP_SHIFT, encode
from copper.scene import Group
from copper.sdf.primitives import SPECS


def _flat_reference(node, out, top=True):
    """(code, node id) of each instruction of the flat encoding, by walking the tree."""
    if not isinstance(node, Group):
        out.append((SPECS[node.kind].code, node.id))
        return out
    kids = [c for c in node.children if c.visible]
    if top:
        for c in kids:
            _flat_reference(c, out, False)
    elif kids or node.op == "intersect":
        out.append((CODE_PUSH, node.id))
        for c in kids:
            _flat_reference(c, out, False)
        out.append((CODE_POP, node.id))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_flat_encoding_places_every_node_in_fold_order(seed):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, n=int(rng.integers(1, 20)), depth=3)
    for node in list(scene.root.walk())[1:]:
        if rng.random() < 0.1:
            node.visible = False
    program = encode(scene, flat=True)
    code = program.records["code"]
    assert list(zip(code[:, 0].tolist(), code[:, 2].tolist())) == _flat_reference(scene.root, [])
    items = program.items
    assert np.all(items.start[1:] > items.start[:-1])
    assert np.array_equal(items.group, code[items.start, 0] == CODE_PUSH)
    # a PUSH jumps past its POP, and an item's parent encloses it
    assert np.all(code[items.start[items.group], 3] >> JUMP_SHIFT == items.end[items.group])
    inner = items.parent >= 0
    assert np.all(items.start[items.parent[inner]] < items.start[inner])
    assert np.all(items.end[inner] < items.end[items.parent[inner]])


def test_block_keys_are_the_cells_of_each_block(rng):
    dims = np.array([7, 5, 6])
    for dtype in (np.int64, np.uint32):
        first = rng.integers(0, dims, (40, 3))
        span = rng.integers(1, dims - first + 1)
        width = 1 << 24 if dtype == np.uint32 else 1000  # 32 bits: keys below 2^32, running sums wrap
        offset = rng.integers(0, width, 40)
        expect = [((x * dims[1] + y) * dims[2] + z) * width + o
                  for (fx, fy, fz), (sx, sy, sz), o in zip(first, span, offset)
                  for x in range(fx, fx + sx) for y in range(fy, fy + sy) for z in range(fz, fz + sz)]
        keys = grid._block_keys(first, span, dims, width, offset, dtype)
        assert keys.dtype == dtype and keys.tolist() == expect


def _runs_reference(program, plan) -> list[list[list[int]]]:
    """Each cell's runs ([first instruction, end], in order) by the grid's rules, in plain Python: a listed
    leaf wherever its reach covers the cell; an opened group's PUSH and POP wherever one of its children
    (a listed leaf or an opened group) is listed; an intersection listed with its parent (everywhere at the
    top level); runs that touch merged."""
    items = program.items
    nx, ny, nz = (int(d) for d in plan.dims)
    runs: list[set] = [set() for _ in range(nx * ny * nz)]
    where: dict[int, set] = {}  # the cells an item is listed in
    for i in np.flatnonzero(plan.listed).tolist():
        (fx, fy, fz), (lx, ly, lz) = plan.first[i], plan.last[i]
        where[i] = {(x * ny + y) * nz + z for x in range(fx, lx + 1) for y in range(fy, ly + 1)
                    for z in range(fz, lz + 1)}
    opened = [i for i in range(len(items)) if plan.active[i] and not plan.leaf[i]]
    for g in sorted(opened, key=lambda i: -plan.depth[i]):
        where[g] = set().union(*(where.get(j, set()) for j in np.flatnonzero(items.parent == g).tolist()))
    for i, cells in where.items():
        start, end = int(items.start[i]), int(items.end[i])
        for c in cells:
            runs[c] |= {(start, end)} if plan.leaf[i] else {(start, start + 1), (end - 1, end)}
    for i in np.flatnonzero(plan.active & (items.op == grid.INTERSECT)).tolist():
        p = int(items.parent[i])
        for c in range(len(runs)) if p < 0 else where.get(p, ()):
            runs[c].add((int(items.start[i]), int(items.end[i])))
    out = []
    for cell in runs:
        merged: list[list[int]] = []
        for a, b in sorted(cell):
            if merged and merged[-1][1] == a:
                merged[-1][1] = b
            else:
                merged.append([a, b])
        out.append(merged)
    return out


@pytest.mark.parametrize("seed", range(10))
def test_window_runs_are_the_cells_lists_by_the_rules(seed):
    """The runs of the whole grid and of a box of it, and the grid's words, against the plain reference,
    in scenes with opened groups, intersections at every depth, planes and modifiers."""
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, n=int(rng.integers(6, 30)), depth=3, stretch=seed % 2 == 1,
                         planes=0.1 if seed % 3 == 0 else 0.0, modified=0.2 if seed % 3 == 1 else 0.0)
    program = encode(scene, flat=True)
    plan = grid.plan(program)
    reference = _runs_reference(program, plan)
    dims = np.asarray(plan.dims)
    counts, table = grid.window_runs(program, plan, np.zeros(3, np.int64), dims)
    assert counts.tolist() == [len(r) for r in reference]
    assert table.tolist() == [run for cell in reference for run in cell]
    assert (counts > 1).any() and len(table) > len(counts)  # (cells of several runs, so merging is tested)
    w0 = rng.integers(0, dims)
    wdims = rng.integers(1, dims - w0 + 1)
    box = [reference[(x * dims[1] + y) * dims[2] + z] for x in range(w0[0], w0[0] + wdims[0])
           for y in range(w0[1], w0[1] + wdims[1]) for z in range(w0[2], w0[2] + wdims[2])]
    counts_w, table_w = grid.window_runs(program, plan, w0, wdims)
    assert counts_w.tolist() == [len(r) for r in box] and table_w.tolist() == [run for cell in box for run in cell]
    # the words: assembled in the runs' own buffer (build) as from a table of their own
    words = grid.build(program).words
    n_cells = len(counts)
    copied = grid.assemble(plan, counts, table.copy(), grid.clearance(plan, counts > 0)).words
    assert words.tobytes() == copied.tobytes()
    head = words[:4 * n_cells].reshape(n_cells, 4)
    assert head[:, 1].tolist() == counts.tolist() and not head[:, 3].any()
    assert head[:, 0].tolist() == (np.cumsum(counts) - counts).tolist()
    assert words[4 * n_cells:].tolist() == table.ravel().tolist()


def test_window_runs_under_a_profiler():
    """A tracer (a profiler's, coverage's) holds references to a frame's locals, so the runs' buffer cannot
    grow in place: the same runs come out anyway (it raised ValueError from inside numpy before)."""
    import cProfile

    rng = np.random.default_rng(3)
    scene = random_scene(rng, n=20, depth=3, stretch=False, planes=0.0, modified=0.0)
    program = encode(scene, flat=True)
    plan = grid.plan(program)
    dims = np.asarray(plan.dims)
    counts, table = grid.window_runs(program, plan, np.zeros(3, np.int64), dims)
    assert len(table) > len(counts[counts > 0])  # (shells' runs after the leaves': the buffer must grow)
    profiler = cProfile.Profile()
    counts_p, table_p = profiler.runcall(grid.window_runs, program, plan, np.zeros(3, np.int64), dims)
    assert counts_p.tolist() == counts.tolist() and table_p.tolist() == table.tolist()
