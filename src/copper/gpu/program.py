"""Flattens a scene tree into the instruction list that ``wgsl/scene.wgsl`` interprets.

Each primitive becomes one instruction carrying its world-to-local map (so the transforms of its groups
are folded into it), its sizes, colour, op and k in world units. A group becomes PUSH, its children, POP
(with the group's op and k). Every instruction carries the world box of what it folds in, and a PUSH the
index after its POP, so the interpreter can skip what cannot change the result.

Runs of hard unions (k = 0) are associative and commutative, so a long run is regrouped into a bounding
volume hierarchy of PUSH/POP pairs: the interpreter then visits O(log n) boxes per step instead of n, and
the field is the same (min is min in any order). Smooth unions, subtractions and intersections keep their
place in the fold. Hidden nodes are left out. Every edit of the scene rewrites this array; no shader
changes. So that re-encoding stays well within a frame, the only Python code per node is walking the tree
and reading its fields: transforms, boxes and (for the flat encoding) every instruction's place are array
operations, a level of the tree at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain
from operator import attrgetter

import numpy as np

from ..scene import Group, Node, Primitive, Scene, transform
from ..sdf import bounds as sdf_bounds
from ..sdf.primitives import SPECS, unbounded
from . import modifier_records
from .layout import Bindings, Struct

# The instruction set. Every constant here reaches scene.wgsl through wgsl_definitions(); primitives take
# the codes below CODE_PUSH (copper.sdf.primitives.SPECS).
CODE_PUSH, CODE_POP, CODE_HINT = 64, 65, 66
_CODE_NOTES = {"PUSH": "open a group: a new empty running result",
               "POP": "close it: fold it into the one below with op and k",
               "HINT": "points inside the parts of a hard-union level: see hint_bound()"}
OP_CODES = {"union": 0, "subtract": 1, "intersect": 2}
FLAG_SELECTED = 1
FLAG_BOXED = 2  # a primitive's distance is at least the distance to its box (below a non-uniform scale)
FLAG_MODIFIED = 4  # a PUSH or POP of a node with modifiers (copper.gpu.modifier_records; wgsl/scene.wgsl)
JUMP_SHIFT = 8  # a PUSH's flags word holds the index after its POP above this many bits of flags
STACK = 16  # the interpreter's stack; user nesting is at most copper.scene.MAX_DEPTH
NOWHERE = 1e9  # the box centre of what draws nothing: always skipped
F32_MAX = float(np.finfo(np.float32).max)
BVH_MIN_RUN = 8  # shorter runs of hard unions stay flat
BVH_FANOUT = 8

INST = Struct("Inst", [
    ("m0", "vec4f", "rows of the world-to-local affine map: local = (dot(m0.xyz, p) + m0.w, ...)"),
    ("m1", "vec4f", ""),
    ("m2", "vec4f", ""),
    ("p0", "vec4f", "sizes, packed as copper.sdf.primitives.PrimitiveSpec says"),
    ("box_c", "vec4f", "xyz: centre of the world bounding box of what the instruction folds in"),
    ("color_k", "vec4f", "rgb, blend radius k in world units"),
    ("misc", "vec4f", "x: local-to-world distance scale; yzw: half extents of the bounding box"),
    ("code", "vec4i", "x: primitive or PUSH/POP/HINT, y: op, z: node id, w: flags | (PUSH) the index after "
                      "the matching POP << JUMP_SHIFT"),
])
INST_FLOATS = INST.nbytes // 4
# the first float column of each field in Program.data
M0, P0, BOX_C, COLOR_K, MISC, CODE = (INST.dtype.fields[n][1] // 4 for n in ("m0", "p0", "box_c", "color_k",
                                                                               "misc", "code"))
SCENE_INFO = Struct("SceneInfo", [
    ("count", "u32", ""),
    ("cull", "u32", "1: skip what the bounding boxes prove cannot change the fold (exact)"),
    ("runs_at", "u32", "where the runs start in `cells` (4 words a cell before them)"),
    ("modified", "u32", "1: some node has modifiers (a uniform branch: without, their code is never run)"),
    ("dims", "vec4u", "xyz: cells along each axis of the world grid"),
    ("origin", "vec4f", "xyz: its low corner"),
    ("inv_cell", "vec4f", "xyz: 1 / the edges of a cell"),
])
SCENE_BINDINGS = Bindings("scene_bindings", [
    ("insts", 0, "storage, read", "array<Inst>", ""),
    ("scene_info", 1, "uniform", "SceneInfo", ""),
    # The world grid (copper/gpu/grid.py): per cell (first run, run count, clear as f32 bits, 0), then per
    # run (first instruction, end). A point folds only its cell's runs and caps the result by `clear`.
    ("cells", 15, "storage, read", "array<u32>", "copper.gpu.grid"),
    # The mesh nodes' distance grids (copper/gpu/mesh_atlas.py): all of them packed in one r32float 3D
    # texture, read texel by texel, and per grid a header (cell, its corner in the atlas, samples per axis).
    ("mesh_atlas", 24, "", "texture_3d<f32>", "copper.gpu.mesh_atlas"),
    ("mesh_grids", 26, "storage, read", "array<vec4u>", "copper.gpu.mesh_atlas: a header per grid"),
    # The profiles of extrusions and revolutions (copper/gpu/profile_buffer.py): per profile its count of 2D
    # instructions, then each one's code and parameters (f32 bits), a polygon's points among them.
    ("profiles", 25, "storage, read", "array<u32>", "copper.gpu.profile_buffer"),
    # The records of the nodes with modifiers (copper/gpu/modifier_records.py), each at the index its PUSH
    # and POP hold in p0.x; beside the materials' binding, above those of the shaders' own.
    ("mods", 30, "storage, read", "array<vec4f>", "copper.gpu.modifier_records"),
])


def wgsl_definitions() -> dict[str, str]:
    """The instruction set as WGSL: ``scene_constants`` (codes, flags, limits) and ``primitive_distance``
    (the primitives' switch, with the code of those that primitives.wgsl does not hold)."""
    consts = [f"const PRIM_{s.kind.upper()}: i32 = {s.code};" for s in SPECS.values()]
    for name, code in (("PUSH", CODE_PUSH), ("POP", CODE_POP), ("HINT", CODE_HINT)):
        consts.append(f"const CODE_{name}: i32 = {code};   // {_CODE_NOTES[name]}")
    consts += [f"const OP_{op.upper()}: i32 = {c};" for op, c in OP_CODES.items()]
    consts += [f"const STACK: i32 = {STACK};", f"const FLAG_SELECTED: i32 = {FLAG_SELECTED};",
               f"const FLAG_BOXED: i32 = {FLAG_BOXED};", f"const FLAG_MODIFIED: i32 = {FLAG_MODIFIED};",
               f"const JUMP_SHIFT: u32 = {JUMP_SHIFT}u;", f"const FLAGS_MASK: i32 = {(1 << JUMP_SHIFT) - 1};"]
    *cases, last = SPECS.values()
    switch = [f"        case PRIM_{s.kind.upper()}: {{ return {s.call()}; }}" for s in cases]
    switch.append(f"        default: {{ return {last.call()}; }}")
    return {"scene_constants": "\n".join(consts),
            "primitive_functions": "\n".join(s.wgsl_source for s in SPECS.values() if s.wgsl_source),
            "primitive_distance": "\n".join(["fn primitive_distance(kind: i32, q: vec3f, p0: vec4f) -> f32 {",
                                              "    switch kind {", *switch, "    }", "}"])}


@dataclass
class Items:
    """Every node of a ``flat`` encoding, in instruction order: node j is instructions ``start[j]:end[j]``
    (a primitive, or a group's PUSH ... POP), folded into its parent's result (item ``parent[j]``, -1 for
    the top level) with ``op[j]`` (OP_CODES) and blend radius ``k[j]`` (world units); its field is at
    least the distance to its world box ``lo[j]..hi[j]`` outside it (lo > hi: empty)."""

    start: np.ndarray
    end: np.ndarray
    parent: np.ndarray
    group: np.ndarray  # bool: a group (PUSH at start, POP at end - 1)
    lo: np.ndarray
    hi: np.ndarray
    op: np.ndarray
    k: np.ndarray
    primitives: int
    node: np.ndarray | None = None  # the tree index of each item (copper.gpu.incremental patches by it)
    modified: np.ndarray | None = None  # bool: a node with modifiers (listed whole: its inside is unmodified)

    def __len__(self) -> int:
        return len(self.start)


@dataclass
class Program:
    """The encoded scene: ``data`` is (n, 32) float32 with the last 4 columns holding int32 bits."""

    data: np.ndarray
    nodes: list[Node] = field(default_factory=list)  # the node of each instruction (a group for PUSH/POP)
    bounds: tuple[np.ndarray, np.ndarray] | None = None  # the world box of the whole surface (its bounded part)
    unbounded: bool = False  # the surface reaches to infinity (a plane in a union): rays march past the box
    items: Items | None = None  # the nodes of a flat encoding (copper.gpu.grid lists them per cell)
    tree: _Tree | None = None  # what a flat encoding was made from (copper.gpu.incremental patches it)
    # the records of the nodes with modifiers ((m, 4) float32: copper.gpu.modifier_records), read from
    # the index their PUSH and POP hold
    modifiers: np.ndarray = field(default_factory=lambda: np.zeros((1, 4), np.float32))

    @property
    def count(self) -> int:
        return len(self.nodes)

    @property
    def records(self) -> np.ndarray:
        """``data`` as (n,) records of the INST layout, by field name (a view)."""
        return self.data.view(INST.dtype)[:, 0]

    def code_counts(self) -> np.ndarray:
        """How many instructions hold each code (index: the code), kept on the program: a patch that
        moves instructions (copper.gpu.incremental) counts what it puts in and takes out."""
        found = self.__dict__.get("_code_counts")
        if found is None:
            found = self.__dict__["_code_counts"] = np.bincount(self.data.view(np.int32)[:, CODE],
                                                                minlength=CODE_HINT + 1)
        return found


def _columns(nodes: list[Node], names: tuple[str, ...], widths: tuple[int, ...]) -> dict[str, np.ndarray]:
    """The fields ``names`` of every node, ``widths`` floats each (1: a number, (n,); more: a tuple,
    (n, width)), in two C-level passes over the nodes, one for the numbers and one for the tuples.

    A node's fields lie together in memory and a large scene's nodes do not fit in the cache, so a pass
    a field read every node's fields again from memory; and no tuple made for a node outlives its read,
    so nothing here grows the collector's generations (tuples kept a node each made large builds pay for
    full collections of the scene's objects: docs/performance.md, "The full build, fifth session")."""
    n, out = len(nodes), {}
    for vector in (False, True):
        part = [(name, w) for name, w in zip(names, widths) if (w > 1) == vector]
        if not part:
            continue
        row = sum(w for _, w in part)
        values = map(attrgetter(*(name for name, _ in part)), nodes)
        if len(part) > 1:
            values = chain.from_iterable(values)
        if vector:
            values = chain.from_iterable(values)
        flat = np.fromiter(values, np.float64, n * row).reshape(n, row)
        at = 0
        for name, w in part:
            out[name] = np.ascontiguousarray(flat[:, at] if w == 1 else flat[:, at:at + w])
            at += w
    return out


def _scales(nodes: list[Node]) -> np.ndarray:
    """The scale of every node as (n, 3) factors along its own axes (a uniform scale three times)."""
    values = list(map(attrgetter("scale"), nodes))
    try:
        return np.repeat(np.fromiter(values, np.float64, len(values))[:, None], 3, axis=1)
    except (TypeError, ValueError):  # some are non-uniform
        return np.array([transform.scale_vector(v) for v in values]).reshape(-1, 3)


def compose(a_p: np.ndarray, t_p: np.ndarray, s_p: np.ndarray, general_p: np.ndarray, rot: np.ndarray,
            scale: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The world maps (A, t), distance scales and generality of nodes with rotations ``rot`` (n, 3, 3),
    scales (n, 3) and positions under parents of world maps ``a_p``, ``t_p``. Down a chain of uniform
    scales the distance scale is their product, exactly; below any non-uniform scale, A is a general
    linear map and the distance scale its smallest singular value (a local distance times it is a lower
    bound of the world distance, and 1-Lipschitz)."""
    a = a_p @ (rot * scale[:, None, :])
    t = np.einsum("nij,nj->ni", a_p, pos) + t_p
    general = general_p | (scale[:, 0] != scale[:, 1]) | (scale[:, 1] != scale[:, 2])
    s = s_p * scale[:, 0]
    if general.any():
        s[general] = np.linalg.svd(a[general], compute_uv=False)[:, -1]
    return a, t, s, general


class _ClassCodes(dict):
    """The instruction code of each node class's kind (its PrimitiveSpec's), 0 for a group: looked up by
    the node's type, a C call, where its ``kind`` is a class attribute found through the class. Made for
    one encoding (a primitive may be registered between two: copper.sdf.primitives.register)."""

    def __missing__(self, cls: type) -> int:
        code = self[cls] = 0 if cls.kind == "group" else SPECS[cls.kind].code
        return code


class _OpModified(dict):
    """By a node's (op, modifiers): its op's code (OP_CODES), plus _MODIFIED where it has modifiers; so one
    lookup in C reads both. A node with modifiers misses (its tuple of them is its own) and is not kept."""

    def __missing__(self, key: tuple[str, tuple]) -> int:
        return OP_CODES[key[0]] | (_MODIFIED if key[1] else 0)


_MODIFIED = 4
_VISIBLE = attrgetter("visible")  # (filter calls it in C: no bytecode a child, as a comprehension runs)
_OP_MODIFIED = _OpModified({(op, ()): code for op, code in OP_CODES.items()})


def _kind_codes(nodes: list[Node], codes: _ClassCodes | None = None) -> np.ndarray:
    """The instruction code of each node's kind (its PrimitiveSpec's), 0 for a group; ``codes``: those of
    the classes already looked up in this encoding."""
    codes = _ClassCodes() if codes is None else codes
    return np.fromiter(map(codes.__getitem__, map(type, nodes)), np.int64, len(nodes))


def _primitive_fields(prims: list[Primitive], code: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sizes (the instruction's four parameters), boxes in their own frames (centre y, half extents x, y,
    z) and inside points in their own frames of primitives of kind codes ``code``, by their PrimitiveSpecs.
    Read a kind at a time, so each size field is one array and each spec function one call."""
    n = len(prims)
    params, box, inside = np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 3))
    for spec in SPECS.values():
        sel = np.flatnonzero(code == spec.code)
        if len(sel):
            nodes = list(map(prims.__getitem__, sel.tolist()))
            params[sel], box[sel], inside[sel] = _kind_fields(spec, nodes, _columns(nodes, spec.sizes, spec.widths()))
    return params, box, inside


