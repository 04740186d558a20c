"""Modifiers in numpy: the twin of ``gpu/wgsl/modifiers.wgsl``, their boxes, and the table of their codes.

A node's modifiers m_1 .. m_n (``node.modifiers``, m_1 innermost) make its field in its own frame from the
unmodified one f_0. The point goes through the domain modifiers outermost first, q_n = q, q_(i-1) =
T_i(q_i), the unmodified shape is evaluated at q_0, and the distance comes back out innermost first:
round d - r, shell |d| - t, twist and bend d / L_i(q_i) (their Lipschitz bound at q_i), a repetition
min(d, b_i(q_i)) (a lower bound of the distance to the copies it did not evaluate). A repetition evaluates
the copies near the point, so one point may take several passes; the GPU runs them as an odometer (the
innermost repetition counting fastest) and keeps the least, and this module does the same, pass for pass,
so a distance modifier after a repetition acts on each copy. Last, outside the node's modified box B_n
the value is raised to the distance to that box, which keeps the culling invariant (outside its box a
node's field is at least the distance to the box) whatever the bounds of twist and bend lose.

Repetition (after Quilez, "Domain repetition", iquilezles.org/articles/sdfrepetition): the nearest copy
alone is only right for a symmetric shape inside its cell. Here, along each axis of a grid, every copy
whose box, grown by a quarter spacing, holds the point's coordinate is evaluated, and the nearest always;
every other copy is at least a quarter spacing away along that axis, which (with the distance to the
grid's hull along the other axes) bounds it from below. So the value never exceeds the true distance,
and it never falls near zero where no surface is, which would stop rays there. Up to GRID_WINDOW copies
along an axis are evaluated: a copy's box may span about 2.5 spacings before copies are lost. Polar
repetition does the same with angular sectors (a quarter sector of margin); a shape that reaches (or
nearly reaches) the axis overlaps every copy there, so all copies are evaluated, up to POLAR_WINDOW.

Boxes: each modifier maps the box of what it is given to a box of what it makes, such that the distance
to the new box never exceeds the distance to the old one at the transformed point; twist, bend and polar
keep the distance from their axis, so theirs is the box of a cylinder about it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene.modifiers import MODIFIERS, Modifier

Box = tuple[np.ndarray, np.ndarray] | None  # (lo, hi) in the node's own frame; None: empty

AXIS = {"x": 0, "y": 1, "z": 2}
# the in-plane coordinates (u, v) of a turn about each axis, so that u -> v is a positive turn (right-handed)
PLANE = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}
GRID_WINDOW = 4  # copies along one axis of a grid evaluated at a point, at most
POLAR_WINDOW = 64  # copies around an axis evaluated at a point, at most
MARGIN = 0.25  # a copy is evaluated from this far (in spacings, or in sectors) outside its box
MARGIN_MIN = 0.125  # or from half the clearance between grid copies, where that is less but not below this
AXIS_CLEAR = 0.02  # a polar copy nearer its axis than this (in its box's radii, through the margin) reaches it


@dataclass(frozen=True)
class ModifierSpec:
    """What Copper needs to know of a modifier kind besides its class: its GPU code (1 .. 15)."""

    kind: str
    code: int


SPECS: dict[str, ModifierSpec] = {s.kind: s for s in (
    ModifierSpec("round", 1), ModifierSpec("shell", 2), ModifierSpec("elongate", 3), ModifierSpec("mirror", 4),
    ModifierSpec("repeat", 5), ModifierSpec("polar", 6), ModifierSpec("twist", 7), ModifierSpec("bend", 8),
)}
assert SPECS.keys() == MODIFIERS.keys()


# -- boxes ---------------------------------------------------------------------------------------------
def _radii(lo: np.ndarray, hi: np.ndarray, axis: str) -> tuple[float, float]:
    """The least and the greatest distance from ``axis`` of the box lo..hi (in the plane across it)."""
    u, v = PLANE[axis]
    near = [max(lo[i], -hi[i], 0.0) for i in (u, v)]
    far = [max(abs(lo[i]), abs(hi[i])) for i in (u, v)]
    return math.hypot(*near), math.hypot(*far)


def cylinder(box: Box, axis: str) -> Box:
    """The box of the cylinder about ``axis`` that holds ``box``: what turns about the axis keep."""
    if box is None:
        return None
    lo, hi = box
    r = _radii(lo, hi, axis)[1]
    a = AXIS[axis]
    out_lo, out_hi = np.full(3, -r), np.full(3, r)
    out_lo[a], out_hi[a] = lo[a], hi[a]
    return out_lo, out_hi


def box_after(m: Modifier, box: Box) -> Box:
    """The box of what ``m`` makes of a shape whose box is ``box`` (both in the node's own frame)."""
    if box is None:
        return None
    lo, hi = (np.array(b, np.float64) for b in box)
    kind = m.kind
    if kind == "round":
        return lo - m.radius, hi + m.radius
    if kind == "shell":
        return lo - m.thickness, hi + m.thickness
    if kind == "elongate":
        h = np.asarray(m.extent)
        return np.where(lo > 0, lo + h, lo - h), np.where(hi < 0, hi - h, hi + h)
    if kind == "mirror":
        for a in m.axes:
            i = AXIS[a]
            reach = max(hi[i], 0.0)
            lo[i], hi[i] = -reach, reach
        return lo, hi
    if kind == "repeat":
        span = (np.asarray(m.count) - 1) * np.asarray(m.spacing) / 2
        return lo - span, hi + span
    if kind == "polar":
        return cylinder((lo, hi), m.axis) if m.count > 1 else (lo, hi)
    if kind in ("twist", "bend"):
        return cylinder((lo, hi), m.axis)
    raise KeyError(kind)


def chain_boxes(modifiers, box: Box) -> list[Box]:
    """[B_0, B_1 .. B_n]: the box of the unmodified shape and after each modifier, innermost first."""
    out = [box]
    for m in modifiers:
        out.append(box_after(m, out[-1]))
    return out


def box_distance(q: np.ndarray, box: Box) -> np.ndarray:
    """Euclidean distance from points (N, 3) to ``box`` (0 inside)."""
    lo, hi = box
    return np.sqrt(np.sum(np.maximum(np.maximum(lo - q, q - hi), 0.0) ** 2, axis=-1))


# -- the domain maps -------------------------------------------------------------------------------------
def turn(q: np.ndarray, axis: str, angle) -> np.ndarray:
    """Points (N, 3) turned by ``angle`` (radians, a number or (N,)) about ``axis``."""
    u, v = PLANE[axis]
    c, s = np.cos(angle), np.sin(angle)
    out = q.copy()
    out[:, u] = q[:, u] * c - q[:, v] * s
    out[:, v] = q[:, u] * s + q[:, v] * c
    return out


def smooth_abs(x: np.ndarray, k: float) -> np.ndarray:
    """|x| blended within k / 2 of 0: the polynomial smooth maximum of x and -x (operators.fold's)."""
    if k <= 0:
        return np.abs(x)
    return np.where(np.abs(x) >= 0.5 * k, np.abs(x), x * x / k + 0.25 * k)


def shear_norm(c):
    """The largest stretch of the shear x + c y (|c| the shear): (c + sqrt(c^2 + 4)) / 2."""
    return 0.5 * (c + np.sqrt(c * c + 4.0))


def grid_margin(spacing: float, lo: float, hi: float) -> float:
    """How far outside its box (along one axis of a grid) a copy is evaluated: MARGIN spacings, or half
    the clearance between neighbouring copies' boxes where that is less but at least MARGIN_MIN spacings
    (so that copies that clear the margin are evaluated one at a time)."""
    e, clear = MARGIN * spacing, 0.5 * (spacing - (hi - lo))
    return min(e, clear) if clear >= MARGIN_MIN * spacing else e


def _grid_windows(m, box_in: Box, q: np.ndarray):
    """Per point and axis, the first copy evaluated and how many: (first (N, 3), count (N, 3)), and the bound
    of the copies left out (N,)."""
    count = np.asarray(m.count, np.int64)
    spacing = np.asarray(m.spacing, np.float64)
    lo, hi = box_in
    n = len(q)
    first, span = np.zeros((n, 3), np.int64), np.ones((n, 3), np.int64)
    out_gap = np.full((n, 3), np.inf)  # how far the nearest copy left out lies, along each axis
    half = (count - 1) / 2.0
    centre, width = (lo + hi) / 2, (hi - lo) / 2
    # along each axis, how far the nearest copy's box lies (the grid's hull where the axis has one copy)
    near = np.maximum(np.maximum(lo - half * spacing - q, q - hi - half * spacing), 0.0)
    for a in range(3):
        c, s = int(count[a]), float(spacing[a])
        if c == 1:
            continue
        x = q[:, a]
        e = grid_margin(s, lo[a], hi[a])
        nearest = np.clip(np.floor((x - centre[a]) / s + half[a] + 0.5), 0, c - 1)
        near[:, a] = np.maximum(np.abs(x - (nearest - half[a]) * s - centre[a]) - width[a], 0.0)
        j_lo = np.ceil((x - hi[a] - e) / s + half[a])
        j_hi = np.floor((x - lo[a] + e) / s + half[a])
        w0 = np.maximum(np.minimum(j_lo, nearest), 0)
        w1 = np.minimum(np.maximum(j_hi, nearest), c - 1)
        w0 = np.maximum(w0, np.minimum(nearest - 1, w1 - (GRID_WINDOW - 1)))
        w1 = np.minimum(w1, w0 + (GRID_WINDOW - 1))
        left = np.where(w0 >= 1, x - ((w0 - 1 - half[a]) * s + hi[a]), np.inf)
        right = np.where(w1 <= c - 2, ((w1 + 1 - half[a]) * s + lo[a]) - x, np.inf)
        out_gap[:, a] = np.maximum(np.minimum(left, right), 0.0)
        first[:, a], span[:, a] = w0.astype(np.int64), (w1 - w0 + 1).astype(np.int64)
    # a left-out copy differs along some axis a: out_gap there, and at least the nearest box's gap along the others
    h2 = near * near
    bound = np.full(n, np.inf)
    for a in range(3):
        others = h2.sum(axis=1) - h2[:, a]
        bound = np.minimum(bound, np.sqrt(out_gap[:, a] ** 2 + others))
    return first, span, bound


def _grid_point(m, q, first, span, offset):
    """The point in the frame of copy ``first + (offset decoded with z slowest)`` of the grid."""
    count = np.asarray(m.count, np.int64)
    spacing = np.asarray(m.spacing, np.float64)
    o0 = offset % span[:, 0]
    o1 = (offset // span[:, 0]) % span[:, 1]
    o2 = offset // (span[:, 0] * span[:, 1])
    j = first + np.stack([o0, o1, o2], axis=1)
    return q - (j - (count - 1) / 2.0) * spacing


def _polar_layout(m, box_in: Box):
    """(full, rmin, rmax, centre angle, lo and hi angle offsets) of a polar repetition's copy."""
    lo, hi = box_in
    u, v = PLANE[m.axis]
    rmin, rmax = _radii(lo, hi, m.axis)
    alpha = 2 * math.pi / m.count
    margin = MARGIN * alpha
    full = rmin <= 0.0 or rmin * math.sin(margin) / (1 + math.sin(margin)) < AXIS_CLEAR * rmax
    centre = math.atan2((lo[v] + hi[v]) / 2, (lo[u] + hi[u]) / 2)
    offs = [_wrap(math.atan2(cv, cu) - centre) for cu in (lo[u], hi[u]) for cv in (lo[v], hi[v])]
    return full, rmin, rmax, centre, min(offs), max(offs)


def _wrap(a):
    """Angles into [-pi, pi)."""
    return np.mod(np.asarray(a) + math.pi, 2 * math.pi) - math.pi


def _polar_windows(m, box_in: Box, q: np.ndarray):
    """Per point the first copy evaluated (an integer of any sign: copy j is turned by j sectors), how many,
    and the bound of those left out."""
    n = m.count
    alpha = 2 * math.pi / n
    full, rmin, rmax, centre, d_lo, d_hi = _polar_layout(m, box_in)
    u, v = PLANE[m.axis]
    a = AXIS[m.axis]
    rho = np.hypot(q[:, u], q[:, v])
    delta = _wrap(np.arctan2(q[:, v], q[:, u]) - centre)
    nearest = np.floor(delta / alpha + 0.5)
    if full:
        w0, w1 = nearest - (n // 2), nearest - (n // 2) + n - 1
    else:
        margin = MARGIN * alpha
        w0 = np.minimum(np.ceil((delta - d_hi - margin) / alpha), nearest)
        w1 = np.maximum(np.floor((delta - d_lo + margin) / alpha), nearest)
        w1 = np.minimum(w1, w0 + n - 1)
    w0 = np.maximum(w0, np.minimum(nearest - (POLAR_WINDOW // 2 - 1), w1 - (POLAR_WINDOW - 1)))
    w1 = np.minimum(w1, w0 + (POLAR_WINDOW - 1))
    span = (w1 - w0 + 1).astype(np.int64)
    if full:
        gap = np.zeros(len(q))
    else:
        gap = np.minimum(d_lo + (w1 + 1) * alpha - delta, delta - (d_hi + (w0 - 1) * alpha))
    gap = np.clip(gap, 0.0, math.pi / 2)
    inplane = np.maximum(np.maximum(rho * np.sin(gap), rmin - rho), np.maximum(rho - rmax, 0.0))
    lo, hi = box_in
    axial = np.maximum(np.maximum(lo[a] - q[:, a], q[:, a] - hi[a]), 0.0)
    bound = np.where(span >= n, np.inf, np.sqrt(inplane * inplane + axial * axial))
    return w0.astype(np.int64), span, bound


def forward(m: Modifier, box_in: Box, q: np.ndarray, offset: np.ndarray):
    """One modifier on the way in: (the point for the modifier below (N, 3), the value the way out needs
    (N,): the Lipschitz bound of a twist or bend, the bound of the left-out copies of a repetition, else
    nothing), copies to evaluate (N,) for a repetition (1 otherwise)). ``offset``: which of them."""
    n = len(q)
    one = np.ones(n, np.int64)
    kind = m.kind
    if kind in ("round", "shell"):
        return q, None, one
    if kind == "elongate":
        h = np.asarray(m.extent)
        return q - np.clip(q, -h, h), None, one
    if kind == "mirror":
        out = q.copy()
        for a in m.axes:
            out[:, AXIS[a]] = smooth_abs(q[:, AXIS[a]], m.k)
        return out, None, one
    if kind == "twist":
        k = 2 * math.pi * m.turns
        u, v = PLANE[m.axis]
        rho = np.hypot(q[:, u], q[:, v])
        reach = _radii(*box_in, m.axis)[1]
        lip = shear_norm(abs(k) * np.maximum(rho, reach))
        return turn(q, m.axis, -k * q[:, AXIS[m.axis]]), lip, one
    if kind == "bend":
        k = m.curvature
        u, v = PLANE[m.axis]
        rho = np.hypot(q[:, u], q[:, v])
        reach = _radii(*box_in, m.axis)[1]
        lip = 1.0 + abs(k) * np.maximum(rho, reach)
        return turn(q, m.axis, -k * q[:, AXIS[m.along]]), lip, one
    if kind == "repeat":
        first, span, bound = _grid_windows(m, box_in, q)
        total = span.prod(axis=1)
        return _grid_point(m, q, first, span, np.minimum(offset, total - 1)), bound, total
    if kind == "polar":
        if m.count == 1:
            return q, np.full(n, np.inf), one
        first, span, bound = _polar_windows(m, box_in, q)
        j = first + np.minimum(offset, span - 1)
        return turn(q, m.axis, -j * (2 * math.pi / m.count)), bound, span
    raise KeyError(kind)


def backward(m: Modifier, d: np.ndarray, value) -> np.ndarray:
    """One modifier on the way out: the distance below it (local units) to the distance it makes."""
    kind = m.kind
    if kind == "round":
        return d - m.radius
    if kind == "shell":
        return np.abs(d) - m.thickness
    if kind in ("twist", "bend"):
        return d / value
    if kind in ("repeat", "polar"):
        return np.minimum(d, value)
    return d


def evaluate(modifiers, boxes: list[Box], q: np.ndarray, shape):
    """(d, colour, id) of the modified shape at points ``q`` (N, 3) of the node's own frame, in its units.

    ``boxes``: ``chain_boxes(modifiers, B_0)``; ``shape(points)`` -> (d, colour, id) is the unmodified field
    in the same frame. Passes over the copies as the GPU's odometer does (innermost repetition fastest)."""
    n = len(q)
    d_acc = np.full(n, 1e10)
    c_acc = np.zeros((n, 3))
    i_acc = np.full(n, -1, np.int64)
    if boxes[0] is None or n == 0:
        return d_acc, c_acc, i_acc
    reps = [i for i, m in enumerate(modifiers) if m.REPEATS]
    offsets = np.zeros((n, len(reps)), np.int64)  # each point's copy counter per repetition
    live = np.arange(n)
    while len(live):
        pts = q[live]
        values, totals = [None] * len(modifiers), {}
        for i in range(len(modifiers) - 1, -1, -1):  # in, outermost first
            off = offsets[live, reps.index(i)] if i in reps else None
            pts, values[i], total = forward(modifiers[i], boxes[i], pts, off if off is not None else 0)
            if i in reps:
                totals[i] = total
        d, c, ids = shape(pts)
        for i, m in enumerate(modifiers):  # out, innermost first
            d = backward(m, d, values[i])
        take = d < d_acc[live]
        d_acc[live] = np.where(take, d, d_acc[live])
        c_acc[live] = np.where(take[:, None], c, c_acc[live])
        i_acc[live] = np.where(take, ids, i_acc[live])
        # the odometer: the innermost repetition counts fastest; a point is done when the outermost wraps
        carry = np.ones(len(live), bool)
        for r, i in enumerate(reps):
            o = offsets[live, r] + carry
            wraps = o >= totals[i]
            offsets[live, r] = np.where(wraps, 0, o)
            carry = carry & wraps
        live = live[~carry]
    outside = box_distance(q, boxes[-1])
    d_acc = np.where(outside > 0, np.maximum(d_acc, outside), d_acc)
    return d_acc, c_acc, i_acc
