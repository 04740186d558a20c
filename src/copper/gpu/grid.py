"""The world grid of pruned instruction lists: what makes a step's cost follow what is near it.

The scene's box is cut into cells (about CELLS_PER_PRIMITIVE a primitive; after edits that moved the bounds,
a box of whole cells that holds them: ``reframe``, ``regrid``). Each cell lists, in fold order,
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
and at least ``shadow_reach`` (the reach of the renderer's soft shadows and occlusion, relative to the sizes of
the primitives so that it holds at any scale) or what the caller asks for (the mesher: a few voxels): a ray
crosses an empty cell in one or two steps.

A point outside the grid uses the nearest cell, and ``sqrt(d^2 + clear^2)`` with d its distance to the
grid: every left-out union lies inside the grid, and projecting onto a convex set brings points no closer.

One flat ``array<u32>`` holds it all (``wgsl/scene.wgsl``): four words a cell (first run, run count, clear
as f32 bits, 0), then two words a run (first instruction, end). Without acceleration the grid is one cell
with one run over the whole list, and nothing is capped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..sdf.operators import FAR
from .program import CODE, CODE_PUSH, MISC, OP_CODES, STACK, Program

EXACT_WITHIN = 1.0  # typical primitive sizes: the margin is at least this (wgsl/render.wgsl's reach())
CELLS_PER_PRIMITIVE = 16  # the grid's budget of cells for each primitive ...
# ... up to this many (16 MB of headers): from 65536 primitives on the cells grow coarser than the budget.
# At 1 << 18, mixed 100000 folded 599 primitives a pixel (2.6 cells a primitive); at 1 << 20, 252 (1 << 21:
# 225, for twice the memory and a slower add, whose upload runs from the first changed cell on)
MAX_CELLS = 1 << 20
# Scenes of MIN_CELLS_FROM primitives or more get at least MIN_CELLS cells (1 MB of headers), but none
# finer than FINEST times the margin's least reach (finer cells list no fewer: a cell lists what comes
# within the margin of it). On an H200 at 1920x1080, mixed 1000 (64 cells a primitive against 16) drew in
# 4.14 ms against 4.79. Fewer primitives keep CELLS_PER_PRIMITIVE: the demo's 16, in groups that cells
# of half a unit would open, drew 18 % slower on lavapipe with them.
MIN_CELLS = 1 << 16
MIN_CELLS_FROM = 100
FINEST = 0.5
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
    margin: float = FAR  # world units: the fold is exact where it lies within this of the surface
    plan: Plan | None = None  # how the items are listed (what copper.gpu.incremental patches)
    # runs of the table that no cell points to (a patch writes a cell's grown list after the last run
    # instead of moving every run after it: copper.gpu.incremental._splice); ``pack`` leaves none
    dead: int = 0

    @property
    def cells(self) -> int:
        return self.dims[0] * self.dims[1] * self.dims[2]

    @property
    def frame(self) -> Frame | None:
        """Where its cells lie, for ``build``'s ``frame`` (None: one cell lists everything)."""
        return None if self.plan is None else (self.origin, self.cell, np.asarray(self.dims, np.int64))


Frame = tuple  # (origin (3,), cell (3,), dims (3,)): where a grid's cells lie, Grid.frame


@dataclass
class Plan:
    """How a program's items are listed in the grid: the layout, which items are listed whole (``listed``,
    between cells ``first`` and ``last`` along each axis) and which groups are opened, at what depth."""

    lo: np.ndarray
    cell: np.ndarray
    dims: np.ndarray
    margin: float
    leaf: np.ndarray  # listed whole where listed at all (a primitive, a small group, an intersection)
    listed: np.ndarray  # a leaf listed by its box (not empty, not an intersection, not in a leaf group)
    active: np.ndarray  # listed: a listed leaf, an opened group, or an intersection listed with its parent
    depth: np.ndarray
    first: np.ndarray  # (n, 3) the cells a listed leaf's box grown by its reach spans, inclusive
    last: np.ndarray


def whole(count: int) -> Grid:
    """One cell, one run over all ``count`` instructions, no cap: the unpruned fold."""
    words = np.array([0, 1, np.float32(FAR).view(np.uint32), 0, 0, count], dtype=np.uint32)
    return Grid(words, (1, 1, 1), np.zeros(3), np.ones(3))


