"""The world grid of pruned instruction lists: what makes a step's cost follow what is near it.

The scene's box is cut into cells (about CELLS_PER_PRIMITIVE a primitive). Each cell lists, in fold order,
the nodes (``Program.items`` of a ``flat`` encoding) whose box comes within ``margin + 1.25 k`` of the cell,
as runs of instructions; a point folds only its cell's runs, and the result is capped by ``clear``, a lower
bound of the distance to everything the cell leaves out. A group wider than a cell is opened: its PUSH and
POP are listed wherever one of its children is, and its children are listed one by one, so a cluster, or a
group holding the whole scene, is pruned like the top level. Why the pruned fold is exact near the surface
(the idea of Lipschitz pruning, Barbier et al. 2025):

- a left-out union lies at least ``margin + 1.25 k`` away, so it changes the fold only where the fold is
  already farther than ``margin`` (a smooth union lowers a value by at most k / 4);
- a left-out subtraction changes it only where it is deeper inside than ``margin``;
- an intersection changes everything outside it, so it is listed wherever its parent is.

So the pruned fold equals the full one wherever either is within ``margin`` of the surface, and elsewhere
both are beyond it. Capping by ``clear`` (``margin``, plus the empty cells in between where nothing is
listed) makes the value a lower bound everywhere, a safe step for the sphere tracer. The margin is one cell,
and at least EXACT_WITHIN (the reach of the renderer's soft shadows): a ray crosses an empty cell in one or
two steps.

A point outside the grid uses the nearest cell, and ``sqrt(d^2 + clear^2)`` with d its distance to the
grid: every left-out union lies inside the grid, and projecting onto a convex set brings points no closer.

One flat ``array<u32>`` holds it all (``wgsl/scene.wgsl``): four words a cell (first run, run count, clear
as f32 bits, 0), then two words a run (first instruction, end). Without acceleration the grid is one cell
with one run over the whole list, and nothing is capped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..sdf.operators import FAR
from .program import OP_CODES, STACK, Program

EXACT_WITHIN = 1.0  # world units: the margin is at least this (wgsl/render.wgsl's SHADOW_REACH needs it)
CELLS_PER_PRIMITIVE = 16  # the grid's budget of cells for each primitive ...
MAX_CELLS = 1 << 18  # ... up to this many (4 MB of headers)
MAX_DIM = 4096
SMOOTH_REACH = 1.25  # a smooth op of radius k reaches k beyond its box, and lowers the value by k / 4
INTERSECT = OP_CODES["intersect"]
STACK_LEVELS = STACK + 1  # nesting is at most this deep


@dataclass
class Grid:
    """The grid as the shader reads it: ``words`` (uint32), and its placement for the SceneInfo header."""

    words: np.ndarray
    dims: tuple[int, int, int]
    origin: np.ndarray
    cell: np.ndarray  # the edge lengths of a cell

    @property
    def cells(self) -> int:
        return self.dims[0] * self.dims[1] * self.dims[2]


def whole(count: int) -> Grid:
    """One cell, one run over all ``count`` instructions, no cap: the unpruned fold."""
    words = np.array([0, 1, np.float32(FAR).view(np.uint32), 0, 0, count], dtype=np.uint32)
    return Grid(words, (1, 1, 1), np.zeros(3), np.ones(3))


def layout(lo: np.ndarray, hi: np.ndarray, primitives: int) -> tuple[np.ndarray, np.ndarray]:
    """Cells along each axis and the edges of a cell for a grid over ``lo..hi``: near-cubic cells, about
    CELLS_PER_PRIMITIVE of them a primitive, at most MAX_CELLS."""
    extent = np.maximum(hi - lo, 1e-3)
    budget = min(MAX_CELLS, CELLS_PER_PRIMITIVE * max(primitives, 1))
    side = (np.prod(extent) / budget) ** (1 / 3)
    dims = np.clip(np.ceil(extent / side), 1, MAX_DIM).astype(np.int64)
    return dims, extent / dims


def build(program: Program) -> Grid:
    """The pruned grid of ``program`` (encoded ``flat``)."""
    items = program.items
    if items is None or program.bounds is None or len(items) < 2:
        return whole(program.count)
    lo, hi = (np.asarray(b, np.float64) for b in program.bounds)
    dims, cell = layout(lo, hi, items.primitives)
    n_cells = int(np.prod(dims))
    margin = max(float(cell.max()), EXACT_WITHIN)
    n = len(items)

    # A group wider than a cell is opened: its children are listed one by one, inside its PUSH and POP
    # (intersections stay whole). Items come in instruction order, so parents come before children.
    empty = ~np.all(items.lo <= items.hi, axis=1)
    intersect = items.op == INTERSECT
    leaf = ~items.group | empty | intersect | ((items.hi - items.lo).max(axis=1) <= cell.max())
    top = items.parent < 0
    parent = np.maximum(items.parent, 0)
    active, depth = top.copy(), np.zeros(n, np.int64)
    for _ in range(STACK_LEVELS):
        active = top | (active[parent] & ~leaf[parent])
        depth = np.where(top, 0, depth[parent] + 1)
    listed_leaf = active & leaf & ~empty & ~intersect

    # leaves: the cells their box grown by the margin and 1.25 k reaches
    reach = margin + SMOOTH_REACH * items.k
    first = np.clip(np.floor((items.lo - reach[:, None] - lo) / cell).astype(np.int64), 0, dims - 1)
    last = np.clip(np.floor((items.hi + reach[:, None] - lo) / cell).astype(np.int64), 0, dims - 1)
    span = np.maximum(last - first + 1, 0)
    base = (first[:, 0] * dims[1] + first[:, 1]) * dims[2] + first[:, 2]
    # the cells of a block: its corner's index plus a pattern that only its shape decides
    shapes, shape_of = np.unique(span[listed_leaf], axis=0, return_inverse=True)
    chosen = np.nonzero(listed_leaf)[0]
    cell_parts, item_parts = [], []
    for j, (sx, sy, sz) in enumerate(shapes):
        sel = chosen[shape_of.ravel() == j]
        pattern = ((np.arange(sx)[:, None, None] * dims[1] + np.arange(sy)[None, :, None]) * dims[2]
                   + np.arange(sz)[None, None, :]).ravel()
        cell_parts.append((base[sel, None] + pattern).ravel())
        item_parts.append(np.repeat(sel, len(pattern)))
    cell_of = np.concatenate(cell_parts) if cell_parts else np.zeros(0, np.int64)
    item = np.concatenate(item_parts) if item_parts else np.zeros(0, np.int64)

    # opened groups: every cell one of their children is listed in, deepest first
    leaf_keys = cell_of * n + item
    by_depth = [leaf_keys[depth[item] == d] for d in range(int(depth.max()) + 1)]
    for d in range(len(by_depth) - 2, -1, -1):
        child = by_depth[d + 1]
        shells = np.unique((child // n) * n + items.parent[child % n])
        by_depth[d] = np.concatenate([by_depth[d], shells])
    keys = np.concatenate(by_depth)
    shell_keys = keys[~leaf[keys % n]]

    # intersections: every cell their parent is listed in (the top level: all of them)
    inter = np.nonzero(active & intersect)[0]
    if len(inter):
        at_top = inter[top[inter]]
        extra = [(np.arange(n_cells)[None, :] * n + at_top[:, None]).ravel()]
        inner = inter[~top[inter]]
        if len(inner):
            shell_cell, shell_item = shell_keys // n, shell_keys % n
            for j in inner:  # rare: one array operation each
                extra.append(shell_cell[shell_item == items.parent[j]] * n + j)
        keys = np.concatenate([keys, *extra])

    # runs of instructions, sorted by cell and then position: a leaf's whole range; a shell's PUSH and POP
    it = keys % n
    is_shell = ~leaf[it]
    run_end = np.arange(1, program.count + 1)  # where a run starting at each instruction ends
    run_end[items.start[leaf]] = items.end[leaf]
    width = program.count + 1
    cells_of = keys // n
    runs = np.concatenate([cells_of * width + items.start[it], cells_of[is_shell] * width + items.end[it[is_shell]] - 1])
    runs.sort()
    run_cell, run_start = runs // width, runs % width
    # runs that continue one another merge
    new_run = np.ones(len(runs), bool)
    new_run[1:] = (run_cell[1:] != run_cell[:-1]) | (run_start[1:] != run_end[run_start[:-1]])
    at = np.nonzero(new_run)[0]
    ends = run_end[run_start[np.append(at[1:], len(runs)) - 1]]
    counts = np.bincount(run_cell[at], minlength=n_cells)
    starts = np.cumsum(counts) - counts

    listed = (counts > 0).reshape(tuple(dims))
    if not listed.any():  # nothing can draw: every item is an empty union or cut
        clear = np.full(n_cells, FAR)
    elif listed.all():
        clear = np.full(n_cells, margin)
    else:  # empty cells: the margin plus the whole cells between them and the nearest listed one
        between = np.maximum(ndimage.distance_transform_cdt(~listed, metric="chessboard") - 1, 0)
        clear = margin + between.ravel() * float(cell.min())

    words = np.zeros(4 * n_cells + 2 * len(at), dtype=np.uint32)
    head = words[:4 * n_cells].reshape(n_cells, 4)
    head[:, 0], head[:, 1] = starts, counts
    head[:, 2] = clear.astype(np.float32).view(np.uint32)
    table = words[4 * n_cells:].reshape(-1, 2)
    table[:, 0], table[:, 1] = run_start[at], ends
    return Grid(words, tuple(int(d) for d in dims), lo, cell)
