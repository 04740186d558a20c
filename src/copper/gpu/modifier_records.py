"""The modifier records that ``wgsl/modifiers.wgsl`` reads: one per node with modifiers, in one buffer.

A record is MOD_HEADER vec4s, then MOD_WORDS vec4s a modifier (innermost first):

- header: (modifier count, flags (EMPTY: the unmodified shape draws nothing; GENERAL: the node's map is
  more than a scaled rotation; UNBOUNDED: its modified box reaches to infinity), the map's greatest
  stretch, 0); the centre and the half extents of the modified box B_n in the node's own frame (what the
  value is raised to outside it); the node's local-to-world map, three rows (xyz, and the offset in w);
- a modifier: ``a`` = (code, parameters), ``b`` = more parameters, ``c`` = the low corner of the box of what
  it is given (xyz) and a parameter, ``d`` = the high corner and, for a repetition, the bit offset of its
  copy counter in the GPU's odometer word (COUNTER_BITS a repetition, the innermost lowest).

What each code's parameters are is in ``pack``; everything derived from the boxes (a twist's radius, a
polar repetition's sectors) is computed here by the numpy twin's own functions, so both sides agree.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene.modifiers import MAX_MODIFIERS, MAX_NESTED, MAX_REPEATS
from ..sdf import modifiers as twin
from ..sdf.primitives import unbounded

MOD_HEADER = 6
MOD_WORDS = 4
EMPTY, GENERAL, UNBOUNDED = 1, 2, 4
BIG = 1e30  # what stands for an unbounded coordinate in a record (finite in float32)
COUNTER_BITS = 6  # a repetition evaluates at most 2**COUNTER_BITS copies at a point
assert twin.GRID_WINDOW ** 3 <= 1 << COUNTER_BITS and twin.POLAR_WINDOW <= 1 << COUNTER_BITS
assert MAX_REPEATS * COUNTER_BITS <= 32


def pack(modifiers, boxes, a: np.ndarray, t: np.ndarray, stretch: float, general: bool) -> np.ndarray:
    """The record (MOD_HEADER + MOD_WORDS n, 4) float32 of ``modifiers`` with the chain of boxes ``boxes``
    (``copper.sdf.modifiers.chain_boxes``: B_0 .. B_n in the node's own frame), of a node whose local-to-world
    map is ``a`` (3, 3) and ``t`` and whose greatest stretch is ``stretch`` (``general``: a is more than a
    scaled rotation)."""
    out = np.zeros((MOD_HEADER + MOD_WORDS * len(modifiers), 4), np.float64)
    out[0, 0], out[0, 2] = len(modifiers), stretch
    out[3:6, :3], out[3:6, 3] = a, t
    flags = GENERAL if general else 0
    if boxes[0] is None:
        out[0, 1] = flags | EMPTY
        return out.astype(np.float32)
    lo, hi = boxes[-1]
    if unbounded(lo, hi):
        flags |= UNBOUNDED
    else:
        out[1, :3], out[2, :3] = (lo + hi) / 2, (hi - lo) / 2
    out[0, 1] = flags
    rank = 0
    for i, m in enumerate(modifiers):
        a, b, c, d = out[MOD_HEADER + MOD_WORDS * i:MOD_HEADER + MOD_WORDS * (i + 1)]
        a[0] = twin.SPECS[m.kind].code
        box_lo, box_hi = boxes[i]
        c[:3], d[:3] = np.clip(box_lo, -BIG, BIG), np.clip(box_hi, -BIG, BIG)  # (a plane's: unbounded)
        kind = m.kind
        if kind == "round":
            a[1] = m.radius
        elif kind == "shell":
            a[1] = m.thickness
        elif kind == "elongate":
            a[1:4] = m.extent
        elif kind == "mirror":
            a[1] = sum(1 << twin.AXIS[x] for x in m.axes)
            a[2] = m.k
        elif kind == "repeat":
            a[1:4] = m.count
            b[:3] = m.spacing
        elif kind == "polar":
            full, rmin, rmax, centre, d_lo, d_hi = twin._polar_layout(m, boxes[i])
            a[1:4] = m.count, twin.AXIS[m.axis], float(full)
            b[:] = rmin, rmax, centre, d_lo
            c[3] = d_hi
        elif kind == "twist":
            a[1:4] = 2 * math.pi * m.turns, twin.AXIS[m.axis], twin._radii(box_lo, box_hi, m.axis)[1]
        elif kind == "bend":
            a[1:4] = m.curvature, twin.AXIS[m.axis], twin.AXIS[m.along]
            b[0] = twin._radii(box_lo, box_hi, m.axis)[1]
        if m.REPEATS:
            d[3] = COUNTER_BITS * rank
            rank += 1
    return out.astype(np.float32)


def kinds_mask(records: np.ndarray) -> int:
    """The modifier kinds that the records ``records`` (a program's buffer of them: row 0 unused, then one
    record after another) hold, as the bits ``1 << code`` (modifiers.wgsl's MOD_KINDS); 0 for none."""
    mask, at = 0, 1
    while at < len(records):
        n = int(records[at, 0])
        for code in records[at + MOD_HEADER:at + MOD_HEADER + MOD_WORDS * n:MOD_WORDS, 0].astype(int).tolist():
            mask |= 1 << code
        at += MOD_HEADER + MOD_WORDS * n
    return mask


def wgsl_definitions() -> dict[str, str]:
    """The modifier codes and limits as WGSL constants (``modifier_constants``)."""
    lines = [f"const MOD_{s.kind.upper()}: u32 = {s.code}u;" for s in twin.SPECS.values()]
    lines += [f"const MOD_HEADER: u32 = {MOD_HEADER}u;", f"const MOD_WORDS: u32 = {MOD_WORDS}u;",
              f"const MOD_EMPTY: u32 = {EMPTY}u;", f"const MOD_GENERAL: u32 = {GENERAL}u;",
              f"const MOD_UNBOUNDED: u32 = {UNBOUNDED}u;",
              f"const MAX_MODIFIERS: u32 = {MAX_MODIFIERS}u;", f"const MAX_NESTED: i32 = {MAX_NESTED};",
              f"const COUNTER_BITS: u32 = {COUNTER_BITS}u;", f"const GRID_WINDOW: f32 = {twin.GRID_WINDOW}.0;",
              f"const POLAR_WINDOW: f32 = {twin.POLAR_WINDOW}.0;", f"const MARGIN: f32 = {twin.MARGIN};",
              f"const MARGIN_MIN: f32 = {twin.MARGIN_MIN};"]
    return {"modifier_constants": "\n".join(lines)}
