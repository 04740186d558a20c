"""Patching an encoded scene after an edit of a few nodes, bit for bit what a full rebuild gives.

``SceneBuffers.update`` asks the scene which nodes changed since the revision it encoded
(``Scene.changes_since``) and hands them here with the last flat encoding (``program.encode(flat=True)``)
and its world grid (``grid.build``).

What is patched
---------------
A change of a node's fields (transform, sizes, a profile, colour, op, k, id) or of the selection rewrites the tree's
arrays for the nodes it reaches (a group's transform reaches its whole subtree), refolds the boxes of their
groups up to the root, and writes their instructions again with the encoder's own ``_fill``. The grid lists
a cell's runs from what reaches that cell alone, so only the box of cells that the changed items' old and
new reaches cover is listed again (``grid.window_runs``) and spliced into the words: a cell whose list
grew takes its runs after the table's end, so that no run after it moves (``_splice``).

Primitives put into or taken out of the root group's children (an add, a delete, a paste of a few, a
primitive shown or hidden there: at most MAX_SPLICE of them in one place of the list) are spliced in: the
tree's arrays, the instructions and the items take the new rows and shift the rest (a PUSH's jump with
it), the root's box is folded again, and the grid's runs after the place are renumbered by the count too,
but for the cells that the primitives reach or where the instructions on either side of the place meet
(their runs join or part), which are listed again.

Where an edit moves the scene's bounds, the grid keeps its cells while they hold the bounds and suit
them (``grid.reframe``); where the bounds leave them (an object dragged or added out of the scene), the
grid grows by whole cells (``grid.regrid``: the old cells keep their runs), with room to spare on that
side, and is uploaded whole. Only where its cells no longer suit (the bounds or the primitives' count
changed their ideal size by more than ``grid.GRID_SLACK``, or the bounds shrank far inside) is it laid
out again and built whole. So the grid a patch leaves is bit for bit a full build over the same cells
(``grid.build``'s ``frame``), which a fresh build over the bounds alone may lay out differently.

What it costs
-------------
The edit's size, but for a few passes over arrays in C. After a full build ``prepare`` keeps the root's
hull (so that its box refolds by the children that changed or were spliced), the primitives' sorted
half-extents (the typical size after a splice) and every array a splice moves in a buffer with room
(``ROOM``), so that a splice moves in place what follows the place and nothing before it; a few changed
nodes are found by the tree's id array, without an index of the whole tree, and the root's children are
compared with the encoded ones only where the scene's tracker noted that the list changed
(``Scene.children_window``). A splice inside the list renumbers every run after its place (``_renumber``,
a compare and an add over the run table; on the GPU by ``Renumber``, not uploaded), and finds the cells
where the runs on either side of the place join or part from the boxes of cells of the two items there
(``_listed_box``), not from the runs.

What is rebuilt
---------------
Anything else that moves instructions or changes how the grid is laid out or opened falls back to the
full build: a change of the children of a group other than the root, a group put in or taken out, a
node's visibility below the root, an intersection put in or taken out at the top, a field this module
does not know (the modifiers), an edit of a node with modifiers or inside one (its box and its record
follow from all of it) or a splice in a scene that holds one (its POP's jump would move), an edit of the
root's transform, a group or its op changing whether it emits instructions, the scene's bounds moving
so that the grid's cells no longer suit them (above), or a group's box crossing the size of a cell (it is
then opened or closed in the grid).
"""

from __future__ import annotations

import ctypes
import weakref
from dataclasses import dataclass
from itertools import compress, islice
from itertools import count as naturals
from operator import attrgetter, is_not

import numpy as np

from ..scene import Group, Node, Primitive
from ..sdf.primitives import unbounded
from . import grid as world_grid
from .program import (
    CODE,
    CODE_POP,
    CODE_PUSH,
    JUMP_SHIFT,
    MISC,
    OP_CODES,
    Program,
    _fill,
    _kind_codes,
    _primitive_fields,
    _quat_matrices,
    _restarts,
    _scales,
    compose,
)

TRANSFORM = frozenset({"position", "rotation", "scale"})
OWN = frozenset({"op", "k", "id", "color"})  # fields read into a node's own instruction
IGNORED = frozenset({"name"})
STRUCTURE = frozenset({"children", "visible"})


@dataclass
class Renumber:
    """The runs after a splice's place inside the list, which the GPU can renumber itself instead of taking
    the run table uploaded from the first of them on (``SceneBuffers``; at 100000 primitives, tens of MB):
    in the old grid's words ``first .. end`` (runs: a start, an end) a start from ``past`` on and an end
    beyond it rise by ``add`` (``_renumber``), before the patch's ranges are written. ``upload``: the same
    change as a word range of the new grid, with the patch's ranges."""

    first: int
    end: int
    past: int
    add: int
    upload: tuple[int, int]


@dataclass
class Patch:
    """What a patch changed: the rows of ``program.data`` and the word ranges of ``grid.words`` to upload
    (half-open ranges; ``grid`` None: the grid was rebuilt whole), with at most one ``renumber`` of the
    old grid's runs to make before they are written."""

    rows: list[tuple[int, int]]
    words: list[tuple[int, int]] | None
    spliced: tuple[int, int, int] | None = None  # rows (at, taken out, put in) where instructions moved
    # where the scene's field may differ from before: world boxes (lo, hi) outside which every point's
    # distance, colour and id are what they were; None: anywhere (the renderer redraws all of it)
    region: list[tuple[np.ndarray, np.ndarray]] | None = None
    renumber: Renumber | None = None

    def upload_all(self) -> list[tuple[int, int]] | None:
        """The word ranges with the renumbering's among them (what to upload where the old grid is not
        kept)."""
        if self.words is None:
            return None
        return self.words + ([self.renumber.upload] if self.renumber else [])


