"""Flattens a scene tree into the instruction list that ``wgsl/scene.wgsl`` interprets.

Each primitive becomes one instruction carrying its world-to-local map (so the transforms of its groups
are folded into it), its sizes, colour, op and k in world units. A group becomes PUSH, its children, POP
(with the group's op and k). Every instruction carries the world box of what it folds in, and a PUSH the
index after its POP, so the interpreter can skip what cannot change the result.

Runs of hard unions (k = 0) are associative and commutative, so a long run is regrouped into a bounding
volume hierarchy of PUSH/POP pairs: the interpreter then visits O(log n) boxes per step instead of n, and
the field is the same (min is min in any order). Smooth unions, subtractions and intersections keep their
place in the fold. Hidden nodes are left out. Every edit of the scene rewrites this array; no shader
changes. The heavy parts (transforms, boxes) are vectorised so that re-encoding stays within a frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..scene import Group, Node, Primitive, Scene

INST_FLOATS = 32  # 128 bytes, the layout of struct Inst
PRIM_CODES = {"sphere": 1, "box": 2, "roundbox": 3, "cylinder": 4, "cone": 5, "torus": 6, "capsule": 7,
              "ellipsoid": 8}
CODE_PUSH, CODE_POP, CODE_HINT = 16, 17, 18
OP_CODES = {"union": 0, "subtract": 1, "intersect": 2}
FLAG_SELECTED = 1
JUMP_SHIFT = 8
NOWHERE = 1e9  # the box centre of what draws nothing: always skipped
STACK = 16  # the interpreter's stack (scene.wgsl); user nesting is at most copper.scene.MAX_DEPTH
BVH_MIN_RUN = 8  # shorter runs of hard unions stay flat
BVH_FANOUT = 8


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

    def __len__(self) -> int:
        return len(self.start)


@dataclass
class Program:
    """The encoded scene: ``data`` is (n, 32) float32 with the last 4 columns holding int32 bits."""

    data: np.ndarray
    nodes: list[Node] = field(default_factory=list)  # the node of each instruction (a group for PUSH/POP)
    bounds: tuple[np.ndarray, np.ndarray] | None = None  # the world box of the whole surface
    items: Items | None = None  # the nodes of a flat encoding (copper.gpu.grid lists them per cell)

    @property
    def count(self) -> int:
        return len(self.nodes)


def _params(node: Primitive) -> list[float]:
    k = node.kind
    if k == "sphere":
        p0 = [node.radius]
    elif k == "box":
        p0 = list(node.size)
    elif k == "roundbox":
        p0 = [*node.size, node.radius]
    elif k in ("cylinder", "capsule"):
        p0 = [node.radius, node.height]
    elif k == "cone":
        p0 = [node.height, node.radius]
    elif k == "torus":
        p0 = [node.major, node.minor]
    elif k == "ellipsoid":
        p0 = list(node.radii)
    else:
        raise KeyError(k)
    return p0 + [0.0] * (4 - len(p0))


def _quat_matrices(q: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) to (n, 3, 3) rotation matrices."""
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def _local_box(p: Primitive) -> tuple[float, float, float, float]:
    """Centre y and half extents of a primitive's box in its own frame: copper.sdf.primitives.local_bounds
    in plain floats (the tests hold the two together)."""
    k = p.kind
    if k == "sphere":
        r = p.radius
        return 0.0, r, r, r
    if k in ("box", "roundbox"):
        return (0.0, *p.size)
    if k == "ellipsoid":
        return (0.0, *p.radii)
    if k == "cylinder":
        return 0.0, p.radius, p.height, p.radius
    if k == "capsule":
        return 0.0, p.radius, p.height + p.radius, p.radius
    if k == "torus":
        o = p.major + p.minor
        return 0.0, o, p.minor, o
    if k == "cone":
        return -p.height / 2, p.radius, p.height / 2, p.radius
    raise KeyError(k)