def layout(lo: np.ndarray, hi: np.ndarray, primitives: int, reach: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Cells along each axis and the edges of a cell for a grid over ``lo..hi``: near-cubic cells, about
    CELLS_PER_PRIMITIVE of them a primitive, at least MIN_CELLS (from MIN_CELLS_FROM primitives on) and at
    most MAX_CELLS, with edges no shorter than FINEST times ``reach`` (the least margin: ``shadow_reach``,
    or what the caller asks)."""
    extent = np.maximum(hi - lo, 1e-3)
    budget = min(MAX_CELLS, max(MIN_CELLS if primitives >= MIN_CELLS_FROM else 0,
                                CELLS_PER_PRIMITIVE * max(primitives, 1)))
    side = max((np.prod(extent) / budget) ** (1 / 3), FINEST * reach)
    dims = np.clip(np.ceil(extent / side), 1, MAX_DIM).astype(np.int64)
    return dims, extent / dims


def exclusive_sum(counts: np.ndarray) -> np.ndarray:
    """Where each of consecutive runs of ``counts`` entries begins."""
    return np.cumsum(counts) - counts


def _block_keys(first: np.ndarray, span: np.ndarray, dims: np.ndarray, width: int, offset: np.ndarray,
                dtype) -> np.ndarray:
    """``cell * width + offset`` for every cell of each block (corner cell ``first``, ``span`` cells along
    each axis: both (m, 3); ``offset`` (m,)), concatenated block by block with z fastest.

    Nested expansions, x-slabs, then their y-rows: each repeats a value of the level above and adds a
    running index times a stride; the rows' z-cells are then one running sum over the output (a step of
    the z stride within a row, a jump at each row's start), so the cost is a few passes over the rows and
    two over the output whatever the blocks' shapes (no loop over shapes or blocks). Only the output is
    in ``dtype``: in 32 bits, the values and the running sum may wrap around, their sums are still right."""
    sx, sy, sz = span[:, 0], span[:, 1], span[:, 2]
    stride_z = width
    stride_y = int(dims[2]) * stride_z
    stride_x = int(dims[1]) * stride_y
    base = first[:, 0] * stride_x + first[:, 1] * stride_y + first[:, 2] * stride_z + offset
    # entry j of a level, within a parent whose entries begin at o: the parent's value + (j - o) * stride
    slab = np.repeat(base - exclusive_sum(sx) * stride_x, sx) + np.arange(int(sx.sum())) * stride_x
    sy, sz = np.repeat(sy, sx), np.repeat(sz, sx)
    row = np.repeat(slab - exclusive_sum(sy) * stride_y, sy) + np.arange(int(sy.sum())) * stride_y
    sz = np.repeat(sz, sy)  # each row's first key and its length
    keys = np.full(int(sz.sum()), stride_z, dtype)
    if len(row):
        # a row's first key is the last key of the row before plus the jump between them
        keys[exclusive_sum(sz)[1:]] = (row[1:] - row[:-1] - (sz[:-1] - 1) * stride_z).astype(dtype)
        keys[0] = row[0]
        np.add.accumulate(keys, out=keys)
    return keys


def _unique_sorted(keys: np.ndarray) -> np.ndarray:
    """The distinct values of ``keys``, ascending (np.unique without its overheads; sorts in place)."""
    keys.sort()
    keep = np.ones(len(keys), bool)
    np.not_equal(keys[1:], keys[:-1], out=keep[1:])
    return keys.take(np.flatnonzero(keep))  # (an index array: a boolean mask this irregular is slower)


def leaves(items, cell: np.ndarray, rows=slice(None)) -> tuple[np.ndarray, np.ndarray]:
    """Which items (of ``rows``) are listed whole wherever they are listed: primitives, groups no wider
    than a cell, empty ones, intersections and nodes with modifiers (whose children's boxes lie in the
    unmodified space) (the rest are opened); and which are empty."""
    size = items.hi[rows] - items.lo[rows]
    empty = (size[:, 0] < 0) | (size[:, 1] < 0) | (size[:, 2] < 0)  # (lo > hi somewhere)
    widest = np.maximum(np.maximum(size[:, 0], size[:, 1]), size[:, 2])
    whole = ~items.group[rows] | empty | (items.op[rows] == INTERSECT) | (widest <= cell.max())
    if items.modified is not None:
        whole |= items.modified[rows]
    return whole, empty


def primitive_halves(data: np.ndarray) -> np.ndarray:
    """The largest box half-extent of each primitive among instructions ``data``, the finite ones (a
    plane's box has no size: infinite in float32): what typical_size takes the median of."""
    prim = data.view(np.int32)[:, CODE] < CODE_PUSH
    half = data[prim, MISC + 1:MISC + 4].max(axis=1)
    return half[np.isfinite(half)]


def typical_size(program: Program) -> float:
    """The median of the primitives' largest box half-extents (world units; 1 with no primitive): the
    scene's own unit of length, which the renderer's shadows and occlusion and the grid's margin follow.
    Kept on the program (its grid, the renderer's view and SceneBuffers each ask; copper.gpu.incremental
    forgets it before patching the program in place)."""
    found = program.__dict__.get("_typical_size")
    if found is not None:
        return found
    half = primitive_halves(program.data)
    found = float(np.median(half)) if len(half) else 1.0
    program.__dict__["_typical_size"] = found
    return found


def shadow_reach(program: Program) -> float:
    """World units from the surface within which the grid's pruned field is exact whatever the caller
    asks for: the renderer's soft shadows and occlusion reach this far. A power of two times
    EXACT_WITHIN near the typical size, so that an edit seldom changes it (an edit that does is built
    whole: SceneBuffers)."""
    return EXACT_WITHIN * 2.0 ** round(math.log2(max(typical_size(program), 1e-30)))


def reach(items, rows: np.ndarray, plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """The first and last cells (inclusive, (m, 3)) that the boxes of items ``rows``, grown by the margin
    and 1.25 k, reach."""
    return reach_cells(plan, items.lo[rows], items.hi[rows], items.k[rows])


def reach_cells(plan: Plan, lo: np.ndarray, hi: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``reach`` of boxes ``lo .. hi`` ((m, 3) each) of smooth radius ``k``."""
    grow = (plan.margin + SMOOTH_REACH * k)[:, None]
    corners = np.concatenate([lo - grow, hi + grow])
    # (clipped before the cast: an unbounded box's corners lie far beyond any integer)
    corners = np.clip(np.floor((corners - plan.lo) / plan.cell), 0, plan.dims - 1).astype(np.int64)
    return corners[:len(lo)], corners[len(lo):]


def plan(program: Program, exact_within: float = 0.0, frame: Frame | None = None) -> Plan | None:
    """How ``program``'s items (a ``flat`` encoding) are listed, exact within at least ``exact_within``
    world units of the surface; None where one cell lists them all. ``frame``: the cells to list them in
    (one that holds the bounds: see ``reframe``); by default ``layout``'s, over the bounds."""
    items = program.items
    if items is None or program.bounds is None or len(items) < 2:
        return None
    if frame is None:
        lo, hi = (np.asarray(b, np.float64) for b in program.bounds)
        least = max(shadow_reach(program), exact_within)
        # (laid out over the bounds grown by half a cell: an edit that moves them by less keeps the cells)
        pad = 0.5 * layout(lo, hi, items.primitives, least)[1]
        lo = lo - pad
        dims, cell = layout(lo, hi + pad, items.primitives, least)
    else:
        lo, cell, dims = frame
    margin = max(float(cell.max()), shadow_reach(program), exact_within)
    n = len(items)
    # A group wider than a cell is opened: its children are listed one by one, inside its PUSH and POP
    # (intersections stay whole). Items come in instruction order, so parents come before children; the
    # nesting is at most STACK_LEVELS deep, and once a pass changes nothing the next would not either.
    leaf, empty = leaves(items, cell)
    intersect = items.op == INTERSECT
    top = items.parent < 0
    parent = np.maximum(items.parent, 0)
    opens = ~leaf[parent]
    active, depth = top.copy(), np.zeros(n, np.int64)
    for _ in range(STACK_LEVELS):
        next_active = top | (active[parent] & opens)
        next_depth = np.where(top, 0, depth[parent] + 1)
        if np.array_equal(next_active, active) and np.array_equal(next_depth, depth):
            break
        active, depth = next_active, next_depth
    out = Plan(lo, cell, dims, margin, leaf, active & leaf & ~empty & ~intersect, active, depth,
               np.zeros((n, 3), np.int64), np.zeros((n, 3), np.int64))
    rows = np.flatnonzero(out.listed)
    out.first[rows], out.last[rows] = reach(items, rows, out)
    return out


def build(program: Program, exact_within: float = 0.0, frame: Frame | None = None) -> Grid:
    """The pruned grid of ``program`` (encoded ``flat``), exact within at least ``shadow_reach(program)``
    and ``exact_within`` world units of the surface, over ``frame``'s cells (``plan``).

    It runs on every edit that copper.gpu.incremental cannot patch, so it is array operations over the
    (cell, item) pairs throughout: one sort to find the distinct shells of each depth, one to put all runs
    in order."""
    p = plan(program, exact_within, frame)
    if p is None:
        return whole(program.count)
    counts, runs = window_runs(program, p, np.zeros(3, np.int64), p.dims, head=4 * int(np.prod(p.dims)))
    return assemble(p, counts, runs, clearance(p, counts > 0))


def window_runs(program: Program, plan: Plan, w0: np.ndarray, wdims: np.ndarray, head: int = 0
                ) -> tuple[np.ndarray, np.ndarray]:
    """The runs of the cells ``w0 .. w0 + wdims - 1`` (a box of the grid): how many each cell has (in the
    box's own cell order, z fastest) and them all ((m, 2): first instruction, end), cell by cell;
    ``head``: words of room before the table in its buffer (the grid's header: see ``assemble``).

    What a cell lists depends only on what reaches that cell, so a box of cells is listed alike whether
    it is the whole grid or the part that an edit touched."""
    items = program.items
    n = len(items)
    n_cells = int(np.prod(wdims))
    active, depth, leaf = plan.active, plan.depth, plan.leaf
    w1 = w0 + wdims - 1

    # Every (cell, instruction that starts a run there) is one integer key, cell * width + instruction, in
    # 32 bits where they fit (sorts and arithmetic twice as fast); unsigned, so that the sums that build
    # them may wrap around on the way, as unsigned sums are defined to
    width = program.count + 1
    start, end = items.start, items.end
    key_type = np.uint32 if n_cells * width < 2**32 else np.int64

    # leaves: the cells of the box their box grown by the margin and 1.25 k reaches (sorted by depth, so
    # that each depth's are one slice)
    # (an axis at a time, the later ones on what the earlier left: a window of a few cells tests every
    # item on one axis alone)
    reach_first, reach_last = plan.first, plan.last
    chosen = np.flatnonzero(plan.listed & (reach_first[:, 0] <= w1[0]) & (reach_last[:, 0] >= w0[0]))
    for axis in (1, 2):
        chosen = chosen[(reach_first[chosen, axis] <= w1[axis]) & (reach_last[chosen, axis] >= w0[axis])]
    f, la = reach_first[chosen], reach_last[chosen]
    order = np.argsort(depth[chosen], kind="stable")
    chosen, f, la = chosen[order], f[order], la[order]
    first = np.maximum(f, w0) - w0
    span = np.minimum(la, w1) - w0 - first + 1
    per_leaf = span[:, 0] * span[:, 1] * span[:, 2]
    leaf_keys = _block_keys(first, span, wdims, width, start[chosen], key_type)
    levels = int(depth.max()) + 1
    by_depth = np.searchsorted(depth[chosen], np.arange(levels + 1))  # chosen[by_depth[d]:by_depth[d + 1]]

    # opened groups: every cell one of their children is listed in, deepest first (a child's shells are
    # candidates for its parent's). Their keys here are slot * n_cells + cell, slot the group's rank among
    # the opened ones, so that they are small; a sort removes the repeats.
    opened = np.flatnonzero(active & ~leaf)
    slot_type = np.uint32 if len(opened) * n_cells < 2**32 else np.int64
    slot_of = np.zeros(n if len(opened) else 1, np.int64)
    slot_of[opened] = np.arange(len(opened))

    def parent_slot(rows: np.ndarray) -> np.ndarray:  # (the slot of each row's parent, times n_cells)
        parents = np.maximum(items.parent[rows], 0) if len(opened) else np.zeros(len(rows), np.int64)
        return (slot_of[parents] * n_cells).astype(slot_type)
    leaf_at = np.concatenate([[0], np.cumsum(per_leaf)])[by_depth]  # leaf_keys[leaf_at[d]:leaf_at[d + 1]]
    shell_keys, shell_cells, shell_items = [], [], []
    found = np.zeros(0, slot_type)  # the candidates that the shells of the level below make
    for d in range(levels - 2, -1, -1):
        leaves_d = slice(by_depth[d + 1], by_depth[d + 2])
        candidates = (leaf_keys[leaf_at[d + 1]:leaf_at[d + 2]] // width).astype(slot_type)
        candidates += np.repeat(parent_slot(chosen[leaves_d]), per_leaf[leaves_d])
        found = _unique_sorted(np.concatenate([candidates, found]))
        slot = found // n_cells
        shell_cell = found - slot * n_cells
        shell_item = opened[slot]
        found = shell_cell + parent_slot(shell_item)
        shell_cells.append(shell_cell)
        shell_items.append(shell_item)
        row = shell_cell.astype(key_type) * width
        shell_keys += [row + start[shell_item].astype(key_type), row + (end[shell_item] - 1).astype(key_type)]

    # intersections: every cell their parent is listed in (the top level: all of them)
    inter_keys = []
    inter = np.flatnonzero(active & (items.op == INTERSECT))
    top = items.parent[inter] < 0
    at_top, inner = inter[top], inter[~top]
    if len(at_top):
        every = np.arange(n_cells)[None, :] * width
        inter_keys.append((every + start[at_top][:, None]).ravel().astype(key_type))
    if len(inner) and shell_items:
        shell_cell, shell_item = np.concatenate(shell_cells), np.concatenate(shell_items)
        kids = np.bincount(items.parent[inner], minlength=n)  # how many intersections each group holds
        with_kids = np.flatnonzero(kids[shell_item])  # the shells of groups that hold some
        shell_cell, shell_item = shell_cell[with_kids], shell_item[with_kids]
        per_shell = kids[shell_item]
        inner = inner[np.argsort(items.parent[inner], kind="stable")]  # grouped by parent
        first_kid = exclusive_sum(kids)[shell_item]  # where the shell's group's ones begin
        kid = np.repeat(first_kid - exclusive_sum(per_shell), per_shell) + np.arange(int(per_shell.sum()))
        inner = inner[kid]
        row = np.repeat(shell_cell.astype(key_type), per_shell) * width
        inter_keys.append(row + start[inner].astype(key_type))

    # runs of instructions, sorted by cell and then position: a leaf's whole range; a shell's PUSH and POP.
    # Where a run stops, as a key, is one instruction on, but the whole range on for a leaf group or an
    # intersection: looked up by the run's first instruction.
    # (the others after the leaves' in one buffer: the leaves' are most of them, and not copied)
    more = sum(len(k) for k in shell_keys) + sum(len(k) for k in inter_keys)
    runs = leaf_keys
    del leaf_keys  # (so that the buffer has one reference and may grow in place: resize checks)
    if more:
        try:
            runs.resize(len(runs) + more)
        except ValueError:  # (another reference to it: a tracer's, such as a profiler's or coverage's)
            runs = np.concatenate([runs, np.empty(more, runs.dtype)])
        at = len(runs) - more
        for k in shell_keys + inter_keys:
            runs[at:at + len(k)] = k
            at += len(k)
    del shell_keys, inter_keys  # (a large scene's are large: keep few)
    counts = np.zeros(n_cells, np.int64)
    if not len(runs):
        return counts, np.zeros((0, 2), np.uint32)
    runs.sort()
    # how far a run that starts at an instruction goes: a leaf's (among those listed here: those chosen
    # and the intersections) whole range from its first, one instruction elsewhere
    whole = np.concatenate([chosen, inter])
    whole = whole[leaf[whole]]
    lengths = np.ones(width, key_type)
    lengths[start[whole]] = end[whole] - start[whole]
    # (each pass below writes into an array it made or one no longer needed: at a large scene's sizes
    # fresh memory costs more than the pass, and these passes are most of a build)
    cell = runs // width
    first = np.multiply(cell, width)
    np.subtract(runs, first, out=first)  # each run's first instruction
    stop = lengths.take(first)
    # runs that continue one another merge: run j + 1 continues run j where it starts where run j stops
    # (a run ends by the end of the list, so that is in run j's cell: a cell's first run is a new one)
    new_run = np.ones(len(runs), bool)
    np.add(stop[:-1], runs[:-1], out=stop[:-1])
    np.not_equal(runs[1:], stop[:-1], out=new_run[1:])
    np.subtract(stop[:-1], runs[:-1], out=stop[:-1])
    del runs
    np.add(stop, first, out=stop)  # where each run stops: its instruction's end
    last = np.empty(len(new_run), bool)  # the last of each merged run
    last[:-1], last[-1] = new_run[1:], True
    m = int(np.count_nonzero(new_run))
    table = np.empty(head + 2 * m, np.uint32)[head:].reshape(m, 2)
    table[:, 0] = first[new_run]
    table[:, 1] = stop[last]
    del first, stop, last
    # the runs come cell by cell: a cell's count is its keys', less those that continue a run (few)
    begin = np.flatnonzero(cell[1:] != cell[:-1])
    begin += 1
    begin = np.concatenate([[0], begin])
    counts[cell[begin]] = np.diff(begin, append=len(cell))
    counts -= np.bincount(cell[np.flatnonzero(~new_run)], minlength=n_cells)
    return counts, table


CLEAR_CELLS = 8  # ``clear`` counts at most this many empty cells between a cell and the nearest listed one


def clearance(plan: Plan, listed: np.ndarray) -> np.ndarray:
    """Each cell's ``clear`` (world units) as float32, from which cells list something (``listed``): the
    margin plus the whole empty cells between it and the nearest listed one, at most CLEAR_CELLS of them
    (so that an edit which fills or empties cells changes the clear distances near them only: see
    ``clearance_near``; a step across empty cells is at most that long)."""
    n_cells = len(listed)
    if not listed.any():  # nothing can draw: every item is an empty union or cut
        return np.full(n_cells, FAR, np.float32)
    if listed.all():
        return np.full(n_cells, plan.margin, np.float32)
    return _clear(plan, listed.reshape(tuple(plan.dims))).ravel()


def _clear(plan: Plan, listed: np.ndarray) -> np.ndarray:
    if not listed.any():  # (a part of the grid with no listed cell: every cell at the cap)
        return np.full(listed.shape, plan.margin + CLEAR_CELLS * float(plan.cell.min()), np.float32)
    between = np.clip(ndimage.distance_transform_cdt(~listed, metric="chessboard") - 1, 0, CLEAR_CELLS)
    return (plan.margin + between * float(plan.cell.min())).astype(np.float32)


def clearance_near(plan: Plan, listed: np.ndarray, lo: np.ndarray, hi: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What ``clearance`` gives for the cells within CLEAR_CELLS of the box of cells ``lo .. hi``
    (inclusive), the only ones whose clear distance a change of which cells of that box are listed can
    change (a cell's clear reads whether a listed cell lies within CLEAR_CELLS of it): (the first and last
    cells of that wider box, inclusive, and its clear distances, 3D), from the cells within CLEAR_CELLS of
    it. Call it only where some cell of the grid is listed."""
    dims = np.asarray(plan.dims)
    reach = CLEAR_CELLS
    w0, w1 = np.maximum(lo - reach, 0), np.minimum(hi + reach, dims - 1)
    e0, e1 = np.maximum(w0 - reach, 0), np.minimum(w1 + reach, dims - 1)
    grid = listed.reshape(tuple(dims))
    clear = _clear(plan, grid[e0[0]:e1[0] + 1, e0[1]:e1[1] + 1, e0[2]:e1[2] + 1])
    a, b = w0 - e0, w1 - e0 + 1
    return w0, w1, clear[a[0]:b[0], a[1]:b[1], a[2]:b[2]]


def assemble(plan: Plan, counts: np.ndarray, table: np.ndarray, clear: np.ndarray) -> Grid:
    """The grid's words: four a cell (first run, run count, clear, 0), then the runs. A table that
    ``window_runs`` made with room for the header before it (``head``) is not copied: its buffer is the
    words."""
    n_cells = len(counts)
    base = table.base
    if (isinstance(base, np.ndarray) and base.dtype == np.uint32 and base.shape == (4 * n_cells + table.size,)
            and table.ctypes.data == base.ctypes.data + 16 * n_cells):
        words = base
    else:
        words = np.empty(4 * n_cells + 2 * len(table), dtype=np.uint32)
        words[4 * n_cells:] = table.ravel()
    _write_header(words, counts, clear)
    return Grid(words, tuple(int(d) for d in plan.dims), plan.lo, plan.cell, plan.margin, plan)


def _write_header(words: np.ndarray, counts: np.ndarray, clear: np.ndarray) -> None:
    """The first four words a cell of ``words``: first run, run count, clear (float32 bits), 0."""
    n_cells = len(counts)
    head = words[:4 * n_cells].reshape(n_cells, 4)
    head[:, 0], head[:, 1] = exclusive_sum(counts), counts
    head[:, 2] = clear.view(np.uint32)
    head[:, 3] = 0


# An edit that moves the scene's bounds keeps the grid's cells while they still suit it: the bounds inside
# the grid and its cells within GRID_SLACK of a fresh layout's in size. Where the bounds leave the grid,
# it grows by whole cells (``regrid``) with GROW_BY of its width to spare on that side, so that a drag
# out of the scene grows it now and then, never rebuilding it whole.
GRID_SLACK = 2.0 ** (1 / 3)  # a cell's edge against a fresh layout's: at most 2x the cells' volume either way
LOOSE = 4  # the grid's cells, at most this many times those that the bounds span, else laid out again
GROW_BY = 1 / 4  # the cells added on a side the bounds left, as a share of the grid's cells along the axis


def reframe(plan: Plan, lo: np.ndarray, hi: np.ndarray, primitives: int, reach: float
            ) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``plan``'s grid should lie for bounds ``lo .. hi`` holding ``primitives`` (``reach``: layout's):
    (how many cells it grows by below the old first cell along each axis, the new dims), all zero and the
    old dims where it stays as it is; None where its cells no longer suit (too coarse or too fine against
    ``layout``'s, or far more than the bounds span, or more than MAX_CELLS and MAX_DIM allow grown): then
    the grid is laid out again, built whole."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    fresh_dims, fresh_cell = layout(lo, hi, primitives, reach)
    ratio = float(np.prod(plan.cell / fresh_cell)) ** (1 / 3)
    if not 1 / GRID_SLACK <= ratio <= GRID_SLACK:
        return None
    dims = np.asarray(plan.dims, np.int64)
    top = plan.lo + dims * plan.cell
    # the cells the bounds leave by, below and above (0 inside, or out by no more than a float's rounding
    # of a fresh layout's edge, lo + dims * (extent / dims))
    eps = 1e-6 * plan.cell
    below = np.where(lo < plan.lo - eps, np.ceil((plan.lo - lo) / plan.cell), 0).astype(np.int64)
    above = np.where(hi > top + eps, np.ceil((hi - top) / plan.cell), 0).astype(np.int64)
    spare = np.maximum(2, (dims * GROW_BY).astype(np.int64))
    below, above = np.where(below > 0, below + spare, 0), np.where(above > 0, above + spare, 0)
    new_dims = dims + below + above
    spanned = np.prod(np.maximum(np.ceil((hi - lo) / plan.cell), 1))
    if (float(np.prod(new_dims)) > max(LOOSE * spanned, 64) or float(np.prod(new_dims)) > 2 * MAX_CELLS
            or (new_dims > MAX_DIM).any()):
        return None
    return below, new_dims


def regrid(program: Program, cells: Grid, below: np.ndarray, dims: np.ndarray, relist: np.ndarray,
           alloc=None) -> Grid:
    """``cells`` grown by whole cells (``reframe``: ``below`` cells before its first along each axis,
    ``dims`` in all), bit for bit ``build(program, frame=...)`` over the new cells: each old cell keeps its
    runs (what a cell lists depends only on what reaches it), the new cells are listed, and so are the
    cells that items ``relist`` reached as the old plan recorded them and reach now (an edited item's
    old place, clipped to the old grid, where its lists are out of date). ``cells.plan`` moves to the new
    cells; the clear distances are computed again. ``alloc(n)``: the words' array of n uint32 (one with
    room to grow, for the patches to come)."""
    old = cells.plan
    old_dims = np.asarray(old.dims, np.int64)
    dims = np.asarray(dims, np.int64)
    below = np.asarray(below, np.int64)
    items = program.items
    p = Plan(old.lo - below * old.cell, old.cell, dims, old.margin, old.leaf, old.listed, old.active, old.depth,
             old.first + below, old.last + below)
    relist = np.asarray(relist, np.int64)
    was = relist[old.listed[relist]] if len(relist) else relist
    boxes = [(p.first[was], p.last[was])] if len(was) else []  # (their recorded places, in the new cells)
    rows = np.flatnonzero(p.listed)
    p.first[rows], p.last[rows] = reach(items, rows, p)  # (those clipped to the old grid reach further)
    if len(relist):
        now = relist[p.listed[relist]]
        if len(now):
            boxes.append((p.first[now], p.last[now]))
    n_old, n_cells = int(np.prod(old_dims)), int(np.prod(dims))
    head = cells.words[:4 * n_old].reshape(n_old, 4)
    parts = [cells.words[4 * n_old:].reshape(-1, 2)]
    counts = np.zeros(n_cells, np.int64)
    src = np.zeros(n_cells, np.int64)  # where each cell's runs begin in the parts, one after another
    kept = cell_index(dims, below, old_dims)
    counts[kept], src[kept] = head[:, 1], head[:, 0]
    windows = _new_slabs(below, old_dims, dims)
    if boxes:
        f = np.concatenate([b[0] for b in boxes])
        la = np.concatenate([b[1] for b in boxes])
        windows.append((f.min(axis=0), la.max(axis=0) - f.min(axis=0) + 1))
    base = len(parts[0])
    for w0, wdims in windows:
        c, table = window_runs(program, p, w0, wdims)
        at = cell_index(dims, w0, wdims)
        counts[at], src[at] = c, base + exclusive_sum(c)
        parts.append(table)
        base += len(table)
    # (the runs in the new cells' order, packed: the old grid's dead runs are left behind)
    n_runs = int(counts.sum())
    words = (alloc or (lambda n: np.empty(n, np.uint32)))(4 * n_cells + 2 * n_runs)
    _write_header(words, counts, clearance(p, counts > 0))
    _copy_runs(words[4 * n_cells:].reshape(-1, 2), parts, src, counts)
    return Grid(words, tuple(int(d) for d in dims), p.lo, p.cell, p.margin, p)


def pack(cells: Grid, alloc=None) -> np.ndarray:
    """The words of ``cells`` with every cell's runs one after another in the cells' order and no dead
    runs (``Grid.dead``): bit for bit what ``build`` gives over the same cells, where a patch's left the
    runs of the cells it listed again after the table's end. ``alloc`` as regrid's."""
    n_cells = cells.cells
    head = cells.words[:4 * n_cells].reshape(n_cells, 4)
    counts = head[:, 1].astype(np.int64)
    words = (alloc or (lambda n: np.empty(n, np.uint32)))(4 * n_cells + 2 * int(counts.sum()))
    _write_header(words, counts, head[:, 2].view(np.float32))
    _copy_runs(words[4 * n_cells:].reshape(-1, 2), [cells.words[4 * n_cells:].reshape(-1, 2)],
               head[:, 0].astype(np.int64), counts)
    return words


def _copy_runs(table: np.ndarray, parts: list[np.ndarray], src: np.ndarray, counts: np.ndarray) -> None:
    """Fill ``table`` with each cell's ``counts`` runs, in the cells' order, from ``src`` in ``parts``
    (tables of runs, indexed one after another). Consecutive cells whose runs lie one after another in
    one part are one slice (an old z-row or x-slab, a window's cells), copied once."""
    starts = np.concatenate([[0], np.cumsum([len(t) for t in parts])])
    listed = np.flatnonzero(counts)
    a, b = src[listed], src[listed] + counts[listed]
    cut = np.ones(len(listed), bool)
    cut[1:] = (a[1:] != b[:-1]) | (np.searchsorted(starts, a[1:], side="right") != np.searchsorted(
        starts, a[:-1], side="right"))
    heads = np.flatnonzero(cut)
    seg_a, seg_b = a[heads], np.append(b[heads[1:] - 1], b[-1]) if len(heads) else heads
    at = 0
    part_of = np.searchsorted(starts, seg_a, side="right") - 1
    for i, j, k in zip(seg_a.tolist(), seg_b.tolist(), part_of.tolist()):
        table[at:at + j - i] = parts[k][i - starts[k]:j - starts[k]]
        at += j - i


def cell_index(dims: np.ndarray, w0: np.ndarray, wdims: np.ndarray) -> np.ndarray:
    """The grid's indices (z fastest) of the box of cells ``w0 .. w0 + wdims - 1``, in the box's order (its
    z-rows one after another: each row's cells are consecutive in the grid)."""
    x, y, z = (np.arange(int(a), int(a) + int(n)) for a, n in zip(w0, wdims))
    return ((x[:, None, None] * dims[1] + y[None, :, None]) * dims[2] + z[None, None, :]).ravel()


def _new_slabs(below: np.ndarray, old_dims: np.ndarray, dims: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The boxes of cells (first, dims) that cover a grown grid's cells outside the old ones (those at
    ``below .. below + old_dims - 1``): the slabs before and after them along x, then, between those, along
    y, then along z."""
    out = []
    lo, hi = np.zeros(3, np.int64), dims.copy()  # the part of the grid still to cover: a box
    for axis in range(3):
        a, b = below[axis], below[axis] + old_dims[axis]
        for s0, s1 in ((lo[axis], a), (b, hi[axis])):
            if s1 > s0:
                w0, w1 = lo.copy(), hi.copy()
                w0[axis], w1[axis] = s0, s1
                out.append((w0, w1 - w0))
        lo[axis], hi[axis] = a, b
    return out