def patch(program: Program, cells: world_grid.Grid, changes: list[tuple[Node, set[str]]], selected_before,
          selected: frozenset, use_grid: bool, exact_within: float = world_grid.EXACT_WITHIN,
          window: tuple[int, int, int] | None = None) -> tuple[Program, world_grid.Grid, Patch] | None:
    """``program`` and ``cells`` (built exact within ``exact_within``) brought up to date with ``changes``
    (``Scene.changes_since``) and the selection ``selected`` (ids), patched in place; None where only a
    full build will do. ``window``: where the root's children changed (``Scene.children_window``), if
    known."""
    tree = program.tree
    if tree is None or program.items is None or program.items.node is None:
        return None
    if any(names & STRUCTURE for _, names in changes):
        program.__dict__.pop("_typical_size", None)  # (grid.typical_size: a splice changes it)
        if tree.modified.any():  # a splice would move the rows that modified nodes' POPs jump back to
            return None
        done = _splice_root(program, cells, changes, selected, use_grid, exact_within, window)
        if done is None:
            return None
        cells, spliced, rest = done
        done = patch(program, cells, rest, selected_before, selected, use_grid, exact_within)
        if done is None:
            return None
        program, cells, more = done
        region = None if spliced.region is None or more.region is None else spliced.region + more.region
        if more.words == []:  # (the splice's renumbering stands where nothing follows it)
            return program, cells, Patch(spliced.rows + more.rows, spliced.words, spliced.spliced, region,
                                         spliced.renumber)
        first, then = spliced.upload_all(), more.upload_all()
        words = None if first is None or then is None else first + then
        return program, cells, Patch(spliced.rows + more.rows, words, spliced.spliced, region=region)
    if not changes and not set(selected) ^ set(selected_before):
        return program, cells, Patch([], [], region=[])
    find = _finder(program, changes)
    reached: set[int] = set()  # tree indices whose own fields changed
    moved: list[int] = []  # tree indices whose transform changed
    for node, names in changes:
        if names & STRUCTURE:
            return None
        i = find(node)
        if i is None or names <= IGNORED:
            continue  # not drawn (hidden, or not in this tree)
        # (a primitive's sizes, and what else its instruction reads: a profile solid's profile, whose new
        # place in the profile buffer SceneBuffers writes)
        known = TRANSFORM | OWN | IGNORED | ({*node.SIZES, *getattr(node, "SHAPE_FIELDS", ())}
                                             if isinstance(node, Primitive) else set())
        if not names <= known or (isinstance(node, Group) and "op" in names and tree.count[i] == 0):
            return None
        if tree.modified[i] or tree.in_modified[i]:
            return None
        if names & TRANSFORM:
            if i == 0:
                return None
            moved.append(i)
        reached.add(i)
    toggled = set(selected) ^ set(selected_before)
    if toggled:
        hit = np.flatnonzero(np.isin(tree.ids, list(toggled)))
        if (tree.modified[hit] | tree.in_modified[hit]).any():
            return None
        reached.update(hit.tolist())
    if not reached:
        return program, cells, Patch([], [], region=[])
    subtree = _subtrees(tree, moved)
    own = sorted(reached | set(subtree))
    before = {i: (tree.lo[i].copy(), tree.hi[i].copy(), float(tree.k[i]), int(tree.op[i])) for i in own}
    _refresh(tree, own, subtree)
    groups = _refold(tree, own, before)
    changed = np.array(sorted(set(own) | groups), np.int64)
    bounds_before = program.bounds
    rows = _rewrite(program, changed, selected)
    items = program.items
    item_of = _item_of(program)
    touched = item_of[changed]
    touched = touched[touched >= 0]
    node_of = items.node[touched]
    old_op = items.op[touched].copy()
    old_boxes = (items.lo[touched].copy(), items.hi[touched].copy(), items.k[touched].copy())
    items.lo[touched], items.hi[touched] = tree.lo[node_of], tree.hi[node_of]
    items.op[touched], items.k[touched] = tree.op[node_of], tree.k[node_of]
    ranges = _ranges(rows)
    if not use_grid:
        return program, cells, Patch(ranges, [])
    frame = _frame(cells.plan, program, bounds_before, exact_within)
    if frame is None:
        return program, world_grid.build(program, exact_within), Patch(ranges, None)
    done = _patch_grid(program, cells, touched, old_op)
    if done is None:
        return program, world_grid.build(program, exact_within), Patch(ranges, None)
    if frame is not KEEP:  # the bounds left the grid: it grows (and is uploaded whole)
        return program, world_grid.regrid(program, cells, *frame, touched, _roomy), Patch(ranges, None)
    # an intersection is listed with its parent: it changes the field within its parent's box (whose old
    # box, if it changed, is among the touched); at the top, everywhere
    inter = world_grid.INTERSECT
    parent = items.parent[touched[(old_op == inter) | (items.op[touched] == inter)]]
    region = None
    if (parent >= 0).all():
        now = (items.lo[touched], items.hi[touched], items.k[touched])
        boxes = [np.concatenate(v) for v in zip(old_boxes, now, (items.lo[parent], items.hi[parent], items.k[parent]))]
        region = _region(cells.plan, *boxes, done[1])
    return program, cells, Patch(ranges, done[0], region=region)


FAR_OUT = 1e20  # world units: a region's side on the grid's edge, whose cells hold every point beyond it


def _region(plan: world_grid.Plan, lo: np.ndarray, hi: np.ndarray, k: np.ndarray, cleared: tuple | None) -> list:
    """Patch.region of items whose boxes were or are ``lo .. hi`` (smooth radius ``k``): the cells they
    reach (grid.reach) and the box of cells ``cleared`` (first, last) whose clear distances changed, as
    one world box; a side on the grid's edge reaches out for ever (a point outside the grid reads the cell
    nearest it)."""
    shown = (lo <= hi).all(axis=1)  # (an empty item's box is turned inside out: it draws nothing)
    boxes = [world_grid.reach_cells(plan, lo[shown], hi[shown], k[shown])] if shown.any() else []
    if cleared is not None:
        boxes.append((cleared[0][None], cleared[1][None]))
    if not boxes:
        return []
    c0 = np.maximum(np.concatenate([b[0] for b in boxes]).min(axis=0), 0)
    c1 = np.minimum(np.concatenate([b[1] for b in boxes]).max(axis=0), plan.dims - 1)
    wlo, whi = plan.lo + c0 * plan.cell, plan.lo + (c1 + 1) * plan.cell
    return [(np.where(c0 == 0, -FAR_OUT, wlo), np.where(c1 == plan.dims - 1, FAR_OUT, whi))]


def prepare(program: Program, cells: world_grid.Grid | None = None) -> None:
    """Make after a full build what the first patch would otherwise make over the whole scene: the
    root's kept hull (refolds by a few children), the sorted half-extents (the typical size after a
    splice), whether the root's children are all shown, and the arrays a splice moves (those of the
    tree, the instructions, the items, and of ``cells``) in buffers with room to grow in place. A
    fraction of the build's own cost."""
    tree, items = program.tree, program.items
    if tree is None or items is None or items.node is None:
        return
    if tree.group[0] and tree.count[0] > WIDE:
        _fold(tree, 0)  # (the same box: it keeps the hull)
    tree._halves = roomy(np.sort(world_grid.primitive_halves(program.data)))
    _item_of(program)  # (made here, so that it has room too: a splice moves it)
    root = tree.nodes[0]
    tree._all_shown = isinstance(root, Group) and int(tree.count[0]) == len(root.children)
    n = len(tree.nodes)
    moving = [(tree, name) for name, a in vars(tree).items() if isinstance(a, np.ndarray) and len(a) == n
              and name != "prims"] + [(tree, "prims")]
    moving += [(items, name) for name, a in vars(items).items() if isinstance(a, np.ndarray)]
    moving.append((program, "data"))
    if cells is not None and cells.plan is not None:
        moving += [(cells.plan, name) for name in ("leaf", "listed", "active", "depth", "first", "last")]
        moving.append((cells, "words"))
    for owner, name in moving:
        array = getattr(owner, name)
        if array.ndim and array.flags.c_contiguous:
            setattr(owner, name, roomy(array))