def _local_boxes(prims: list[Primitive]) -> tuple[np.ndarray, np.ndarray]:
    """Centres and half extents (n, 3) of the primitives' boxes in their own frames."""
    rows = np.array([_local_box(p) for p in prims], dtype=np.float64).reshape(-1, 4)
    centre = np.zeros((len(prims), 3))
    centre[:, 1] = rows[:, 0]
    return centre, rows[:, 1:]


class _Tree:
    """The visible nodes in fold order with their parents and world transforms."""

    def __init__(self, root: Node):
        self.nodes: list[Node] = []
        self.parent: list[int] = []
        self.depth: list[int] = []
        self.children: dict[int, list[int]] = {}
        stack = [(root, -1, 0)]
        while stack:  # depth first, children in order
            node, parent, depth = stack.pop()
            i = len(self.nodes)
            self.nodes.append(node)
            self.parent.append(parent)
            self.depth.append(depth)
            if parent >= 0:
                self.children[parent].append(i)
            if isinstance(node, Group):
                self.children[i] = []
                for c in reversed([c for c in node.children if c.visible]):
                    stack.append((c, i, depth + 1))
        n = len(self.nodes)
        pos = np.array([nd.position for nd in self.nodes], dtype=np.float64).reshape(n, 3)
        rot = _quat_matrices(np.array([nd.rotation for nd in self.nodes], dtype=np.float64).reshape(n, 4))
        scale = np.array([nd.scale for nd in self.nodes], dtype=np.float64)
        # world map of each node's frame: world = A @ local + t, A = s R (composed down the tree)
        self.a = np.empty((n, 3, 3))
        self.t = np.empty((n, 3))
        self.s = np.empty(n)
        depth_arr = np.array(self.depth)
        parent_arr = np.array(self.parent)
        for d in range(int(depth_arr.max()) + 1 if n else 0):
            idx = np.nonzero(depth_arr == d)[0]
            local_a = rot[idx] * scale[idx, None, None]
            if d == 0:
                self.a[idx], self.t[idx], self.s[idx] = local_a, pos[idx], scale[idx]
            else:
                p = parent_arr[idx]
                self.a[idx] = self.a[p] @ local_a
                self.t[idx] = np.einsum("nij,nj->ni", self.a[p], pos[idx]) + self.t[p]
                self.s[idx] = self.s[p] * scale[idx]
        # the scale of each node's parent frame: k is in those units
        self.parent_s = np.where(parent_arr >= 0, self.s[np.maximum(parent_arr, 0)], 1.0) if n else np.zeros(0)
        self._boxes()

    def _boxes(self) -> None:
        """World boxes (lo, hi) of every node; empty boxes have lo > hi (see ``copper.sdf.bounds``)."""
        n = len(self.nodes)
        self.lo = np.full((n, 3), np.inf)
        self.hi = np.full((n, 3), -np.inf)
        prims = [i for i, nd in enumerate(self.nodes) if isinstance(nd, Primitive)]
        if prims:
            centre, half = _local_boxes([self.nodes[i] for i in prims])
            a = self.a[prims]
            c = np.einsum("nij,nj->ni", a, centre) + self.t[prims]
            e = np.einsum("nij,nj->ni", np.abs(a), half)
            self.lo[prims], self.hi[prims] = c - e, c + e
        # groups, deepest first, folding their children's boxes as the fold folds their fields (the rules of
        # copper.sdf.bounds: the hull of the unions grown by their largest k); plain floats, since most
        # groups are small and numpy's overhead would dominate
        lo, hi = self.lo.tolist(), self.hi.tolist()
        for g in sorted(self.children, key=lambda i: -self.depth[i]):
            lo[g], hi[g] = self._fold_boxes(self.children[g], lo, hi)
        self.lo, self.hi = np.array(lo).reshape(n, 3), np.array(hi).reshape(n, 3)
        self.is_empty = ~np.all(self.lo <= self.hi, axis=1)

    def _fold_boxes(self, kids: list[int], lo: list, hi: list) -> tuple[list, list]:
        alo, ahi, grow = None, None, 0.0  # None: the empty box
        for c in kids:
            node = self.nodes[c]
            clo, chi = lo[c], hi[c]
            full = clo[0] <= chi[0] and clo[1] <= chi[1] and clo[2] <= chi[2]
            if node.op == "union":
                if alo is None:
                    if full:
                        alo, ahi = list(clo), list(chi)
                elif full:
                    alo = [min(a, b) for a, b in zip(alo, clo)]
                    ahi = [max(a, b) for a, b in zip(ahi, chi)]
                    grow = max(grow, node.k * self.parent_s[c])
            elif node.op == "intersect" and not full:
                alo, ahi, grow = None, None, 0.0
        if alo is None:
            return [np.inf] * 3, [-np.inf] * 3
        return [a - grow for a in alo], [b + grow for b in ahi]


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
    depth_below = _depth_below(tree)
    # one record per instruction: (code, tree index, op, k in world units, box); a box is a tree index
    # (>= 0) or -1 - an index into extra_boxes (the regrouped unions)
    records: list[tuple[int, int, int, float, int]] = []
    extra_boxes: list[tuple[np.ndarray, np.ndarray]] = []
    jumps: list[tuple[int, int]] = []
    union = OP_CODES["union"]

    def node_instructions(i: int, depth: int) -> None:
        node = tree.nodes[i]
        k = node.k * tree.parent_s[i]
        op = OP_CODES[node.op]
        if isinstance(node, Primitive):
            if flat:
                spans.append((len(records), len(records) + 1, i))
            records.append((PRIM_CODES[node.kind], i, op, k, i))
            return
        kids = tree.children[i]
        if not kids and node.op != "intersect":  # the empty field changes only an intersect
            return
        push = len(records)
        records.append((CODE_PUSH, i, op, k, i))
        group_body(kids, depth + 1, i)
        records.append((CODE_POP, i, op, k, i))
        jumps.append((push, len(records)))
        if flat:
            spans.append((push, len(records), i))

    def group_body(kids: list[int], depth: int, g: int) -> None:
        run: list[int] = []
        for c in kids + [-1]:
            node = tree.nodes[c] if c >= 0 else None
            if node is not None and node.op == "union" and node.k == 0.0 and not tree.is_empty[c] and not flat:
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
    spans: list[tuple[int, int, int]] = []  # (start, end, tree index) of every node's instructions (flat)
    if isinstance(root, Group):
        group_body(tree.children[0], 0, 0)
    else:
        node_instructions(0, 0)
    program = _pack(tree, records, extra_boxes, jumps, selected, hints)
    if flat:
        program.items = _items(tree, spans)
    return program


