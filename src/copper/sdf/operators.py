"""The fold operators with their colour and id blending; twins of ``gpu/wgsl/operators.wgsl``.

A field sample is (d, rgb, id). ``fold(a, b, op, k)`` combines the running result ``a`` with the next
node's ``b``. k = 0 is the hard operator; k > 0 is the polynomial smooth one of the original, whose blend
weight h also mixes the colours, and the id is that of the side with the larger weight. On a cut surface
the cutter's colour and id show (it is the cutter's surface), so a click on a hole selects what made it.
"""

from __future__ import annotations

import numpy as np

FAR = 1e10  # the empty field: where every fold starts


def empty(n: int):
    return np.full(n, FAR), np.zeros((n, 3)), np.full(n, -1, dtype=np.int64)


def fold(a, b, op: str, k: float):
    d1, c1, i1 = a
    d2, c2, i2 = b
    if op == "subtract":
        d2 = -d2
    if k <= 0.0:
        if op == "union":
            take_b = d2 < d1
            d = np.where(take_b, d2, d1)
        else:  # subtract, intersect: the larger wins
            take_b = d2 > d1
            d = np.where(take_b, d2, d1)
        w = take_b.astype(float)
    else:
        if op == "union":
            h = np.clip(0.5 + 0.5 * (d2 - d1) / k, 0.0, 1.0)  # weight of a
            d = d1 * h + d2 * (1.0 - h) - k * h * (1.0 - h)
        else:
            h = np.clip(0.5 - 0.5 * (d2 - d1) / k, 0.0, 1.0)
            d = d1 * h + d2 * (1.0 - h) + k * h * (1.0 - h)
        w = 1.0 - h  # weight of b
        take_b = w > 0.5
    c = c1 + (c2 - c1) * w[:, None]
    i = np.where(take_b, i2, i1)
    return d, c, i