def _kind_fields(spec, nodes: list[Primitive], sizes: dict[str, np.ndarray]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_primitive_fields`` of ``nodes``, all of ``spec``'s kind, whose size fields are ``sizes``."""
    n = len(nodes)
    params, box = np.zeros((n, 4)), np.zeros((n, 4))
    at = 0
    for name, width in zip(spec.sizes, spec.widths()):
        params[:, at:at + width] = sizes[name].reshape(n, width)
        at += width
    box[:, 0], box[:, 1:] = spec.bounds(**sizes) if spec.node_bounds is None else spec.node_bounds(nodes)
    inside = spec.inside(**sizes) if spec.node_inside is None else spec.node_inside(nodes)
    return params, box, inside


def _quat_matrices(q: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) to (n, 3, 3) rotation matrices."""
    w, x, y, z = q.T
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = 2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)
    m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = 2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)
    return m


class _Tree:
    """The visible nodes with their parents, fields, world transforms and boxes, as arrays by tree index.

    Nodes are numbered breadth first (the root is 0): each depth is one range of indices (``levels``), and a
    group's visible children are one range ``first[g]:first[g] + count[g]`` in fold order. So transforms
    are composed, and boxes folded, a level at a time in array operations; the only Python code per node
    is the walk and reading its fields, which an edit of a 1000-object scene repeats every time."""

    def __init__(self, root: Node):
        self.nodes: list[Node] = [root]
        by_class = _ClassCodes()
        codes = [_kind_codes([root], by_class)]  # each level's kind codes: 0 for a group
        self.levels = [0, 1]  # depth d is indices levels[d]:levels[d + 1]
        opened, firsts, counts = [], [], []  # each group with its first child and how many it has
        frontier = np.flatnonzero(codes[0] == 0)  # the groups of the last level
        while len(frontier):
            for g in frontier.tolist():
                kids = list(filter(_VISIBLE, self.nodes[g].children))
                opened.append(g)
                firsts.append(len(self.nodes))
                counts.append(len(kids))
                self.nodes.extend(kids)
            start = self.levels[-1]
            codes.append(_kind_codes(self.nodes[start:], by_class))
            frontier = np.flatnonzero(codes[-1] == 0) + start
            self.levels.append(len(self.nodes))
        nodes, n = self.nodes, len(self.nodes)
        self.code = np.concatenate(codes)  # each primitive's instruction code, 0 for a group
        self.group = self.code == 0
        self.first, self.count = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.first[opened], self.count[opened] = firsts, counts
        self.parent = np.full(n, -1, np.int64)
        self.parent[1:] = np.repeat(np.array(opened, np.int64), counts)
        self.depth = np.repeat(np.arange(len(self.levels) - 1), np.diff(self.levels))
        # the fields of a kind of node in two passes over its nodes (_columns: those every node has and
        # a primitive's colour and sizes), the op and the modifiers in one pass over all
        self.params, self.color = np.zeros((n, 4)), np.zeros((n, 3))
        self.inside = np.zeros((n, 3))  # a point inside each primitive, in its own frame
        k, ids = np.empty(n), np.empty(n)
        pos, quat, scale, local_box = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.zeros((n, 4))
        spec_of = {s.code: s for s in SPECS.values()}
        for code in np.unique(self.code).tolist():
            sel = np.flatnonzero(self.code == code)
            part = list(map(nodes.__getitem__, sel.tolist()))
            spec = spec_of.get(code)
            if spec is None:
                names, widths = ("k", "id"), (1, 1)
            else:
                names, widths = ("color", *spec.sizes, "k", "id"), (3, *spec.widths(), 1, 1)
            try:
                fields = _columns(part, (*names, "scale", "position", "rotation"), (*widths, 1, 3, 4))
                scale[sel] = fields.pop("scale")[:, None]
            except (TypeError, ValueError):  # some scales are non-uniform
                fields = _columns(part, (*names, "position", "rotation"), (*widths, 3, 4))
                scale[sel] = _scales(part)
            k[sel], ids[sel], pos[sel], quat[sel] = (fields.pop(f) for f in ("k", "id", "position", "rotation"))
            if spec is not None:
                self.color[sel] = fields.pop("color")
                self.params[sel], local_box[sel], self.inside[sel] = _kind_fields(spec, part, fields)
        op = np.fromiter(map(_OP_MODIFIED.__getitem__, map(attrgetter("op", "modifiers"), nodes)), np.int64, n)
        self.op = op & (_MODIFIED - 1)
        self.ids = ids.astype(np.int64)
        self.prims = np.flatnonzero(~self.group)
        self._transforms(pos, quat, scale)
        # k is in the units of the parent's frame
        self.k = k * self.parent_s
        # nodes with modifiers: their chains of boxes in their own frames (copper.sdf.bounds), and what
        # lies inside one (its boxes are those of the unmodified world)
        self.modified = (op & _MODIFIED) != 0
        self.chains = {i: sdf_bounds.chain(nodes[i]) for i in np.flatnonzero(self.modified).tolist()}
        self.in_modified = np.zeros(n, bool)
        for d in range(1, len(self.levels) - 1):
            idx = self.level(d)
            p = self.parent[idx]
            self.in_modified[idx] = self.in_modified[p] | self.modified[p]
        self._boxes(local_box[self.prims])

    @property
    def children(self) -> dict[int, list[int]]:
        """Each group's visible children in fold order (what the BVH encoding walks)."""
        return {g: list(range(self.first[g], self.first[g] + self.count[g]))
                for g in np.flatnonzero(self.group).tolist()}

    def level(self, d: int) -> slice:
        return slice(self.levels[d], self.levels[d + 1])

    def parents(self, d: int) -> np.ndarray:
        """The groups whose children are depth ``d``, in order: their children ranges tile the level."""
        return np.flatnonzero(self.count[self.level(d - 1)] > 0) + self.levels[d - 1]

    def _transforms(self, pos: np.ndarray, quat: np.ndarray, scale: np.ndarray) -> None:
        """World map of each node's frame: world = A @ local + t, A = R diag(s) composed down the tree, and
        ``s``, the smallest singular value of A: local distances times it are world distance bounds."""
        n = len(self.nodes)
        rot = _quat_matrices(quat)
        self.a, self.t, self.s = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty(n)
        self.general = np.zeros(n, bool)  # A is more than a uniformly scaled rotation
        top = slice(0, 1)
        self.a[top], self.t[top], self.s[top], self.general[top] = compose(
            np.eye(3)[None], np.zeros((1, 3)), np.ones(1), np.zeros(1, bool), rot[top], scale[top], pos[top])
        for d in range(1, len(self.levels) - 1):
            idx = self.level(d)
            p = self.parent[idx]
            self.a[idx], self.t[idx], self.s[idx], self.general[idx] = compose(
                self.a[p], self.t[p], self.s[p], self.general[p], rot[idx], scale[idx], pos[idx])
        # the scale of each node's parent frame: k is in those units
        self.parent_s = np.where(self.parent >= 0, self.s[np.maximum(self.parent, 0)], 1.0)

    def _boxes(self, local_box: np.ndarray) -> None:
        """World boxes (lo, hi) of every node; empty boxes have lo > hi (see ``copper.sdf.bounds``)."""
        n = len(self.nodes)
        self.lo = np.full((n, 3), np.inf)
        self.hi = np.full((n, 3), -np.inf)
        prims = self.prims
        if len(prims):
            centre = np.zeros((len(prims), 3))
            centre[:, 1] = local_box[:, 0]
            a = self.a[prims]
            c = np.einsum("nij,nj->ni", a, centre) + self.t[prims]
            e = np.einsum("nij,nj->ni", np.abs(a), local_box[:, 1:])
            self.lo[prims], self.hi[prims] = c - e, c + e
        # a primitive with modifiers keeps its own box for its instruction inside its PUSH and POP
        modified_prims = [i for i in self.chains if not self.group[i]]
        self.inner = {i: (self.lo[i].copy(), self.hi[i].copy()) for i in modified_prims}
        self._modified_boxes(modified_prims)
        # groups, deepest first, folding their children's boxes as the fold folds their fields
        # (the groups of depth d get their boxes from their children's, then those with modifiers theirs)
        deepest = len(self.levels) - 2
        for d in range(deepest, -1, -1):
            if d < deepest:
                self._fold_boxes(d + 1)
            self._modified_boxes([i for i in self.chains if self.group[i] and self.depth[i] == d])
        lo, hi = self.lo, self.hi
        self.is_empty = (lo[:, 0] > hi[:, 0]) | (lo[:, 1] > hi[:, 1]) | (lo[:, 2] > hi[:, 2])

    def _modified_boxes(self, idx: list[int]) -> None:
        """The world boxes of nodes ``idx`` (with modifiers): their modified box in their own frames, moved."""
        for i in idx:
            box = self.chains[i][-1]
            if box is None:
                self.lo[i], self.hi[i] = np.inf, -np.inf
                continue
            lo, hi = box
            c = self.a[i] @ ((lo + hi) / 2) + self.t[i]
            e = np.abs(self.a[i]) @ ((hi - lo) / 2)
            self.lo[i], self.hi[i] = c - e, c + e

    def _fold_boxes(self, d: int) -> None:
        """The boxes of the groups whose children are depth ``d``, by the rules of copper.sdf.bounds: an
        intersection with an empty box empties what came before it; then the hull of the unions with a box,
        grown by the largest k of those after the first. A group's children are one range of the level, so
        each rule is a running maximum or a reduction over those ranges."""
        kids = self.level(d)
        if kids.start == kids.stop:
            return
        lo, hi = self.lo[kids], self.hi[kids]
        full = (lo[:, 0] <= hi[:, 0]) & (lo[:, 1] <= hi[:, 1]) & (lo[:, 2] <= hi[:, 2])
        j = np.arange(kids.stop - kids.start)
        groups = self.parents(d)
        begin, count = self.first[groups] - kids.start, self.count[groups]  # children begin:begin + count
        used = full & (self.op[kids] == OP_CODES["union"])
        restart = _restarts(self.op[kids], full, unbounded(lo, hi), j, np.repeat(begin, count))
        cut = ((self.op[kids] == OP_CODES["intersect"]) & ~full) | restart
        if cut.any():  # only what follows the last emptying (or restarting) intersection of its group counts
            last_cut = np.repeat(np.maximum.accumulate(np.where(cut, j, -1))[begin + count - 1], count)
            used = (used & (j > last_cut)) | (restart & (j == last_cut))
        first_used = np.minimum.reduceat(np.where(used, j, len(j)), begin)
        grows = used & (j != np.repeat(first_used, count))
        # (+ 0.0: a k of -0.0 grows nothing, as max(0.0, -0.0) is 0.0)
        grow = np.maximum.reduceat(np.where(grows, self.k[kids] + 0.0, 0.0), begin)[:, None]
        glo = np.minimum.reduceat(np.where(used[:, None], lo, np.inf), begin, axis=0)
        ghi = np.maximum.reduceat(np.where(used[:, None], hi, -np.inf), begin, axis=0)
        some = (first_used < len(j))[:, None]
        self.lo[groups] = np.where(some, glo - grow, np.inf)
        self.hi[groups] = np.where(some, ghi + grow, -np.inf)


def _restarts(op: np.ndarray, full: np.ndarray, unbound: np.ndarray, j: np.ndarray, begin: np.ndarray) -> np.ndarray:
    """Which children (``j``: their places, ``begin``: where each one's group begins) are intersections that
    start their group's box again from their own (copper.sdf.bounds._fold): bounded ones where the running
    box is unbounded, that is, the first bounded or empty intersection after an unbounded union."""
    inter = op == OP_CODES["intersect"]
    if not (inter.any() and unbound.any()):
        return np.zeros(len(op), bool)

    def last_before(mask):
        at = np.maximum.accumulate(np.where(mask, j, -1))
        return np.concatenate([[-1], at[:-1]])

    u = last_before((op == OP_CODES["union"]) & unbound)
    return inter & full & ~unbound & (u >= begin) & (u > last_before(inter & ~unbound))


def _morton_order(centres: np.ndarray) -> np.ndarray:
    """Indices that sort points along a Z-order curve (10 bits an axis): near in order, near in space."""
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    q = ((centres - lo) / np.maximum(hi - lo, 1e-12) * 1023).astype(np.uint64)
    code = np.zeros(len(centres), dtype=np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((q[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return np.argsort(code, kind="stable")


def encode(scene: Scene | Node, selected: set[int] | frozenset[int] = frozenset(), flat: bool = False) -> Program:
    """The instruction list of ``scene``; nodes whose id is in ``selected`` carry the selected flag.

    ``flat``: no BVH; every node keeps its place and is one of ``Program.items``, which the world grid
    (``copper.gpu.grid``) lists per cell instead."""
    root = scene.root if isinstance(scene, Scene) else scene
    if not root.visible:
        return Program(np.zeros((0, INST_FLOATS), np.float32))
    tree = _Tree(root)
    if flat:
        return _encode_flat(tree, selected)
    depth_below = _depth_below(tree)
    children = tree.children
    # one record per instruction: (code, tree index, op, k in world units, box); a box is a tree index
    # (>= 0) or -1 - an index into extra_boxes (the regrouped unions)
    records: list[tuple[int, int, int, float, int]] = []
    extra_boxes: list[tuple[np.ndarray, np.ndarray]] = []
    jumps: list[tuple[int, int]] = []
    modified: list[tuple[int, int, int]] = []  # (PUSH row, POP row, tree index) of the nodes with modifiers
    union = OP_CODES["union"]

    def node_instructions(i: int, depth: int) -> None:
        node = tree.nodes[i]
        k = tree.k[i]
        op = OP_CODES[node.op]
        if isinstance(node, Primitive):
            if not tree.modified[i]:
                records.append((tree.code[i], i, op, k, i))
                return
            # PUSH, the primitive (its own box, folded into the empty PUSH), POP
            push = len(records)
            records.append((CODE_PUSH, i, op, k, i))
            extra_boxes.append(tree.inner[i])
            records.append((tree.code[i], i, union, 0.0, -len(extra_boxes)))
            records.append((CODE_POP, i, op, k, i))
            jumps.append((push, len(records)))
            modified.append((push, len(records) - 1, i))
            return
        kids = children[i]
        if not kids and node.op != "intersect":  # the empty field changes only an intersect
            return
        push = len(records)
        records.append((CODE_PUSH, i, op, k, i))
        group_body(kids, depth + 1, i)
        records.append((CODE_POP, i, op, k, i))
        jumps.append((push, len(records)))
        if tree.modified[i]:
            modified.append((push, len(records) - 1, i))

    def group_body(kids: list[int], depth: int, g: int) -> None:
        run: list[int] = []
        for c in kids + [-1]:
            node = tree.nodes[c] if c >= 0 else None
            if node is not None and node.op == "union" and node.k == 0.0 and not tree.is_empty[c]:
                run.append(c)
                continue
            if run:
                levels = int(np.ceil(np.log(len(run)) / np.log(BVH_FANOUT)))
                if len(run) >= BVH_MIN_RUN and depth + levels + max(depth_below[c] for c in run) < STACK:
                    items = np.array(run)
                    order = items[_morton_order((tree.lo[items] + tree.hi[items]) / 2)]
                    bvh(order, depth, g)
                else:
                    for r in run:
                        node_instructions(r, depth)
                run = []
            if node is not None:
                node_instructions(c, depth)

    def bvh(items: np.ndarray, depth: int, g: int) -> None:
        """Hard-union items (in Z order) as nested PUSH/POP unions: up to BVH_FANOUT parts of a power of
        BVH_FANOUT items each, so that the leaves hold BVH_FANOUT primitives. Each level starts with a HINT:
        a point inside each part, whose distance bounds the level's result from above, so that parts far
        from the point are skipped whatever their order (a fixed order would enter the first part always)."""
        if len(items) <= BVH_FANOUT:
            parts = [items[j:j + 1] for j in range(len(items))]
        else:
            chunk = BVH_FANOUT ** int(np.ceil(np.log(len(items)) / np.log(BVH_FANOUT)) - 1)
            parts = [items[start:start + chunk] for start in range(0, len(items), chunk)]
        hints[len(records)] = np.array([_inside_point(part) for part in parts])
        records.append((CODE_HINT, g, union, 0.0, g))
        for part in parts:
            if len(part) == 1:
                node_instructions(int(part[0]), depth)
                continue
            extra_boxes.append((tree.lo[part].min(axis=0), tree.hi[part].max(axis=0)))
            box = -len(extra_boxes)
            push = len(records)
            records.append((CODE_PUSH, g, union, 0.0, box))
            bvh(part, depth + 1, g)
            records.append((CODE_POP, g, union, 0.0, box))
            jumps.append((push, len(records)))

    def _inside_point(part: np.ndarray) -> np.ndarray:
        """A world point inside one primitive of ``part`` (the middle one in Z order), or nowhere."""
        p = inside[part[len(part) // 2]]
        if not np.isnan(p[0]):
            return p
        ok = np.nonzero(~np.isnan(inside[part, 0]))[0]
        return inside[part[ok[0]]] if len(ok) else np.full(3, NOWHERE)

    inside = _inside_points(tree)
    hints: dict[int, np.ndarray] = {}
    if isinstance(root, Group) and not tree.modified[0]:
        group_body(children[0], 0, 0)
    else:
        node_instructions(0, 0)
    return _pack(tree, records, extra_boxes, jumps, selected, hints, modified)


def _encode_flat(tree: _Tree, selected) -> Program:
    """The flat encoding, placed by arithmetic rather than by walking the tree: every node keeps its place
    in the fold, so a node's instructions start after its earlier siblings' and, for a group, its PUSH; a
    group emits PUSH, its children, POP (nothing if it has no children and does not intersect), a primitive
    one instruction (PUSH, it, POP with modifiers), and the root group only its children (unless it has
    modifiers). Sizes are summed up the levels, starts handed down them, each level in a few array
    operations (``SceneBuffers.update`` re-encodes on every edit)."""
    n = len(tree.nodes)
    intersect = tree.op == OP_CODES["intersect"]
    emitted = ~tree.group | (tree.count > 0) | intersect  # emitted[g]: the group has PUSH and POP
    wrapped = tree.group | tree.modified  # emitted with a PUSH and a POP
    size = np.where(emitted, np.where(tree.group, 2, np.where(tree.modified, 3, 1)), 0)  # each subtree's
    for d in range(len(tree.levels) - 2, 0, -1):
        kids = tree.level(d)
        if kids.start == kids.stop:
            continue
        groups = tree.parents(d)
        size[groups] += np.add.reduceat(size[kids], tree.first[groups] - kids.start)
    start = np.zeros(n, np.int64)
    bare_root = bool(tree.group[0] and not tree.modified[0])
    if bare_root:
        emitted[0] = False
        start[0] = -1  # the root group's children start at 0
    for d in range(1, len(tree.levels) - 1):
        kids = tree.level(d)
        p = tree.parent[kids]
        before = np.cumsum(size[kids]) - size[kids]  # what earlier nodes of the level emit ...
        start[kids] = start[p] + 1 + before - before[tree.first[p] - kids.start]  # ... less the cousins'
    end = start + size
    count = max(int(size[0]) - 2, 0) if bare_root else int(size[0])  # an empty root group emits nothing

    idx = np.nonzero(emitted)[0]
    idx = idx[np.argsort(start[idx])]  # the items, in instruction order
    prims, groups = idx[~wrapped[idx]], idx[wrapped[idx]]
    inner = idx[~tree.group[idx] & tree.modified[idx]]  # primitives with modifiers: PUSH, it, POP
    owner = np.empty(count, np.int64)
    code = np.empty(count, np.int64)
    owner[start[prims]], code[start[prims]] = prims, tree.code[prims]
    owner[start[groups]], code[start[groups]] = groups, CODE_PUSH
    owner[end[groups] - 1], code[end[groups] - 1] = groups, CODE_POP
    owner[start[inner] + 1], code[start[inner] + 1] = inner, tree.code[inner]
    op, k, lo, hi = tree.op[owner], tree.k[owner], tree.lo[owner], tree.hi[owner]
    rows = start[inner] + 1
    op[rows], k[rows] = OP_CODES["union"], 0.0
    if len(inner):
        lo[rows] = [tree.inner[i][0] for i in inner.tolist()]
        hi[rows] = [tree.inner[i][1] for i in inner.tolist()]
    mods = idx[tree.modified[idx]]
    program = _fill(tree, owner, code, op, k, lo, hi, start[groups], end[groups], selected,
                    (start[mods], end[mods] - 1, mods))
    item_of = np.full(n, -1, np.int64)
    item_of[idx] = np.arange(len(idx))
    parent = tree.parent[idx]
    parent = np.where(parent < 0, -1, item_of[np.maximum(parent, 0)])
    program.items = Items(start[idx], end[idx], parent, wrapped[idx], tree.lo[idx], tree.hi[idx],
                          tree.op[idx], tree.k[idx], int((~tree.group[idx]).sum()), idx, tree.modified[idx])
    program.tree = tree
    return program


def _inside_points(tree: _Tree) -> np.ndarray:
    """(n, 3) world points inside each primitive (its spec's inside point); NaN for groups."""
    out = np.einsum("nij,nj->ni", tree.a, tree.inside) + tree.t
    out[tree.group | tree.modified] = np.nan  # (a primitive's inside point need not lie inside what modifiers make)
    return out


def _depth_below(tree: _Tree) -> list[int]:
    """How many PUSH levels each node's own instructions open (0 for a primitive)."""
    below = [int(m) for m in tree.modified]  # (a primitive with modifiers opens one)
    children = tree.children
    for g in sorted(children, key=lambda i: -tree.depth[i]):
        below[g] = 1 + max((below[c] for c in children[g]), default=0)
    return below


def _pack(tree: _Tree, records, extra_boxes, jumps, selected, hints, modified) -> Program:
    """The BVH encoding's records as a Program."""
    if not records:
        none = np.zeros(0, np.int64)
        return _fill(tree, none, none, none, none, np.zeros((0, 3)), np.zeros((0, 3)), none, none, selected)
    code, owner, op, k, box = (np.array(col) for col in zip(*records))
    all_lo = np.concatenate([tree.lo, np.array([b[0] for b in extra_boxes]).reshape(-1, 3)[::-1]])
    all_hi = np.concatenate([tree.hi, np.array([b[1] for b in extra_boxes]).reshape(-1, 3)[::-1]])
    # box -1 - j is extra box j: stored reversed after the tree's, it is row len(all) - 1 - j = box + len(all)
    row = np.where(box >= 0, box, box + len(all_lo))
    push, after = np.array(jumps, np.int64).reshape(-1, 2).T
    mods = tuple(np.array(modified, np.int64).reshape(-1, 3).T)
    program = _fill(tree, owner, code, op, k, all_lo[row], all_hi[row], push, after, selected, mods)
    data = program.data
    # a HINT's up to BVH_FANOUT points: xyz of its first seven vec4s, the eighth in their w
    for row, pts in hints.items():
        slots = np.full((BVH_FANOUT, 3), NOWHERE)
        slots[:len(pts)] = pts
        data[row, :CODE] = 0.0
        data[row, _HINT_XYZ] = slots[:7].ravel()
        data[row, [M0 + 3, M0 + 7, M0 + 11]] = slots[7]
    return program


_HINT_XYZ = [4 * j + c for j in range(7) for c in range(3)]  # xyz of the seven vec4s before the code


def _fill(tree: _Tree, owner, code, op, k, lo, hi, push, after, selected, modified=None) -> Program:
    """The instructions whose tree nodes are ``owner``, with codes ``code``, ops, k (world units) and boxes
    ``lo..hi``; the PUSH at row ``push[j]`` jumps to ``after[j]``, the index after its POP. ``modified``:
    (PUSH rows, POP rows, tree indices) of the nodes with modifiers, whose records it packs."""
    n = len(owner)
    data = np.zeros((n, INST_FLOATS), dtype=np.float32)
    ints = data.view(np.int32)
    nodes = list(map(tree.nodes.__getitem__, owner.tolist()))
    records = [np.zeros((1, 4), np.float32)]  # (row 0 unused: the buffer is never empty)
    if n:
        empty = (lo[:, 0] > hi[:, 0]) | (lo[:, 1] > hi[:, 1]) | (lo[:, 2] > hi[:, 2])
        if empty.any():
            lo, hi = np.where(empty[:, None], 0.0, lo), np.where(empty[:, None], 0.0, hi)
        data[:, BOX_C:BOX_C + 3] = (lo + hi) / 2
        data[empty, BOX_C:BOX_C + 3] = NOWHERE
        half = (hi - lo) / 2
        data[:, MISC + 1:MISC + 4] = np.where(half < F32_MAX, half, np.inf)  # an unbounded box: infinite
        data[:, COLOR_K + 3] = k
        ids = tree.ids[owner]
        flags = np.isin(ids, list(selected)).astype(np.int64) * FLAG_SELECTED if selected else np.zeros(n, np.int64)
        if len(push):
            flags[push] |= np.asarray(after) << JUMP_SHIFT
        mapped = code < CODE_PUSH  # rows that carry their node's world-to-local map
        if modified is not None and len(modified[0]):
            m_push, m_pop, m_node = (np.asarray(a, np.int64) for a in modified)
            at = 1
            index = np.empty(len(m_node), np.int64)
            for j, i in enumerate(m_node.tolist()):
                s_max = np.linalg.svd(tree.a[i], compute_uv=False)[0] if tree.general[i] else tree.s[i]
                rec = modifier_records.pack(tree.nodes[i].modifiers, tree.chains[i], tree.a[i], tree.t[i],
                                            s_max, bool(tree.general[i]))
                records.append(rec)
                index[j] = at
                at += len(rec)
            rows = np.concatenate([m_push, m_pop])
            flags[rows] |= FLAG_MODIFIED
            flags[m_pop] |= m_push << JUMP_SHIFT  # (while copies are left, the POP runs the PUSH again)
            ints[rows, P0] = np.concatenate([index, index])
            mapped[rows] = True
        ints[:, CODE], ints[:, CODE + 1], ints[:, CODE + 2], ints[:, CODE + 3] = code, op, ids, flags
        prim = code < CODE_PUSH
        pi = owner[mapped]
        # world-to-local of a uniformly scaled rotation: A^-1 = A^T / s^2; of anything else, the inverse
        inv = np.transpose(tree.a[pi], (0, 2, 1)) / (tree.s[pi] ** 2)[:, None, None]
        general = tree.general[pi]
        if general.any():
            inv[general] = np.linalg.inv(tree.a[pi[general]])
            rows = np.flatnonzero(prim & tree.general[owner])
            flags[rows] |= FLAG_BOXED
            ints[rows, CODE + 3] = flags[rows]
        b = -np.einsum("nij,nj->ni", inv, tree.t[pi])
        data[mapped, M0:M0 + 12] = np.concatenate([inv, b[:, :, None]], axis=2).reshape(-1, 12)
        data[mapped, MISC] = tree.s[pi]
        pi = owner[prim]
        data[prim, P0:P0 + 4] = tree.params[pi]
        data[prim, COLOR_K:COLOR_K + 3] = tree.color[pi]
    return Program(data, nodes, *_bounds(tree), modifiers=np.concatenate(records))


def _bounds(tree: _Tree) -> tuple[tuple[np.ndarray, np.ndarray] | None, bool]:
    """The scene's box for the view and the world grid, and whether its surface reaches to infinity (a plane
    in a union): then the box is the hull of the bounded node boxes (copper.sdf.bounds.finite_bounds)."""
    if tree.is_empty[0]:
        return None, False
    if not unbounded(tree.lo[0], tree.hi[0]):
        return (tree.lo[0].copy(), tree.hi[0].copy()), False
    keep = ~tree.is_empty & ~unbounded(tree.lo, tree.hi)
    if not keep.any():
        return None, True
    return (tree.lo[keep].min(axis=0), tree.hi[keep].max(axis=0)), True
