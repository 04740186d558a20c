"""Conservative world-space bounding boxes of nodes.

``shape_bounds`` is the box of what a node itself draws (for a group, the result of its fold): smooth
unions can bulge past their operands, so they grow the box by k; subtractions and intersections never
reach past the running result (the smooth maximum lies above both operands), so they keep its box.
The boxes hold more than the surface: the computed field is nowhere below the distance to its node's box,
which is what lets the GPU interpreter skip a node exactly. (An intersection keeps the running box, not
the overlap of both, since max(d1, d2) can be well below the distance to the overlap.)
"""

from __future__ import annotations

import numpy as np

from ..scene import Group, Node, Primitive, Scene, transform
from .primitives import local_bounds

Box = tuple[np.ndarray, np.ndarray]  # (lo, hi); None stands for the empty box


def _transformed(box: Box | None, node: Node, parent: np.ndarray, offset: np.ndarray) -> Box | None:
    """``box`` in the node's frame, moved into the world by the node's transform after ``parent``."""
    if box is None:
        return None
    lo, hi = box
    m = parent @ (transform.matrix(node.rotation) * node.scale)
    t = parent @ np.asarray(node.position) + offset
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    c = m @ centre + t
    e = np.abs(m) @ half
    return c - e, c + e


def _grow(box: Box | None, k: float) -> Box | None:
    return None if box is None else (box[0] - k, box[1] + k)


def _fold(acc: Box | None, child: Box | None, op: str, k: float) -> Box | None:
    if op == "union":
        if acc is None:
            return child
        if child is None:
            return acc
        return _grow((np.minimum(acc[0], child[0]), np.maximum(acc[1], child[1])), k)
    if op == "intersect" and child is None:
        return None
    return acc  # subtract, intersect


def _walk(node: Node, parent: np.ndarray, offset: np.ndarray, out: dict[int, Box | None]) -> Box | None:
    if not node.visible:
        out[node.id] = None
        return None
    if isinstance(node, Primitive):
        box = _transformed(local_bounds(node.kind, node.sizes()), node, parent, offset)
    else:
        assert isinstance(node, Group)
        m = parent @ (transform.matrix(node.rotation) * node.scale)
        t = parent @ np.asarray(node.position) + offset
        box = None
        for child in node.children:
            # the child's k is in this group's units; scale it into the world's
            box = _fold(box, _walk(child, m, t, out), child.op, child.k * _scale(m))
    out[node.id] = box
    return box


def _scale(m: np.ndarray) -> float:
    return float(np.linalg.norm(m[:, 0]))


def all_shape_bounds(shape: Scene | Node) -> dict[int, Box | None]:
    """Every node's shape box, by id, in world units (None where it draws nothing)."""
    node = shape.root if isinstance(shape, Scene) else shape
    out: dict[int, Box | None] = {}
    _walk(node, np.eye(3), np.zeros(3), out)
    return out


def shape_bounds(shape: Scene | Node) -> Box | None:
    """The world box that holds the whole surface of ``shape`` (None if it draws nothing)."""
    node = shape.root if isinstance(shape, Scene) else shape
    return all_shape_bounds(node)[node.id]