MAX_SPLICE = 64  # the most primitives put in or taken out at one place of the root's list that are spliced


def roomy(array: np.ndarray) -> np.ndarray:
    """``array`` in a buffer with room to grow (``ROOM``), so that the splices to come move it in place."""
    return _room(array, len(array))


def spliced(array: np.ndarray, at: int, removed: int, rows: np.ndarray) -> np.ndarray:
    """``array`` with ``removed`` rows from ``at`` replaced by ``rows``: in the buffer it is a view of
    where that has room (the rows after the place move, the rows before stay), else in a new buffer with
    room to grow (``ROOM``), so that a splice near the end of a long array costs what it moves."""
    n = len(array)
    length = n - removed + len(rows)
    out = _room(array, length)
    row = out.itemsize * int(np.prod(out.shape[1:], dtype=np.int64))
    tail = n - at - removed
    if tail and len(rows) != removed:
        ctypes.memmove(out.ctypes.data + row * (at + len(rows)), out.ctypes.data + row * (at + removed), row * tail)
    out[at:at + len(rows)] = rows
    return out


def _splice_root(program: Program, cells: world_grid.Grid, changes, selected, use_grid: bool,
                 exact_within: float, window: tuple[int, int, int] | None = None):
    """Splice primitives put into or taken out of the root's children into ``program`` (in place) and
    ``cells``: (the grid, the Patch of the splice, the changes left to patch as usual), or None where
    only a full build will do (see the module's docstring). ``window``: where the root's children changed
    since the encoding (``Scene.children_window``; None: unknown, compared whole)."""
    tree = program.tree
    root = tree.nodes[0]
    if not isinstance(root, Group) or not tree.group[0]:
        return None
    n0 = int(tree.count[0])
    kids = root.children
    shown = any("visible" in names for _, names in changes)
    if getattr(tree, "_all_shown", False) and not shown:
        new = kids  # (every child of the root drawn, and still)
        if window is None or window[2] - window[1] != len(kids) - n0:
            window = (0, n0, len(kids))
    else:
        new = list(compress(kids, map(attrgetter("visible"), kids)))
        tree._all_shown = len(new) == len(kids)
        window = (0, n0, len(new))
    # the children drawn before and now differ at most in old[w:old_end] against new[w:new_end] (where the
    # scene's tracker noted that they changed, or all of them): compared there as objects, in C passes
    w, old_end, new_end = window
    old = tree.nodes[1 + w:1 + old_end]
    fresh_kids = new[w:new_end]
    m = min(len(old), len(fresh_kids))
    a = next(compress(naturals(), map(is_not, fresh_kids, old)), m)  # the common head ...
    b = next(compress(naturals(), map(is_not, islice(reversed(fresh_kids), m - a), islice(reversed(old), m - a))),
             m - a)
    removed, inserted = old[a:len(old) - b], fresh_kids[a:len(fresh_kids) - b]  # ... and tail
    a += w
    if new is kids and not all(c.visible for c in inserted):  # (a hidden child put in: not drawn)
        tree._all_shown = False
        return _splice_root(program, cells, changes, selected, use_grid, exact_within)
    r, n_new = len(removed), len(inserted)
    gone = set(map(id, removed))
    came = set(map(id, inserted))
    rest = []
    index = _index(program) if any(names & {"visible"} for _, names in changes) else {}
    for node, names in changes:  # only the root's children and these primitives' visibility may change
        structural = names & STRUCTURE
        if node is root and structural == {"children"}:
            names = names - {"children"}
        elif structural and not (structural == {"visible"} and (id(node) in gone or id(node) in came or (
                id(node) not in index and not node.visible))):  # (drawn neither before nor now)
            return None
        if names - STRUCTURE:
            rest.append((node, names - STRUCTURE))
    if not r + n_new:
        return cells, Patch([], [], region=[]), rest
    inter = OP_CODES["intersect"]
    if (r + n_new > MAX_SPLICE or tree.group[1 + a:1 + a + r].any() or (tree.op[1 + a:1 + a + r] == inter).any()
            or not all(isinstance(c, Primitive) and c.op != "intersect" and not c.modifiers for c in inserted)):
        return None
    at, delta = 1 + a, n_new - r  # the tree indices at..at + r - 1 go, n_new come; the rest shift by delta
    items, item_of = program.items, _item_of(program)
    level1 = item_of[1:1 + n0]
    after = level1[a + r:]
    after = after[after >= 0]
    j = int(after[0]) if len(after) else len(items)  # the first item after the place (old numbering)
    s0 = int(items.start[j]) if j < len(items) else program.count  # the place's instruction
    if r:
        j -= r
        s0 -= r
    count_before = program.count

    # the tree: new rows at ``at``, every index past the removed ones moved by delta
    fresh = np.arange(at, at + n_new)
    gone_boxes = [(tree.lo[i].copy(), tree.hi[i].copy(), float(tree.k[i]), int(tree.op[i])) for i in range(at, at + r)]
    out_boxes = (tree.lo[at:at + r].copy(), tree.hi[at:at + r].copy(), tree.k[at:at + r].copy())
    tree.__dict__.pop("_index", None)
    item_of = tree.__dict__.pop("_item_of")  # (spliced with the tree below: the items after the place shift)
    _shift(item_of, j + r, delta)
    n = len(tree.nodes)
    for name, array in list(vars(tree).items()):  # the arrays by tree index (prims: by primitive)
        if isinstance(array, np.ndarray) and len(array) == n and name != "prims":
            setattr(tree, name, spliced(array, at, r, np.zeros((n_new,) + array.shape[1:], array.dtype)))
    tree.nodes[at:at + r] = inserted
    tree._item_of = spliced(item_of, at, r, np.arange(j, j + n_new))
    shift = lambda v: np.where(v >= at + r, v + delta, v)  # noqa: E731 (old tree indices to new)
    _shift(tree.first[1:], at + r, delta)
    _shift(tree.parent, at + r, delta)
    tree.parent[fresh] = 0
    tree.depth[fresh] = 1
    tree.count[0] += delta
    tree.levels = tree.levels[:2] + [level + delta for level in tree.levels[2:]]
    tree.code[fresh] = _kind_codes(inserted)
    p0, p1 = np.searchsorted(tree.prims, [at, at + r])  # (the primitives' tree indices, sorted: those taken out)
    tree.prims = spliced(tree.prims, int(p0), int(p1 - p0), fresh)
    tree.prims[int(p0) + n_new:] += delta
    hulls = getattr(tree, "_hulls", {})
    root_hull = hulls.pop(0, None)
    tree._hulls = {int(shift(np.int64(g))): (*h[:5], int(shift(np.int64(h[5]))), h[6]) for g, h in hulls.items()}
    if n_new:
        _refresh(tree, fresh.tolist(), fresh.tolist())
    if root_hull is None or not _fold_spliced(tree, root_hull, at, r, gone_boxes, fresh):
        _fold(tree, 0)

    # the instructions and the items
    ints = program.data.view(np.int32)
    push = np.flatnonzero(ints[s0 + r:, CODE] == CODE_PUSH) + s0 + r
    ints[push, CODE + 3] += delta << JUMP_SHIFT  # (the PUSHes after the place jump past their POPs)
    none = np.zeros(0, np.int64)
    rows = _fill(tree, fresh, tree.code[fresh], tree.op[fresh], tree.k[fresh], tree.lo[fresh], tree.hi[fresh],
                 none, none, selected)
    halves_out = world_grid.primitive_halves(program.data[s0:s0 + r])
    counts = program.__dict__.get("_code_counts")  # (Program.code_counts, kept: those taken out and put in)
    if counts is not None:
        counts = counts - np.bincount(ints[s0:s0 + r, CODE], minlength=len(counts))
        put = np.bincount(rows.data.view(np.int32)[:, CODE], minlength=len(counts))
        if len(put) == len(counts):
            program.__dict__["_code_counts"] = counts + put
        else:
            program.__dict__.pop("_code_counts")
    program.data = spliced(program.data, s0, r, rows.data)
    _typical_spliced(program, halves_out, world_grid.primitive_halves(rows.data))
    program.nodes[s0:s0 + r] = inserted
    program.bounds, program.unbounded = rows.bounds, rows.unbounded
    starts = np.arange(s0, s0 + n_new)
    past = s0 + r  # the first instruction after the place (old numbering)
    # (items come in instruction order, and those before the place end before it and have their parents
    # before it: only those after it move, and their parents there)
    items.start[j + r:] += delta
    items.start = spliced(items.start, j, r, starts)
    items.end[j + r:] += delta
    items.end = spliced(items.end, j, r, starts + 1)
    _shift(items.parent[j + r:], j + r, delta)
    items.parent = spliced(items.parent, j, r, np.full(n_new, -1))
    items.group = spliced(items.group, j, r, np.zeros(n_new, bool))
    if items.modified is not None:
        items.modified = spliced(items.modified, j, r, np.zeros(n_new, bool))
    _shift(items.node, at + r, delta)
    items.node = spliced(items.node, j, r, fresh)
    for name in ("lo", "hi", "op", "k"):
        setattr(items, name, spliced(getattr(items, name), j, r, getattr(tree, name)[fresh]))
    items.primitives += delta
    splice = Patch([(s0, program.count)], [], (s0, r, n_new))
    if not use_grid:
        return world_grid.whole(program.count), Patch(splice.rows, None, splice.spliced), rest

    # the grid: rebuilt where its layout moves; else its runs are renumbered, and the cells near the place
    # are listed again
    plan = cells.plan
    frame = _frame(plan, program, None, exact_within)
    if frame is None:
        return world_grid.build(program, exact_within), Patch(splice.rows, None, splice.spliced), rest
    n_cells = int(np.prod(plan.dims))
    table_at = 4 * n_cells
    table = cells.words[table_at:].reshape(-1, 2)
    # cells where the instructions on both sides of the place are listed: their runs join or part. Each
    # lies in a top-level item (the one before the place ends there, the one after begins there), listed
    # at most in its box of cells (_listed_box); where the two boxes meet, the cells are listed again
    near = []
    if s0 > 0 and s0 + r < count_before:
        before = int(np.searchsorted(items.start[:j], s0 - 1, side="right")) - 1  # (items before j: as they were)
        while items.parent[before] >= 0:
            before = int(items.parent[before])
        # (the item after the place: j + r in the plan, still numbered as before the splice; j + n_new now)
        (lo0, hi0), (lo1, hi1) = _listed_box(plan, items, before, before), _listed_box(plan, items, j + r, j + n_new)
        c0, c1 = np.maximum(lo0, lo1), np.minimum(hi0, hi1)
        if (c0 <= c1).all():
            near += [c0[None], c1[None]]
    gone_items = np.arange(j, j + r)
    old_listed = plan.listed[gone_items]
    near += [plan.first[gone_items][old_listed], plan.last[gone_items][old_listed]]
    new_items = np.arange(j, j + n_new)
    empty = tree.is_empty[fresh]
    first, last = np.zeros((n_new, 3), np.int64), np.zeros((n_new, 3), np.int64)
    # the plan: the new items are top-level leaves, listed by their boxes where not empty
    for name, rows_ in (("leaf", np.ones(n_new, bool)), ("listed", ~empty), ("active", np.ones(n_new, bool)),
                        ("depth", np.zeros(n_new, np.int64)), ("first", first), ("last", last)):
        setattr(plan, name, spliced(getattr(plan, name), j, r, rows_))
    listed = new_items[~empty]
    if len(listed):
        plan.first[listed], plan.last[listed] = world_grid.reach(items, listed, plan)
        near += [plan.first[listed], plan.last[listed]]
    # every run from past the place on moves with the instructions (a run that ends at the place stops
    # before what was put in; one that ends inside what was taken out lies in a cell listed again below)
    renumber = None
    if delta and past < count_before:  # (no run ends past the end of the list: an add or delete there)
        moved_run = _renumber(table, past, delta)
        if moved_run is not None:
            first_word = table_at + 2 * moved_run
            renumber = Renumber(first_word, len(cells.words), past, delta, (first_word, len(cells.words)))
    near = [c for c in near if len(c)]
    # (what was taken out and what was put in: plain primitives, none an intersection)
    boxes = [np.concatenate(pair) for pair in zip(out_boxes, (tree.lo[fresh], tree.hi[fresh], tree.k[fresh]))]
    if near:
        corners = np.concatenate(near)
        w0, w1 = corners.min(axis=0), corners.max(axis=0)
        counts, runs = world_grid.window_runs(program, plan, w0, w1 - w0 + 1)
        more, cleared = _splice(cells, w0, w1 - w0 + 1, counts, runs)
    if frame is not KEEP:  # the bounds left the grid: it grows (and is uploaded whole)
        grown = world_grid.regrid(program, cells, *frame, listed, _roomy)
        return grown, Patch(splice.rows, None, splice.spliced), rest
    if near:
        if renumber is not None:  # (as new words: those before the cells listed again, where they were)
            box = min([a for a, _ in more if a >= table_at], default=renumber.first)
            renumber.upload = (min(renumber.first, box), len(cells.words))
        return cells, Patch(splice.rows, more, splice.spliced, _region(plan, *boxes, cleared), renumber), rest
    return cells, Patch(splice.rows, [], splice.spliced, region=_region(plan, *boxes, None), renumber=renumber), rest


