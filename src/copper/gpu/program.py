"""Flattens a scene tree into the instruction list that ``wgsl/scene.wgsl`` interprets.

Each primitive becomes one instruction carrying its world-to-local map (so transforms of groups are
folded into their primitives), its sizes, colour, op and k in world units. A group with children becomes
PUSH, its children, POP (with the group's op and k). Hidden nodes are left out. Every edit of the scene
rewrites this array; no shader changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..scene import Group, Node, Primitive, Scene, transform
from ..sdf.bounds import all_shape_bounds

INST_FLOATS = 32  # 128 bytes, the layout of struct Inst
PRIM_CODES = {"sphere": 1, "box": 2, "roundbox": 3, "cylinder": 4, "cone": 5, "torus": 6, "capsule": 7,
              "ellipsoid": 8}
CODE_PUSH, CODE_POP = 16, 17
OP_CODES = {"union": 0, "subtract": 1, "intersect": 2}
FLAG_SELECTED = 1
JUMP_SHIFT = 8
NOWHERE = 1e9  # the box centre of what draws nothing: always skipped


@dataclass
class Program:
    """The encoded scene: ``data`` is (n, 32) float32 with the last 4 columns holding int32 bits."""

    data: np.ndarray
    nodes: list[Node] = field(default_factory=list)  # the node of each instruction (a group for PUSH/POP)
    bounds: tuple[np.ndarray, np.ndarray] | None = None  # the world box of the whole surface

    @property
    def count(self) -> int:
        return len(self.nodes)

    def buffer_bytes(self) -> bytes:
        """At least one instruction's worth, since WebGPU buffers cannot be empty."""
        if self.count == 0:
            return bytes(INST_FLOATS * 4)
        return self.data.tobytes()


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


def _set_jump(row: np.ndarray, after_pop: int) -> None:
    ints = row.view(np.int32)
    ints[31] = (ints[31] & ((1 << JUMP_SHIFT) - 1)) | (after_pop << JUMP_SHIFT)


def encode(scene: Scene | Node, selected: set[int] | frozenset[int] = frozenset()) -> Program:
    """The instruction list of ``scene``; nodes whose id is in ``selected`` carry the selected flag."""
    root = scene.root if isinstance(scene, Scene) else scene
    boxes = all_shape_bounds(root)
    rows: list[np.ndarray] = []
    nodes: list[Node] = []

    def emit(node: Node, code: int, op: str, k_world: float, a: np.ndarray | None = None,
             b: np.ndarray | None = None, scale: float = 1.0) -> None:
        row = np.zeros(INST_FLOATS, dtype=np.float32)
        ints = row.view(np.int32)
        if a is not None:
            row[0:12] = np.concatenate([a, b[:, None]], axis=1).reshape(-1)
        if isinstance(node, Primitive) and code != CODE_POP:
            p0 = _params(node)
            row[12:16] = p0
            row[20:23] = node.color
        box = boxes.get(node.id)
        if box is None:
            row[16:19] = NOWHERE
        else:
            row[16:19] = (box[0] + box[1]) / 2
            row[25:28] = (box[1] - box[0]) / 2
        row[23] = k_world
        row[24] = scale
        ints[28:32] = (code, OP_CODES[op], node.id, FLAG_SELECTED if node.id in selected else 0)
        rows.append(row)
        nodes.append(node)

    def walk(node: Node, a: np.ndarray, b: np.ndarray, s: float, parent_scale: float, top: bool) -> None:
        # this node's world-to-local map: local = R^T (parent_local - t) / scale
        rt = transform.matrix(node.rotation).T / node.scale
        a = rt @ a
        b = rt @ (b - np.asarray(node.position))
        s = s * node.scale
        k_world = node.k * parent_scale
        if isinstance(node, Primitive):
            emit(node, PRIM_CODES[node.kind], node.op, k_world, a, b, s)
            return
        assert isinstance(node, Group)
        children = [c for c in node.children if c.visible]
        if not top:
            if not children:  # an empty group is the empty field: folding it changes only an intersect
                if node.op == "intersect":
                    push = len(rows)
                    emit(node, CODE_PUSH, node.op, k_world)
                    emit(node, CODE_POP, node.op, k_world)
                    _set_jump(rows[push], len(rows))
                return
            push = len(rows)
            emit(node, CODE_PUSH, node.op, k_world)
        for c in children:
            walk(c, a, b, s, s, False)
        if not top:
            emit(node, CODE_POP, node.op, k_world)
            _set_jump(rows[push], len(rows))

    if root.visible:
        walk(root, np.eye(3), np.zeros(3), 1.0, 1.0, True)
    data = np.stack(rows) if rows else np.zeros((0, INST_FLOATS), dtype=np.float32)
    return Program(data, nodes, boxes.get(root.id) if root.visible else None)
