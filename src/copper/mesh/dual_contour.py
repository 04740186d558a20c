"""Dual contouring of sampled chunks: a vertex per sheet of surface in each cell, placed by a QEF.

Each cell crossed by the surface gets one vertex per sheet (``cell_table``), placed where the tangent
planes at its edge crossings meet (least squares, with small eigenvalues dropped so flat and smooth
regions fall back to the crossings' mean): on a crease or a corner the planes meet on it, so sharp
features stay sharp, while smooth ones stay smooth. Every crossed edge gives a quad joining the vertices
of the four cells around it. Vertices are named by a global key (cell index * 4 + sheet), so chunks that
compute the same cell weld by name and their seams cannot crack.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cell_table import SHEET
from .sampler import SIDE, Batch

SMOOTH = 0.05     # second differences below this many voxels: the grid's own gradient is good enough
FLAT = 0.999     # a cell's mean unit normal this long: its normals agree within about 2.5 degrees
EIGEN_CUT = 0.02  # QEF eigenvalues below this fraction of the largest are dropped (a plane or a crease, not a corner)
BISECTIONS = 5  # halvings of a crossed edge where the field bends (error below 1/64 voxel on a crease)
ON_SURFACE = 0.01  # voxels: an interpolated crossing the GPU finds this close to the surface is kept
MARGIN = 0.0    # voxels a vertex may lie outside its cell
_NC = SIDE - 1   # cells per chunk axis, counting the overlap


@dataclass
class Pieces:
    """What one batch contributes: vertices by global key, and quads of keys (outward by the right hand)."""

    keys: np.ndarray       # (V,) int64
    points: np.ndarray     # (V, 3) float64, world units
    quads: np.ndarray      # (Q, 4) int64 keys
    gpu_normals: int       # crossings whose normal needed the GPU


def _shift(a: np.ndarray, axis: int, lo: int, hi: int) -> np.ndarray:
    idx = [slice(None)] * 4
    idx[axis + 1] = slice(lo, a.shape[axis + 1] - hi if hi else None)
    return a[tuple(idx)]


def contour(batch: Batch, origin: np.ndarray, voxel: float, cells: tuple[int, int, int], distance,
            gradient) -> Pieces:
    """Vertices and quads of one batch of chunks; ``distance(points)`` and ``gradient(points) -> (d, g)``
    evaluate the field on the GPU."""
    d = batch.d
    exact = np.repeat(np.repeat(np.repeat(batch.exact, 4, 1), 4, 2), 4, 3)
    inside = d < 0
    nb = len(d)
    # the sign case of every cell (its 8 corners), for cells 0 .. SIDE - 2 of each chunk
    code = np.zeros((nb, _NC, _NC, _NC), np.uint8)
    for c in range(8):
        cx, cy, cz = c & 1, (c >> 1) & 1, (c >> 2) & 1
        code |= inside[:, cx:cx + _NC, cy:cy + _NC, cz:cz + _NC].astype(np.uint8) << c

    crossings = []  # per axis: (b, i, j, k) of the edge's lower end, t, outward sign
    for axis in range(3):
        a0 = _shift(inside, axis, 0, 1)
        a1 = _shift(inside, axis, 1, 0)
        b, i, j, k = np.nonzero(a0 != a1)
        lo = np.stack([i, j, k], axis=1)
        hi = lo.copy()
        hi[:, axis] += 1
        d0 = d[b, lo[:, 0], lo[:, 1], lo[:, 2]]
        d1 = d[b, hi[:, 0], hi[:, 1], hi[:, 2]]
        t = np.clip(d0 / (d0 - d1), 0.0, 1.0)
        crossings.append((b, lo, hi, t, inside[b, lo[:, 0], lo[:, 1], lo[:, 2]]))

    # crossing points and normals, all axes together so the GPU gets few, large dispatches
    b_all = np.concatenate([c[0] for c in crossings])
    lo_all = np.concatenate([c[1] for c in crossings])
    hi_all = np.concatenate([c[2] for c in crossings])
    t_all = np.concatenate([c[3] for c in crossings])
    dirs = np.concatenate([np.broadcast_to(np.eye(3)[a], (len(c[0]), 3)) for a, c in enumerate(crossings)])
    p = origin + voxel * (batch.bases[b_all] + lo_all + t_all[:, None] * dirs)
    g0, s0 = _grid_gradient(d, exact, b_all, lo_all, voxel)
    g1, s1 = _grid_gradient(d, exact, b_all, hi_all, voxel)
    g = g0 * (1 - t_all[:, None]) + g1 * t_all[:, None]
    rough = ~(s0 & s1)
    gpu = 0
    if rough.any():
        # Near a crease the field is not linear along the edge and the interpolated point can miss
        # the surface. The GPU gives the field there; where it is off the surface, bisect the edge.
        r = np.nonzero(rough)[0]
        dr, gr = gradient(p[r])
        gpu += 4 * len(r)
        off = np.abs(dr) > ON_SURFACE * voxel
        if off.any():
            o = r[off]
            start_pt = origin + voxel * (batch.bases[b_all[o]] + lo_all[o])
            t_o = _bisect(distance, start_pt, voxel * dirs[o], d[b_all[o], lo_all[o, 0], lo_all[o, 1], lo_all[o, 2]],
                          d[b_all[o], hi_all[o, 0], hi_all[o, 1], hi_all[o, 2]])
            p[o] = start_pt + voxel * t_o[:, None] * dirs[o]
            dr[off], gr[off] = gradient(p[o])
            gpu += len(o) * (BISECTIONS + 4)
        length = np.linalg.norm(gr, axis=1, keepdims=True)
        ok = length[:, 0] > 0.5
        p[r[ok]] -= dr[ok, None] * gr[ok] / length[ok] ** 2  # the last bit of the way onto the surface
        g[r] = gr
    n = np.linalg.norm(g, axis=1, keepdims=True)
    bad = n[:, 0] < 1e-12
    g = g / np.where(bad[:, None], 1.0, n)
    g[bad] = dirs[bad]
    splits = np.cumsum([len(c[0]) for c in crossings])[:-1]
    pts = np.split(p, splits)
    nrm = np.split(g, splits)

    # each crossing joins the QEF of the sheet it belongs to in each of the four cells around its edge
    ckey, cpt, cn = [], [], []
    for axis, (b, lo, _, _, _) in enumerate(crossings):
        oa, ob = [x for x in range(3) if x != axis]
        for u in (0, 1):
            for v in (0, 1):
                cell = lo.copy()
                cell[:, oa] -= u
                cell[:, ob] -= v
                ok = np.all((cell >= 0) & (cell < _NC), axis=1)
                cc = cell[ok]
                bb = b[ok]
                sheet = SHEET[code[bb, cc[:, 0], cc[:, 1], cc[:, 2]], 4 * axis + u + 2 * v].astype(np.int64)
                ckey.append(((((bb * _NC + cc[:, 0]) * _NC + cc[:, 1]) * _NC + cc[:, 2]) * 4) + sheet)
                cpt.append(pts[axis][ok])
                cn.append(nrm[axis][ok])
    ckey = np.concatenate(ckey)
    cpt = np.concatenate(cpt)
    cn = np.concatenate(cn)
    vkey, inv = np.unique(ckey, return_inverse=True)
    nv = len(vkey)
    count = np.bincount(inv, minlength=nv).astype(np.float64)
    mass = np.stack([np.bincount(inv, cpt[:, a], nv) for a in range(3)], 1) / count[:, None]
    # A^T A and A^T b of the planes n . x = n . p, taken about the mass point for conditioning
    rel = cpt - mass[inv]
    nb_ = np.einsum("ij,ij->i", cn, rel)
    ata = np.empty((nv, 3, 3))
    atb = np.empty((nv, 3))
    for r in range(3):
        atb[:, r] = np.bincount(inv, cn[:, r] * nb_, nv)
        for c in range(r, 3):
            ata[:, r, c] = ata[:, c, r] = np.bincount(inv, cn[:, r] * cn[:, c], nv)
    # Where the normals all but agree (a plane or a gentle curve) the QEF has rank one: move the mass
    # point along the mean normal. Only the rest (creases, corners) needs the eigen decomposition.
    mean_n = np.stack([np.bincount(inv, cn[:, a], nv) for a in range(3)], 1) / count[:, None]
    spread = np.linalg.norm(mean_n, axis=1)
    flat = spread > FLAT
    nhat = mean_n[flat] / spread[flat, None]
    x = mass.copy()
    x[flat] += nhat * (np.einsum("ij,ij->i", nhat, atb[flat]) / count[flat])[:, None]
    sharp = np.nonzero(~flat)[0]
    if len(sharp):
        w, q = np.linalg.eigh(ata[sharp])
        keep = w > EIGEN_CUT * w[:, -1:]
        winv = np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0)
        x[sharp] += np.einsum("nij,nj->ni", q, winv * np.einsum("nji,nj->ni", q, atb[sharp]))
    # the vertex stays in its cell
    sheet = vkey & 3
    flat = vkey >> 2
    cz = flat % _NC
    cy = (flat // _NC) % _NC
    cx = (flat // (_NC * _NC)) % _NC
    vb = flat // (_NC ** 3)
    cell = np.stack([cx, cy, cz], 1)
    cell_lo = origin + voxel * (batch.bases[vb] + cell)
    # A crease that passes just outside the cell puts the planes' meeting point just outside too; keep it
    # there (clamping would cut the crease), within a margin, so no vertex strays into a far cell.
    x = np.clip(x, cell_lo - MARGIN * voxel, cell_lo + (1 + MARGIN) * voxel)
    gcell = batch.bases[vb] + cell + 1  # global, shifted so the overlap before cell 0 stays positive
    ny, nz = cells[1] + 3, cells[2] + 3
    gkey = ((gcell[:, 0] * ny + gcell[:, 1]) * nz + gcell[:, 2]) * 4 + sheet

    # quads: the edges this chunk owns (lower end in 1 .. SIDE - 2 on every axis)
    lookup_local = vkey
    quads = []
    for axis, (b, lo, _, _, inside0) in enumerate(crossings):
        own = np.all((lo >= 1) & (lo <= SIDE - 2), axis=1)
        b, lo, inside0 = b[own], lo[own], inside0[own]
        oa, ob = [x_ for x_ in range(3) if x_ != axis]
        corners = []
        for u, v in ((1, 1), (0, 1), (0, 0), (1, 0)):  # counter-clockwise in the (oa, ob) plane
            cell = lo.copy()
            cell[:, oa] -= u
            cell[:, ob] -= v
            sheet = SHEET[code[b, cell[:, 0], cell[:, 1], cell[:, 2]], 4 * axis + u + 2 * v].astype(np.int64)
            corners.append(((((b * _NC + cell[:, 0]) * _NC + cell[:, 1]) * _NC + cell[:, 2]) * 4) + sheet)
        qk = np.stack(corners, 1)
        # the loop's normal is +axis for x and z, -axis for y (oa x ob); outward is +axis where the lower end is inside
        flip = inside0 != (axis != 1)
        qk[flip] = qk[flip][:, ::-1]
        quads.append(qk)
    qk = np.concatenate(quads)
    qg = gkey[np.searchsorted(lookup_local, qk)]
    return Pieces(gkey, x, qg, gpu)


def _bisect(distance, p0: np.ndarray, step: np.ndarray, d0: np.ndarray, d1: np.ndarray):
    """Root of the field on the segments p0 + t * step (t in [0, 1], d0 and d1 of opposite signs):
    ``BISECTIONS`` halvings, then linear interpolation in the last bracket."""
    a = np.zeros(len(p0))
    b = np.ones(len(p0))
    fa = d0.astype(np.float64)
    fb = d1.astype(np.float64)
    for _ in range(BISECTIONS):
        m = (a + b) / 2
        fm = distance(p0 + m[:, None] * step).astype(np.float64)
        left = (fm < 0) == (fa < 0)  # the root is in [m, b]
        a = np.where(left, m, a)
        fa = np.where(left, fm, fa)
        b = np.where(left, b, m)
        fb = np.where(left, fb, fm)
    return a + (b - a) * np.clip(fa / np.where(fa != fb, fa - fb, 1.0), 0.0, 1.0)


def _grid_gradient(d: np.ndarray, exact: np.ndarray, b: np.ndarray, p: np.ndarray, voxel: float):
    """Central-difference gradient at grid points, and whether the field is smooth enough there to trust it."""
    g = np.zeros((len(b), 3))
    smooth = np.ones(len(b), bool)
    interior = np.all((p >= 1) & (p <= SIDE - 2), axis=1)
    smooth &= interior
    q = np.clip(p, 1, SIDE - 2)
    c = d[b, q[:, 0], q[:, 1], q[:, 2]]
    for axis in range(3):
        e = np.zeros(3, int)
        e[axis] = 1
        fp = d[b, q[:, 0] + e[0], q[:, 1] + e[1], q[:, 2] + e[2]]
        fm = d[b, q[:, 0] - e[0], q[:, 1] - e[1], q[:, 2] - e[2]]
        g[:, axis] = (fp - fm) / (2 * voxel)
        smooth &= np.abs(fp + fm - 2 * c) <= SMOOTH * voxel
        smooth &= exact[b, q[:, 0] + e[0], q[:, 1] + e[1], q[:, 2] + e[2]]
        smooth &= exact[b, q[:, 0] - e[0], q[:, 1] - e[1], q[:, 2] - e[2]]
    return g, smooth