def _items(tree: _Tree, spans: list[tuple[int, int, int]]) -> Items:
    spans.sort()
    start, end, idx = (np.array(col, dtype=np.int64) for col in zip(*spans)) if spans else (np.zeros(0, np.int64),) * 3
    item_of = np.full(len(tree.nodes), -1, np.int64)
    item_of[idx] = np.arange(len(idx))
    tree_parent = np.array(tree.parent, np.int64)[idx]
    parent = np.where(tree_parent < 0, -1, item_of[np.maximum(tree_parent, 0)])
    nodes = [tree.nodes[i] for i in idx]
    group = np.array([isinstance(nd, Group) for nd in nodes], bool)
    return Items(start, end, parent, group, tree.lo[idx], tree.hi[idx],
                 np.array([OP_CODES[nd.op] for nd in nodes], np.int64),
                 np.array([nd.k for nd in nodes], np.float64) * tree.parent_s[idx], int((~group).sum()))


def _inside_points(tree: _Tree) -> np.ndarray:
    """(n, 3) world points inside each primitive (its centre, the middle of a cone's axis, a point on a
    torus's ring); NaN for groups."""
    local = np.zeros((len(tree.nodes), 3))
    is_prim = np.zeros(len(tree.nodes), bool)
    for i, nd in enumerate(tree.nodes):
        if isinstance(nd, Primitive):
            is_prim[i] = True
            if nd.kind == "cone":
                local[i, 1] = -nd.height / 2
            elif nd.kind == "torus":
                local[i, 0] = nd.major
    out = np.einsum("nij,nj->ni", tree.a, local) + tree.t
    out[~is_prim] = np.nan
    return out


