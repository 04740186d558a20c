"""Distance functions of the primitives in their own frame, in numpy; twins of ``gpu/wgsl/primitives.wgsl``.

Each takes points ``p`` of shape (N, 3) and the node's sizes, and returns (N,) signed distances. All are
exact Euclidean distances except the ellipsoid's, which has no closed form (Inigo Quilez's bound).
"""

from __future__ import annotations

import numpy as np


def _length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(v * v, axis=-1))


def sphere(p, radius):
    return _length(p) - radius


def box(p, size):
    q = np.abs(p) - np.asarray(size)
    return _length(np.maximum(q, 0.0)) + np.minimum(np.max(q, axis=-1), 0.0)


def roundbox(p, size, radius):
    q = np.abs(p) - np.asarray(size) + radius
    return _length(np.maximum(q, 0.0)) + np.minimum(np.max(q, axis=-1), 0.0) - radius


def cylinder(p, radius, height):
    d = np.stack([np.hypot(p[:, 0], p[:, 2]) - radius, np.abs(p[:, 1]) - height], axis=-1)
    return np.minimum(np.max(d, axis=-1), 0.0) + _length(np.maximum(d, 0.0))


def cone(p, height, radius):
    """Apex at the origin, base disc of ``radius`` at y = -height."""
    q = np.array([radius, -height])
    w = np.stack([np.hypot(p[:, 0], p[:, 2]), p[:, 1]], axis=-1)
    a = w - q * np.clip((w @ q) / (q @ q), 0.0, 1.0)[:, None]
    b = w - q * np.stack([np.clip(w[:, 0] / q[0], 0.0, 1.0), np.ones(len(w))], axis=-1)
    d = np.minimum(np.sum(a * a, axis=-1), np.sum(b * b, axis=-1))
    s = np.maximum(-(w[:, 0] * q[1] - w[:, 1] * q[0]), -(w[:, 1] - q[1]))
    return np.sqrt(d) * np.sign(s)


def torus(p, major, minor):
    q = np.stack([np.hypot(p[:, 0], p[:, 2]) - major, p[:, 1]], axis=-1)
    return _length(q) - minor


def capsule(p, radius, height):
    q = p.copy()
    q[:, 1] -= np.clip(q[:, 1], -height, height)
    return _length(q) - radius


def ellipsoid(p, radii):
    r = np.asarray(radii)
    k0 = _length(p / r)
    k1 = _length(p / (r * r))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = k0 * (k0 - 1.0) / k1
    # outside the bounding box the bound can fall below the distance to the box, which is a bound too
    outside = _length(np.maximum(np.abs(p) - r, 0.0))
    d = np.where(outside > 0, np.maximum(d, outside), d)
    return np.where(k1 > 1e-12, d, -np.min(r))


# name -> (function, the node's size fields in argument order)
PRIMITIVES = {
    "sphere": (sphere, ("radius",)),
    "box": (box, ("size",)),
    "roundbox": (roundbox, ("size", "radius")),
    "cylinder": (cylinder, ("radius", "height")),
    "cone": (cone, ("height", "radius")),
    "torus": (torus, ("major", "minor")),
    "capsule": (capsule, ("radius", "height")),
    "ellipsoid": (ellipsoid, ("radii",)),
}


def local_bounds(kind: str, sizes: dict) -> tuple[np.ndarray, np.ndarray]:
    """The primitive's axis-aligned box in its own frame, as (lo, hi)."""
    if kind == "sphere":
        e = np.full(3, sizes["radius"])
    elif kind in ("box", "roundbox"):
        e = np.array(sizes["size"])
    elif kind == "ellipsoid":
        e = np.array(sizes["radii"])
    elif kind == "cylinder":
        e = np.array([sizes["radius"], sizes["height"], sizes["radius"]])
    elif kind == "capsule":
        r = sizes["radius"]
        e = np.array([r, sizes["height"] + r, r])
    elif kind == "torus":
        o = sizes["major"] + sizes["minor"]
        e = np.array([o, sizes["minor"], o])
    elif kind == "cone":
        r, h = sizes["radius"], sizes["height"]
        return np.array([-r, -h, -r]), np.array([r, 0.0, r])
    else:
        raise KeyError(kind)
    return -e, e