def _listed_box(plan: world_grid.Plan, items, old: int, now: int) -> tuple[np.ndarray, np.ndarray]:
    """The first and last cells (inclusive; first past last: none) of a box holding every cell that lists
    an instruction of top-level item ``old`` of ``plan`` (``now`` in ``items``, which may be numbered
    after a splice, as ``old`` is before it): a leaf's reach; an opened group's PUSH and POP are listed
    only where one of its listed leaves is; an intersection, everywhere."""
    if items.op[now] == world_grid.INTERSECT:
        return np.zeros(3, np.int64), plan.dims - 1
    if plan.leaf[old]:
        rows = slice(old, old + 1)
    else:  # (its descendants follow it: the items that start before its end)
        below = int(np.searchsorted(items.start, items.end[now], side="left")) - now - 1
        rows = slice(old + 1, old + 1 + below)
    shown = plan.listed[rows]
    if not shown.any():
        return np.zeros(3, np.int64), np.full(3, -1, np.int64)
    return plan.first[rows][shown].min(axis=0), plan.last[rows][shown].max(axis=0)


RENUMBER = 1 << 19  # words that _renumber compares at a time (its scratch stays in the cache)


def _renumber(table: np.ndarray, past: int, delta: int) -> int | None:
    """Move every run of ``table`` ((m, 2) uint32, in place) with the instructions from ``past`` on by
    ``delta``: starts from ``past`` on, ends beyond it (a run's start is below its end, so no start moves
    without its end); the first run that changed (None: none). At 100000 primitives the table holds
    millions of runs: a few passes in C over the words a block at a time, with no index arrays and no
    masked loops (numpy's ``where=`` and a broadcast over the two words of a run are each several times
    slower)."""
    words = table.reshape(-1)
    if not len(words):
        return None
    block = min(RENUMBER, len(words))
    bounds = np.tile(np.array([past, past + 1], np.uint32), block // 2)  # (a start's bound, an end's)
    moves, raise_by = np.empty(block, bool), np.empty(block, np.uint32)
    step = np.uint32(delta % (1 << 32))  # (unsigned sums wrap around: adding this subtracts -delta)
    first = None
    for a in range(0, len(words), block):
        part = words[a:a + block]
        np.greater_equal(part, bounds[:len(part)], out=moves[:len(part)])
        if first is None:
            at = int(moves[:len(part)].argmax())
            if not moves[at]:
                continue
            first = (a + at) // 2
        np.multiply(moves[:len(part)], step, out=raise_by[:len(part)])
        part += raise_by[:len(part)]
    return first


FEW = 16  # edits of at most this many nodes find them by their ids, without indexing the whole tree


def _finder(program: Program, changes):
    """A function from a node to its tree index (None where it is not drawn) for the nodes of
    ``changes``: the index of every node by ``id()`` where there are many or an id changed (or it is
    made already), else a search of the tree's ids for each (a pass over an array, not a dict of all)."""
    tree = program.tree
    if getattr(tree, "_index", None) is not None or len(changes) > FEW or any("id" in n for _, n in changes):
        index = _index(program)
        return lambda node: index.get(id(node))

    def find(node):
        for i in np.flatnonzero(tree.ids == node.id).tolist():
            if tree.nodes[i] is node:
                return i
        return None
    return find


def _index(program: Program) -> dict[int, int]:
    """Tree index by ``id()`` of each node of the encoded tree (the tree holds them, so ids stay theirs)."""
    tree = program.tree
    found = getattr(tree, "_index", None)
    if found is None:
        found = dict(zip(map(id, tree.nodes), range(len(tree.nodes))))
        tree._index = found
    return found


def _item_of(program: Program) -> np.ndarray:
    tree = program.tree
    found = getattr(tree, "_item_of", None)
    if found is None:
        found = np.full(len(tree.nodes), -1, np.int64)
        found[program.items.node] = np.arange(len(program.items))
        tree._item_of = found
    return found


def _subtrees(tree, roots: list[int]) -> list[int]:
    """The tree indices below ``roots`` (themselves included), a level at a time."""
    out, frontier = [], np.array(sorted(set(roots)), np.int64)
    while len(frontier):
        out.extend(frontier.tolist())
        groups = frontier[tree.count[frontier] > 0]
        if not len(groups):
            break
        frontier = np.concatenate([np.arange(tree.first[g], tree.first[g] + tree.count[g]) for g in groups.tolist()])
    return out


def _refresh(tree, own: list[int], moved: list[int]) -> None:
    """Read the fields of nodes ``own`` again, and compose the transforms of ``moved`` (``own`` holds
    their subtrees) down from their parents', as ``program._Tree`` does."""
    nodes = tree.nodes
    idx = np.array(own, np.int64)
    tree.op[idx] = [OP_CODES[nodes[i].op] for i in own]
    tree.ids[idx] = [nodes[i].id for i in own]
    if moved:
        m = np.array(moved, np.int64)
        by_depth = m[np.argsort(tree.depth[m], kind="stable")]
        for d in np.unique(tree.depth[m]).tolist():
            level = by_depth[tree.depth[by_depth] == d]
            ns = [nodes[i] for i in level.tolist()]
            rot = _quat_matrices(np.array([n.rotation for n in ns], np.float64).reshape(-1, 4))
            pos = np.array([n.position for n in ns], np.float64).reshape(-1, 3)
            p = tree.parent[level]
            tree.a[level], tree.t[level], tree.s[level], tree.general[level] = compose(
                tree.a[p], tree.t[p], tree.s[p], tree.general[p], rot, _scales(ns), pos)
            tree.parent_s[level] = tree.s[p]  # (the root never moves here: its edits take a full build)
    tree.k[idx] = np.array([nodes[i].k for i in own], np.float64) * tree.parent_s[idx]
    prims = idx[~tree.group[idx]]
    if len(prims):
        fields = _primitive_fields([nodes[i] for i in prims.tolist()], tree.code[prims])
        tree.params[prims], local_box, tree.inside[prims] = fields
        tree.color[prims] = np.array([nodes[i].color for i in prims.tolist()], np.float64).reshape(-1, 3)
        centre = np.zeros((len(prims), 3))
        centre[:, 1] = local_box[:, 0]
        a = tree.a[prims]
        c = np.einsum("nij,nj->ni", a, centre) + tree.t[prims]
        e = np.einsum("nij,nj->ni", np.abs(a), local_box[:, 1:])
        tree.lo[prims], tree.hi[prims] = c - e, c + e
        _empties(tree, prims)


def _empties(tree, idx: np.ndarray) -> None:
    lo, hi = tree.lo[idx], tree.hi[idx]
    tree.is_empty[idx] = (lo[:, 0] > hi[:, 0]) | (lo[:, 1] > hi[:, 1]) | (lo[:, 2] > hi[:, 2])


WIDE = 64  # groups with more children than this keep their children's hull, to refold by one child


def _refold(tree, own: list[int], before: dict[int, tuple]) -> set[int]:
    """Fold again the boxes of every group above or among ``own`` (deepest first), by the rules of
    ``program._Tree._fold_boxes``; the groups refolded. ``before`` holds the (lo, hi, k, op) that changed
    nodes had, and gains the groups' own."""
    todo: set[int] = set()
    moved_kids: dict[int, list[int]] = {}
    for i in own:
        if tree.group[i]:
            todo.add(i)
        p = int(tree.parent[i])
        if p >= 0:
            moved_kids.setdefault(p, []).append(i)
        while p >= 0 and p not in todo:
            todo.add(p)
            q = int(tree.parent[p])
            if q >= 0:
                moved_kids.setdefault(q, []).append(p)
            p = q
    for g in sorted(todo, key=lambda g: -tree.depth[g]):
        before.setdefault(g, (tree.lo[g].copy(), tree.hi[g].copy(), float(tree.k[g]), int(tree.op[g])))
        if tree.count[g]:  # (a few children changed: from the kept hull, one after another)
            kids = sorted(set(moved_kids.get(g, ())))
            if not (0 < len(kids) <= FEW and all(_fold_one(tree, g, c, before) for c in kids)):
                _fold(tree, g)
    return todo


def _fold_one(tree, g: int, c: int, before: dict[int, tuple]) -> bool:
    """Refold wide group ``g`` after a change of its one child ``c`` from its kept hull, where that is
    exact (min and max of the same numbers); False where the whole fold is needed."""
    hull = getattr(tree, "_hulls", {}).get(g)
    if hull is None:
        return False
    glo, ghi, at_lo, at_hi, grow, first_used, cuts = hull
    lo0, hi0, k0, op0 = before[c]
    union = OP_CODES["union"]
    if cuts or tree.op[c] == OP_CODES["intersect"] or c == first_used:
        return False
    used0 = op0 == union and (lo0 <= hi0).all()
    used1 = tree.op[c] == union and not tree.is_empty[c]
    if used1 and c < first_used:
        return False
    at_lo, at_hi = at_lo.copy(), at_hi.copy()  # how many used children lie on each face of the hull
    lo1, hi1 = tree.lo[c], tree.hi[c]
    if used0:
        at_lo -= lo0 == glo
        at_hi -= hi0 == ghi
        if 0.0 < grow <= k0 + 0.0:
            return False  # it may have set the growth
        # where it alone bounded the hull, its new box must reach as far (a drag out of the scene's box)
        if ((at_lo < 1) & ~(used1 & (lo1 <= glo))).any() or ((at_hi < 1) & ~(used1 & (hi1 >= ghi))).any():
            return False
    if used1:
        at_lo = np.where(lo1 < glo, 1, at_lo + (lo1 == glo))
        at_hi = np.where(hi1 > ghi, 1, at_hi + (hi1 == ghi))
        glo, ghi = np.minimum(glo, lo1), np.maximum(ghi, hi1)
        grow = max(grow, float(tree.k[c]) + 0.0)
    tree._hulls[g] = (glo, ghi, at_lo, at_hi, grow, first_used, cuts)
    tree.lo[g], tree.hi[g] = glo - grow, ghi + grow
    _empties(tree, np.array([g]))
    return True


def _fold_spliced(tree, hull: tuple, at: int, r: int, gone: list[tuple], fresh: np.ndarray) -> bool:
    """Refold the root from its kept ``hull`` after the splice of ``r`` children at tree index ``at``
    (their old (lo, hi, k, op): ``gone``) and of the children ``fresh``, as _fold_one does for one child's
    change, where that is exact: no intersection among its children (so no child's box restarts the
    fold; none is spliced), and neither the first used child nor what alone bounded a face or set the
    growth taken out, nor a used child put before the first; False where the whole fold is needed."""
    glo, ghi, at_lo, at_hi, grow, first_used, cuts = hull
    union = OP_CODES["union"]
    if cuts or at <= first_used < at + r or tree.count[0] <= WIDE:
        return False
    at_lo, at_hi = at_lo.copy(), at_hi.copy()  # how many used children lie on each face of the hull
    for lo0, hi0, k0, op0 in gone:
        if op0 == union and (lo0 <= hi0).all():
            at_lo -= lo0 == glo
            at_hi -= hi0 == ghi
            if (at_lo < 1).any() or (at_hi < 1).any() or 0.0 < grow <= k0 + 0.0:
                return False
    if first_used >= at + r:
        first_used += len(fresh) - r
    used = fresh[(tree.op[fresh] == union) & ~tree.is_empty[fresh]]
    if len(used) and used[0] < first_used:
        return False
    for c in used.tolist():
        lo1, hi1 = tree.lo[c], tree.hi[c]
        at_lo = np.where(lo1 < glo, 1, at_lo + (lo1 == glo))
        at_hi = np.where(hi1 > ghi, 1, at_hi + (hi1 == ghi))
        glo, ghi = np.minimum(glo, lo1), np.maximum(ghi, hi1)
        grow = max(grow, float(tree.k[c]) + 0.0)
    tree._hulls[0] = (glo, ghi, at_lo, at_hi, grow, first_used, cuts)
    tree.lo[0], tree.hi[0] = glo - grow, ghi + grow
    _empties(tree, np.array([0]))
    return True


def _fold(tree, g: int) -> None:
    """The box of group ``g`` from its children's: an intersection with an empty box empties what came
    before it; then the hull of the unions with a box, grown by the largest k of those after the first."""
    kids = slice(int(tree.first[g]), int(tree.first[g] + tree.count[g]))
    lo, hi = tree.lo[kids], tree.hi[kids]
    full = (lo[:, 0] <= hi[:, 0]) & (lo[:, 1] <= hi[:, 1]) & (lo[:, 2] <= hi[:, 2])
    j = np.arange(kids.stop - kids.start)
    op = tree.op[kids]
    used = full & (op == OP_CODES["union"])
    restart = _restarts(op, full, unbounded(lo, hi), j, np.zeros(len(j), np.int64))
    cut = np.flatnonzero(((op == OP_CODES["intersect"]) & ~full) | restart)
    if len(cut):
        used = (used & (j > cut[-1])) | (restart & (j == cut[-1]))
    some = np.flatnonzero(used)
    if not len(some):
        tree.lo[g], tree.hi[g] = np.inf, -np.inf
    else:
        grows = used.copy()
        grows[some[0]] = False
        grow = np.max(np.where(grows, tree.k[kids] + 0.0, 0.0))
        glo = np.min(np.where(used[:, None], lo, np.inf), axis=0)
        ghi = np.max(np.where(used[:, None], hi, -np.inf), axis=0)
        tree.lo[g], tree.hi[g] = glo - grow, ghi + grow
        if len(j) > WIDE:
            if not hasattr(tree, "_hulls"):
                tree._hulls = {}
            cuts = bool((op == OP_CODES["intersect"]).any())
            at_lo = (used[:, None] & (lo == glo)).sum(axis=0)
            at_hi = (used[:, None] & (hi == ghi)).sum(axis=0)
            tree._hulls[g] = (glo, ghi, at_lo, at_hi, float(grow), kids.start + int(some[0]), cuts)
    _empties(tree, np.array([g]))


def _rewrite(program: Program, changed: np.ndarray, selected) -> np.ndarray:
    """Write again the instructions of tree nodes ``changed`` (a primitive's one, a group's PUSH and POP)
    with the encoder's ``_fill``; the rows written, and the program's bounds brought up to date."""
    tree, items = program.tree, program.items
    item_of = _item_of(program)
    it = item_of[changed]
    it = it[it >= 0]
    starts, ends, group = items.start[it], items.end[it], items.group[it]
    rows = np.concatenate([starts, ends[group] - 1])
    owner = np.concatenate([items.node[it], items.node[it][group]])
    ints = program.data.view(np.int32)
    code = ints[rows, CODE].astype(np.int64)
    push = np.flatnonzero(code == CODE_PUSH)
    after = ints[rows[push], CODE + 3].astype(np.int64) >> JUMP_SHIFT
    fresh = _fill(tree, owner, code, tree.op[owner], tree.k[owner], tree.lo[owner], tree.hi[owner],
                  push, after, selected)
    assert not len(rows) or (code[len(starts):] == CODE_POP).all()
    sizes = slice(MISC + 1, MISC + 4)  # (what grid.typical_size reads: kept where a move leaves it)
    if not np.array_equal(program.data[rows, sizes], fresh.data[:, sizes]):
        program.__dict__.pop("_typical_size", None)
        program.tree.__dict__.pop("_halves", None)
    program.data[rows] = fresh.data
    program.bounds, program.unbounded = fresh.bounds, fresh.unbounded
    return rows


def _typical_spliced(program: Program, out: np.ndarray, put: np.ndarray) -> None:
    """grid.typical_size of ``program`` after a splice took primitives of half-extents ``out`` out and put
    ``put`` in, from the sorted half-extents kept on the tree (made once), so that it costs the splice."""
    tree = program.tree
    halves = tree.__dict__.get("_halves")
    if halves is None:
        halves = np.sort(world_grid.primitive_halves(program.data))
    else:
        for v in out.tolist():
            i = int(np.searchsorted(halves, v))
            if i == len(halves) or halves[i] != v:  # (not found: grid.typical_size reads them all)
                program.__dict__.pop("_typical_size", None)
                tree.__dict__.pop("_halves", None)
                return
            halves = spliced(halves, i, 1, put[:0])
        for v in np.sort(put).tolist():
            halves = spliced(halves, int(np.searchsorted(halves, v)), 0, np.array([v], halves.dtype))
    tree._halves = halves
    mid = len(halves) // 2
    # (the median as np.median takes it, of the middle one or two)
    program.__dict__["_typical_size"] = float(np.median(halves[mid - 1 + len(halves) % 2:mid + 1])) if len(
        halves) else 1.0


def _ranges(rows: np.ndarray) -> list[tuple[int, int]]:
    """Sorted half-open ranges covering ``rows``."""
    if not len(rows):
        return []
    r = np.unique(rows)
    breaks = np.flatnonzero(np.diff(r) > 1)
    begin = np.concatenate([[r[0]], r[breaks + 1]])
    end = np.concatenate([r[breaks], [r[-1]]]) + 1
    return list(zip(begin.tolist(), end.tolist()))


KEEP = "keep"  # _frame: the grid's cells stay as they are


def _frame(plan: world_grid.Plan | None, program: Program, bounds_before, exact_within: float):
    """Where the grid lies after an edit that left ``program.bounds`` (they were ``bounds_before``; None:
    unknown, the primitives' count may have changed): KEEP, a growth for ``grid.regrid`` (grid.reframe),
    or None to build it whole."""
    bounds = program.bounds
    if plan is None or bounds is None:
        return None
    if bounds_before is not None and np.array_equal(bounds_before[0], bounds[0]) and np.array_equal(
            bounds_before[1], bounds[1]):
        return KEEP
    frame = world_grid.reframe(plan, bounds[0], bounds[1], program.items.primitives,
                               max(world_grid.shadow_reach(program), exact_within))
    if frame is None:
        return None
    return KEEP if not frame[0].any() and np.array_equal(frame[1], plan.dims) else frame


def _patch_grid(program: Program, cells: world_grid.Grid, touched: np.ndarray, old_op
                ) -> tuple[list, tuple | None] | None:
    """List again the box of cells that items ``touched`` reached before or reach now (their ops were
    ``old_op``), splicing it into ``cells`` (in place); the word ranges that changed and the cells whose
    clear distances changed (``_splice``), or None to rebuild."""
    plan, items = cells.plan, program.items
    leaf, empty = world_grid.leaves(items, plan.cell, touched)
    inter = world_grid.INTERSECT
    if not np.array_equal(leaf, plan.leaf[touched]) or not np.array_equal(old_op == inter, items.op[touched] == inter):
        return None
    listed = plan.active[touched] & leaf & ~empty & (items.op[touched] != inter)
    was = plan.listed[touched]
    old_first, old_last = plan.first[touched], plan.last[touched]
    new_first, new_last = np.zeros_like(old_first), np.zeros_like(old_last)
    if listed.any():
        new_first[listed], new_last[listed] = world_grid.reach(items, touched[listed], plan)
    same = (was == listed) & ~(listed & ((old_first != new_first) | (old_last != new_last)).any(axis=1))
    if same.all():
        return [], None
    lows = np.concatenate([old_first[was & ~same], new_first[listed & ~same]])
    highs = np.concatenate([old_last[was & ~same], new_last[listed & ~same]])
    plan.listed[touched] = listed
    plan.first[touched], plan.last[touched] = new_first, new_last
    w0, w1 = lows.min(axis=0), highs.max(axis=0)
    wdims = w1 - w0 + 1
    counts, table = world_grid.window_runs(program, plan, w0, wdims)
    return _splice(cells, w0, wdims, counts, table)


def _splice(cells: world_grid.Grid, w0, wdims, counts: np.ndarray, table: np.ndarray) -> tuple[list, tuple | None]:
    """Put the runs of the box of cells ``w0 .. w0 + wdims - 1`` (``counts`` a cell in the box's order,
    ``table`` their runs) in ``cells.words``: the word ranges that changed and the box of cells (first,
    last) whose clear distances changed (None: none did), which a cell filled or emptied changes within
    CLEAR_CELLS of it.

    A cell whose runs are no more than before keeps their place; one with more has them written after
    the table's last run, its header pointing there, and the runs it leaves are dead (``Grid.dead``). So
    no run after the box moves: at 100000 primitives that was half the table (tens of MB) moved on the
    CPU and on the GPU whenever an edit changed a cell's count. Once the dead runs outnumber
    DEAD_SHARE of the live ones the words are packed again (``grid.pack``) and uploaded whole."""
    plan = cells.plan
    n_cells = int(np.prod(plan.dims))
    table_at = 4 * n_cells
    words = cells.words
    n_runs = (len(words) - table_at) // 2  # (the live and the dead)
    box_cells = world_grid.cell_index(plan.dims, w0, wdims)
    head = words[:table_at].reshape(n_cells, 4)
    counts = np.asarray(counts, np.int64)
    old_counts = head[box_cells, 1].astype(np.int64)
    first = head[box_cells, 0].astype(np.int64)
    grows = counts > old_counts
    added = int(counts[grows].sum())
    first[grows] = n_runs + world_grid.exclusive_sum(counts * grows)[grows]
    out = _room(words, len(words) + 2 * added) if added else words
    runs = out[table_at:].reshape(-1, 2)
    at = np.repeat(first - world_grid.exclusive_sum(counts), counts) + np.arange(len(table))  # (each new run's place)
    kept = at < n_runs
    differ = np.ones(len(table), bool)
    differ[kept] = (runs[at[kept]] != table[kept]).any(axis=1)
    runs[at] = table
    head = out[:table_at].reshape(n_cells, 4)
    moved = (head[box_cells, 0] != first) | (old_counts != counts)
    head[box_cells, 0], head[box_cells, 1] = first, counts
    cells.words = out
    cells.dead += int(old_counts.sum() - counts[~grows].sum())
    changed = _word_ranges(4 * box_cells[moved], 4) + _word_ranges(table_at + 2 * at[differ], 2)
    cleared = None
    if not np.array_equal(old_counts > 0, counts > 0):  # cells emptied or filled: the clear distances
        listed = head[:, 1] > 0
        n_listed, n_box = int(listed.sum()), int((counts > 0).sum())
        grid_head = head.reshape(*(int(v) for v in plan.dims), 4)
        if n_listed == 0 or (n_listed == n_box and not (old_counts > 0).any()):  # (none listed: FAR)
            c0, c1 = np.zeros(3, np.int64), plan.dims - 1
            clear = world_grid.clearance(plan, listed).reshape(tuple(plan.dims))
        else:  # near them (grid.clearance_near)
            c0, c1, clear = world_grid.clearance_near(plan, listed, w0, w0 + wdims - 1)
        view = grid_head[c0[0]:c1[0] + 1, c0[1]:c1[1] + 1, c0[2]:c1[2] + 1, 2]
        moved_clear = np.argwhere(view != clear.view(np.uint32))
        if len(moved_clear):  # (the cells whose clear distance changed)
            cleared = (moved_clear.min(axis=0) + c0, moved_clear.max(axis=0) + c0)
            at_cells = np.ravel_multi_index(tuple((moved_clear + c0).T), tuple(plan.dims))
            changed += _word_ranges(4 * at_cells, 4)
        view[...] = clear.view(np.uint32)
    live = (len(cells.words) - table_at) // 2 - cells.dead
    if cells.dead > max(DEAD_LEAST, DEAD_SHARE * live):  # (rarely: a few thousand edits at 100000)
        packed = world_grid.pack(cells, _roomy)
        cells.words, cells.dead = packed, 0
        return [(0, len(packed))], cleared
    return changed, cleared


DEAD_SHARE = 1 / 4  # the dead runs of a grid's table (Grid.dead) at most this share of its live ones ...
DEAD_LEAST = 1 << 16  # ... or this many, before _splice packs it
GAP = 64  # words between two changed ranges below which they are uploaded as one


def _word_ranges(starts: np.ndarray, size: int) -> list[tuple[int, int]]:
    """Half-open word ranges covering the items of ``size`` words at ``starts`` (in any order), those less
    than GAP words apart in one."""
    if not len(starts):
        return []
    starts = np.sort(starts)
    cut = np.flatnonzero(np.diff(starts) > size + GAP)
    lo = starts[np.concatenate([[0], cut + 1])]
    hi = starts[np.concatenate([cut, [len(starts) - 1]])] + size
    return list(zip(lo.tolist(), hi.tolist()))


ROOM = 1.25  # arrays that a splice moved keep this much room to grow in place
_ROOMY: weakref.WeakValueDictionary = weakref.WeakValueDictionary()  # the buffers with room, by address


def _shift(values: np.ndarray, past: int, delta: int) -> None:
    """Add ``delta`` to the ``values`` from ``past`` on (indices after a splice's place), in place. (By
    their indices: numpy's ``where=`` is 4x slower where many move, as the tree indices of the groups'
    children do after an add to the root.)"""
    if delta:
        at = np.flatnonzero(values >= past)
        values[at] += delta


def _room(array: np.ndarray, length: int) -> np.ndarray:
    """``array`` as an array of ``length`` rows (its first ones kept: those past its end undefined) in
    the buffer with room that it is a view of where that is long enough, else in a new one with room."""
    owner = _ROOMY.get(array.ctypes.data)
    if (owner is not None and array.base is owner and len(owner) >= length and owner.dtype == array.dtype
            and owner.shape[1:] == array.shape[1:] and array.flags.c_contiguous):
        return owner[:length]
    grown = np.empty((int(max(length, len(array)) * ROOM) + 64,) + array.shape[1:], array.dtype)
    grown[:len(array)] = array
    _ROOMY[grown.ctypes.data] = grown
    return grown[:length]


def _roomy(length: int) -> np.ndarray:
    """A uint32 array of ``length`` in a buffer with room (_room), contents undefined."""
    return _room(np.zeros(0, np.uint32), length)