def _depth_below(tree: _Tree) -> list[int]:
    """How many PUSH levels each node's own instructions open (0 for a primitive)."""
    below = [0] * len(tree.nodes)
    for g in sorted(tree.children, key=lambda i: -tree.depth[i]):
        below[g] = 1 + max((below[c] for c in tree.children[g]), default=0)
    return below


def _pack(tree: _Tree, records, extra_boxes, jumps, selected, hints) -> Program:
    n = len(records)
    data = np.zeros((n, INST_FLOATS), dtype=np.float32)
    ints = data.view(np.int32)
    nodes = [tree.nodes[r[1]] for r in records]
    if n:
        code, owner, op, k, box = (np.array(col) for col in zip(*records))
        all_lo = np.concatenate([tree.lo, np.array([b[0] for b in extra_boxes]).reshape(-1, 3)[::-1]])
        all_hi = np.concatenate([tree.hi, np.array([b[1] for b in extra_boxes]).reshape(-1, 3)[::-1]])
        # box -1 - j is extra box j: stored reversed after the tree's, it is row len(all) - 1 - j = box + len(all)
        row = np.where(box >= 0, box, box + len(all_lo))
        lo, hi = all_lo[row], all_hi[row]
        empty = ~np.all(lo <= hi, axis=1)
        lo, hi = np.where(empty[:, None], 0.0, lo), np.where(empty[:, None], 0.0, hi)
        data[:, 16:19] = np.where(empty[:, None], NOWHERE, (lo + hi) / 2)
        data[:, 25:28] = (hi - lo) / 2
        data[:, 23] = k
        ids = np.array([nd.id for nd in nodes])
        flags = np.isin(ids, list(selected)).astype(np.int64) * FLAG_SELECTED if selected else np.zeros(n, np.int64)
        if jumps:
            push, after = np.array(jumps).T
            flags[push] |= after << JUMP_SHIFT
        ints[:, 28], ints[:, 29], ints[:, 30], ints[:, 31] = code, op, ids, flags
        prim = code < CODE_PUSH
        pi = owner[prim]
        # world-to-local of a uniformly scaled rotation: A^-1 = A^T / s^2
        inv = np.transpose(tree.a[pi], (0, 2, 1)) / (tree.s[pi] ** 2)[:, None, None]
        b = -np.einsum("nij,nj->ni", inv, tree.t[pi])
        data[prim, 0:12] = np.concatenate([inv, b[:, :, None]], axis=2).reshape(-1, 12)
        prim_nodes = [tree.nodes[i] for i in pi]
        data[prim, 12:16] = np.array([_params(nd) for nd in prim_nodes]).reshape(-1, 4)
        data[prim, 20:23] = np.array([nd.color for nd in prim_nodes]).reshape(-1, 3)
        data[prim, 24] = tree.s[pi]
        # a HINT's up to BVH_FANOUT points: xyz of its first seven vec4s, the eighth in their w
        for row, pts in hints.items():
            slots = np.full((BVH_FANOUT, 3), NOWHERE)
            slots[:len(pts)] = pts
            data[row, 0:28] = 0.0
            data[row, [0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, 16, 17, 18, 20, 21, 22, 24, 25, 26]] = slots[:7].ravel()
            data[row, [3, 7, 11]] = slots[7]
    bounds = None if tree.is_empty[0] else (tree.lo[0].copy(), tree.hi[0].copy())
    return Program(data, nodes, bounds)
