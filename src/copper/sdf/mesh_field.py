"""Triangle meshes as signed distance grids, in numpy: reading a mesh file, computing its grid on the CPU,
and sampling a grid (the twin of ``sd_mesh`` in ``gpu/wgsl/mesh_grid.wgsl``).

The grid (``copper.scene.mesh_grid.MeshGrid``) is computed in three steps, each array operations:

- **distance near the surface**: every triangle visits the samples of its box grown by ``BAND`` cells and
  keeps, per sample, the least exact point-triangle distance (Inigo Quilez's closed form). Farther
  samples get a lower bound: a surface point lies within half a cell diagonal of a sample nearer than
  that, so the distance to the nearest such sample (scipy's Euclidean distance transform) less half a
  diagonal bounds the field from below, as sphere tracing needs;
- **sign by ray crossings**: along the grid's rows in x, y and z, each triangle's crossings are counted
  with their orientation (+1 entering, -1 leaving), with Edelsbrunner and Mücke's simulation of simplicity
  so a row through an edge or vertex crosses exactly one of the triangles there. A running sum from
  either end of a row is the winding number seen in that direction: six estimates per sample, each exact
  for a closed mesh, several shells adding up;
- **winding numbers where they disagree**: where a hole, a flipped or a duplicated face makes the six
  differ, the generalised winding number (Jacobson et al. 2013: the solid angles of all triangles over
  4 pi, Van Oosterom and Strackee's formula) decides; inside is |w| > 1/2.

Faces are first made consistent per connected piece (trimesh's ``fix_winding``) and exact duplicates
dropped, so flipped faces of an otherwise good mesh do not reach the winding numbers at all.
"""

from __future__ import annotations

import hashlib
import io
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy import ndimage

from ..scene import SceneError, mesh_grid
from ..scene.files import read_limited
from ..scene.mesh_grid import PAD, MeshGrid
from .primitives import PrimitiveSpec, register

BAND = 2.0  # cells around each triangle where distances are exact
EXTENSIONS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".glb": "glb", ".gltf": "gltf"}
MAX_MESH_BYTES = 2 << 30
PAIRS = 1 << 19  # (sample, triangle) pairs per array pass: about 100 MB of temporaries

# progress(fraction in [0, 1], what is being done) -> False to cancel; the mesher's convention
Progress = Callable[[float, str], "bool | None"]


class MeshCancelled(Exception):
    """Computing a grid was cancelled; nothing was kept."""


# -- reading ---------------------------------------------------------------------------------------------

def file_digest(data: bytes) -> str:
    return "sha256:" + hashlib.sha256(data).hexdigest()


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """(vertices (V, 3) float64, faces (F, 3) int64, content hash) of the mesh file at ``path``, or a
    SceneError naming the file and what is wrong with it."""
    path = Path(path)
    kind = EXTENSIONS.get(path.suffix.lower())
    if kind is None:
        raise SceneError(f"{path}: not a mesh file this reads (known: {', '.join(EXTENSIONS)})")
    data = read_limited(path, MAX_MESH_BYTES, "mesh file")
    vertices, faces = parse_mesh(data, kind, str(path))
    return vertices, faces, file_digest(data)


def parse_mesh(data: bytes, kind: str, source: str) -> tuple[np.ndarray, np.ndarray]:
    """The checked vertices and faces of mesh file bytes of type ``kind`` (an EXTENSIONS value)."""
    import trimesh

    if not data.strip():
        raise SceneError(f"{source}: the file is empty")
    try:
        loaded = trimesh.load(io.BytesIO(data), file_type=kind, force="mesh", process=False)
    except Exception as e:  # trimesh's readers raise anything from KeyError to struct.error on bad bytes
        raise SceneError(f"{source}: not a readable {kind.upper()} mesh ({type(e).__name__}: {e})"[:300]) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise SceneError(f"{source}: holds no triangle mesh (read as {type(loaded).__name__})")
    vertices = np.asarray(loaded.vertices, np.float64)
    faces = np.asarray(loaded.faces, np.int64).reshape(-1, 3)
    if len(faces) == 0 or len(vertices) == 0:
        raise SceneError(f"{source}: the mesh has no triangles")
    if not np.all(np.isfinite(vertices)):
        bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
        raise SceneError(f"{source}: {bad} vertices have NaN or infinite coordinates")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise SceneError(f"{source}: a face names a vertex the file does not hold")
    extent = np.ptp(vertices[faces].reshape(-1, 3), axis=0)
    if not extent.max() > 0:
        raise SceneError(f"{source}: all the mesh's vertices lie at one point")
    if np.abs(vertices).max() > 1e12:
        raise SceneError(f"{source}: coordinates beyond 1e12 (float32 on the GPU)")
    return vertices, faces


def clean(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices merged (equal coordinates), faces with a repeated corner or no area dropped, and duplicate
    faces (the same corners in any order), windings made consistent per connected piece, unused vertices
    dropped; vertices and faces keep their order (the first of equal ones). Array operations throughout,
    sorts of one int64 key an element where they can (trimesh's equivalents take seconds a million faces)."""
    v = np.ascontiguousarray(vertices, np.float64) + 0.0  # -0.0 as 0.0, so equal points merge
    v, f = _compact(v, _first_equal(v)[faces])  # every corner named by the first vertex at its point
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    p = np.take(v, a, axis=0)
    e, g = np.take(v, b, axis=0) - p, np.take(v, c, axis=0) - p
    area = np.zeros(len(f), bool)  # any component of e x g non-zero (x * y - z * w == 0 just where x * y == z * w)
    for i, j in ((1, 2), (2, 0), (0, 1)):
        area |= e[:, i] * g[:, j] != e[:, j] * g[:, i]
    f = f[(a != b) & (b != c) & (c != a) & area]
    f = _consistent(f[_first_of_each(f)])
    v, f = _compact(v, f)
    return v, f.astype(np.int64)


def _compact(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vertices that faces ``f`` use, in their order, and ``f`` naming them."""
    used = np.zeros(len(v), bool)
    used[f] = True
    return v[used], (np.cumsum(used) - 1)[f]


def _first_equal(v: np.ndarray) -> np.ndarray:
    """For each row of ``v`` (N, 3) float64, the index of the first row with the same bits: by sorting a
    64-bit hash of the bits, checked (exact: rows of equal hash must be equal, else a sort of all 3)."""
    bits = v.view(np.int64)
    h = bits[:, 0] * np.int64(-7046029254386353131)  # multiply-xor mixing, wrapping in int64
    h ^= bits[:, 1] * np.int64(-4658895280553007687)
    h ^= bits[:, 2] * np.int64(0x27D4EB2F165667C5)
    order = np.argsort(h)
    hs, bs = h[order], np.take(bits, order, axis=0)  # take: 3x faster than indexing rows
    same = hs[1:] == hs[:-1]
    if not np.array_equal(same, _rows_equal(bs)):  # a collision: two points, one hash
        order = np.lexsort(bits.T[::-1])
        same = _rows_equal(np.take(bits, order, axis=0))
    starts = np.flatnonzero(np.concatenate([[True], ~same]))
    group = np.cumsum(np.concatenate([[0], ~same]))
    first = np.empty(len(v), np.int64)
    first[order] = np.minimum.reduceat(order, starts)[group]
    return first


def _rows_equal(x: np.ndarray) -> np.ndarray:
    """Whether each row of ``x`` (N, 3) equals the one before it ((N - 1,) bool)."""
    return (x[1:, 0] == x[:-1, 0]) & (x[1:, 1] == x[:-1, 1]) & (x[1:, 2] == x[:-1, 2])


def _first_of_each(f: np.ndarray) -> np.ndarray:
    """Whether each face of ``f`` is the first with its set of corners (a mask, in order)."""
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
    mid = a + b + c - lo - hi
    nv = int(hi.max(initial=0)) + 1
    keep = np.ones(len(f), bool)
    if nv < 2_000_000:  # one int64 key a face: no duplicates is one sort and a comparison
        key = (lo * nv + mid) * nv + hi
        ordered = np.sort(key)
        if not np.any(ordered[1:] == ordered[:-1]):
            return keep
        order = np.argsort(key, kind="stable")
        dup = key[order][1:] == key[order][:-1]
    else:
        order = np.lexsort((hi, mid, lo))
        dup = _rows_equal(np.take(np.stack([lo, mid, hi], axis=1), order, axis=0))
    keep[order[1:][dup]] = False  # a stable order: the first of a run comes first
    return keep


def _consistent(f: np.ndarray) -> np.ndarray:
    """Faces ``f`` with windings made consistent per connected piece (across edges of exactly two faces,
    which must run opposite ways): each face flipped by the parity of the disagreeing edges on its path
    to its piece's first face, over a breadth-first tree, the parities by pointer jumping."""
    n = len(f)
    if n == 0:
        return f
    u, w = f.ravel(), np.roll(f, -1, axis=1).ravel()  # edge u -> w of face i // 3
    nv = int(f.max()) + 1
    directed = np.sort(u.astype(np.int64) * nv + w)
    if not np.any(directed[1:] == directed[:-1]):  # no edge twice the same way: all shared ones opposite
        return f
    from scipy.sparse import coo_matrix, csgraph

    key = np.minimum(u, w).astype(np.int64) * nv + np.maximum(u, w)
    order = np.argsort(key)
    k = key[order]
    pair = np.flatnonzero(k[1:] == k[:-1])
    single = np.ones(len(pair), bool)  # exactly two faces share the edge
    single &= (pair + 2 >= len(k)) | (k[np.minimum(pair + 2, len(k) - 1)] != k[pair])
    single &= (pair == 0) | (k[np.maximum(pair - 1, 0)] != k[pair])
    a, b = order[pair[single]], order[pair[single] + 1]
    same = (u[a] < w[a]) == (u[b] < w[b])  # both run the same way: one of the two faces is flipped
    if not same.any():
        return f
    fa, fb = a // 3, b // 3
    graph = coo_matrix((np.ones(len(fa)), (fa, fb)), shape=(n, n)).tocsr()
    _, label = csgraph.connected_components(graph, directed=False)
    _, roots = np.unique(label, return_index=True)
    # one breadth-first search from a virtual node joined to each piece's first face
    star = coo_matrix((np.ones(len(fa) + len(roots)), (np.concatenate([fa, np.full(len(roots), n)]),
                                                      np.concatenate([fb, roots]))), shape=(n + 1, n + 1))
    _, pred = csgraph.breadth_first_order(star.tocsr(), n, directed=False, return_predecessors=True)
    pred = pred[:n]
    pred[roots] = roots
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    edges = lo.astype(np.int64) * n + hi
    at = np.argsort(edges)
    child = np.arange(n)
    q = np.minimum(child, pred).astype(np.int64) * n + np.maximum(child, pred)
    hit = at[np.clip(np.searchsorted(edges[at], q), 0, len(at) - 1)]
    parity = np.where((edges[hit] == q) & (child != pred), same[hit], False)
    anc = pred.copy()
    while np.any(anc != anc[anc]):
        parity = parity ^ parity[anc]
        anc = anc[anc]
    parity = parity ^ parity[anc]
    out = f.copy()
    out[parity] = out[parity][:, ::-1]
    return out


# -- the grid --------------------------------------------------------------------------------------------

def grid_frame(vertices: np.ndarray, resolution: int) -> tuple[np.ndarray, float, tuple[int, int, int], np.ndarray]:
    """(box centre (world), cell edge, samples per axis, low corner in the centred frame) of the grid of a
    mesh: ``resolution`` cells along the box's longest side and PAD more on every side."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre = (lo + hi) / 2
    cell = float((hi - lo).max()) / resolution
    dims = tuple(int(n) for n in np.ceil((hi - lo) / cell - 1e-9).astype(int) + 1 + 2 * PAD)
    origin = -(np.array(dims) - 1) * cell / 2
    return centre, cell, dims, origin


def build_grid(vertices: np.ndarray, faces: np.ndarray, resolution: int, progress: Progress | None = None,
               cancel=None) -> tuple[MeshGrid, np.ndarray]:
    """(the signed distance grid, the box centre it is centred on) of a mesh, on the CPU.

    ``progress(fraction, stage)`` returning False, or ``cancel.is_set()``, stops it with MeshCancelled."""
    report = reporter(progress, cancel)
    report(0.0, "cleaning")
    vertices, faces = clean(vertices, faces)
    if not len(faces):
        raise SceneError("the mesh has no triangles of non-zero area")
    report(0.0, "distance")  # the clean-up is a stage of its own in the benchmark's times
    centre, cell, dims, origin = grid_frame(vertices, resolution)
    v = vertices - centre
    tri = v[faces]  # (F, 3, 3)
    d2 = band_distances(tri, origin, cell, dims, lambda f: report(0.6 * f, "distance"))
    distance = far_bound(d2, cell, dims)
    report(0.6, "sign")
    total, agree = ray_windings(tri, origin, cell, dims, lambda f: report(0.6 + 0.2 * f, "sign"))
    inside = total != 0  # where all six agree, each is the winding number
    if not agree.all():
        settle(inside, ~agree, distance, tri, origin, cell, lambda f: report(0.8 + 0.2 * f, "winding"))
    report(1.0, "done")
    values = np.where(inside, -distance, distance).astype(np.float32)
    return MeshGrid(tuple(float(o) for o in origin), cell, values), centre


def reporter(progress: Progress | None, cancel) -> Callable[[float, str], None]:
    """report(fraction, stage): calls ``progress``; raises MeshCancelled once it returns False or
    ``cancel.is_set()``."""
    def report(fraction: float, stage: str) -> None:
        if (cancel is not None and cancel.is_set()) or (progress is not None and progress(fraction, stage) is False):
            raise MeshCancelled("mesh import cancelled")

    return report


def settle(inside: np.ndarray, doubt: np.ndarray, distance: np.ndarray, tri, origin, cell, report,
           winding=None) -> None:
    """Set ``inside`` where ``doubt`` by winding numbers: at each doubtful sample within 2 cells of the
    surface, and beyond that at the samples of every other row, plane and column near doubtful ones,
    each doubtful sample taking its nearest: it lies within a cell diagonal, which is nearer than the
    surface, so on the same side. A quarter to an eighth of the work, where holes leave much in doubt.
    ``winding(tri, points, report)``: winding_numbers, or the GPU's."""
    near = doubt & (distance <= 2 * cell)
    far = doubt & ~near
    lattice = np.zeros(inside.shape, bool)
    lattice[::2, ::2, ::2] = True
    probe = near | (lattice & ndimage.binary_dilation(far, np.ones((3, 3, 3), bool)))
    at = np.flatnonzero(probe)
    pts = origin + cell * np.stack(np.unravel_index(at, inside.shape), axis=1)
    w = np.zeros(inside.shape)
    w.reshape(-1)[at] = (winding or winding_numbers)(tri, pts, report)
    if far.any():
        nearest = ndimage.distance_transform_edt(~(probe & lattice), return_distances=False, return_indices=True)
        w[far] = w[tuple(ix[far] for ix in nearest)]
    inside[doubt] = np.abs(w[doubt]) > 0.5


def _pairs(lo: np.ndarray, span: np.ndarray, budget: int):
    """Chunks of (item, cell offset) pairs of boxes ``lo`` with ``span`` cells an axis (D columns): each
    chunk is (item index (P,), offsets (P, D)) with at most about ``budget`` pairs."""
    counts = np.prod(span, axis=1)
    ends = np.cumsum(counts)
    start = 0
    while start < len(lo):
        stop = max(int(np.searchsorted(ends, (ends[start - 1] if start else 0) + budget, "right")), start + 1)
        c = counts[start:stop]
        item = np.repeat(np.arange(start, stop), c)
        k = np.arange(int(c.sum())) - np.repeat(np.cumsum(c) - c, c)
        off = np.empty((len(k), span.shape[1]), np.int64)
        for axis in range(span.shape[1] - 1, -1, -1):
            s = span[item, axis]
            off[:, axis] = k % s
            k = k // s
        yield item, lo[item] + off
        start = stop


def band_distances(tri: np.ndarray, origin: np.ndarray, cell: float, dims, report) -> np.ndarray:
    """Squared exact distances (float64, flat over the grid) at samples within BAND cells of a triangle's
    box; inf elsewhere."""
    n = np.array(dims)
    lo = np.clip(np.floor((tri.min(axis=1) - origin) / cell - BAND), 0, n - 1).astype(np.int64)
    hi = np.clip(np.ceil((tri.max(axis=1) - origin) / cell + BAND), 0, n - 1).astype(np.int64)
    best = np.full(int(np.prod(n)), np.inf)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ba, cb, ac = b - a, c - b, a - c
    nor = np.cross(ba, ac)
    per = dict(ba=ba, cb=cb, ac=ac, nor=nor, sba=np.cross(ba, nor), scb=np.cross(cb, nor), sac=np.cross(ac, nor),
               iba=1 / np.maximum(_dot(ba, ba), 1e-300), icb=1 / np.maximum(_dot(cb, cb), 1e-300),
               iac=1 / np.maximum(_dot(ac, ac), 1e-300), inor=1 / np.maximum(_dot(nor, nor), 1e-300))
    done, total = 0, len(tri)
    for t, idx in _pairs(lo, hi - lo + 1, PAIRS):
        p = origin + cell * idx
        d2 = point_triangle_d2(p, a[t], b[t], c[t], {k: x[t] for k, x in per.items()})
        np.minimum.at(best, (idx[:, 0] * n[1] + idx[:, 1]) * n[2] + idx[:, 2], d2)
        done = t[-1] + 1
        report(done / total)
    return best


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def point_triangle_d2(p, a, b, c, k) -> np.ndarray:
    """Squared distances of points ``p`` (N, 3) to triangles (a, b, c) (N, 3 each), with ``k`` the
    triangles' edge terms (see band_distances); Inigo Quilez's udTriangle."""
    pa, pb, pc = p - a, p - b, p - c
    outside = (np.sign(_dot(k["sba"], pa)) + np.sign(_dot(k["scb"], pb)) + np.sign(_dot(k["sac"], pc))) < 2
    e1 = k["ba"] * np.clip(_dot(k["ba"], pa) * k["iba"], 0, 1)[:, None] - pa
    e2 = k["cb"] * np.clip(_dot(k["cb"], pb) * k["icb"], 0, 1)[:, None] - pb
    e3 = k["ac"] * np.clip(_dot(k["ac"], pc) * k["iac"], 0, 1)[:, None] - pc
    edge = np.minimum(np.minimum(_dot(e1, e1), _dot(e2, e2)), _dot(e3, e3))
    face = _dot(k["nor"], pa) ** 2 * k["inor"]
    return np.where(outside, edge, face)


def far_bound(d2: np.ndarray, cell: float, dims) -> np.ndarray:
    """Distances (dims) from the band's squared distances (flat): exact in the band; beyond it, the
    distance to the nearest sample within half a cell diagonal of the surface less that half diagonal (a
    lower bound: the surface's nearest point has such a sample that near), and at least BAND cells."""
    d = np.sqrt(d2).reshape(dims)
    half_diagonal = math.sqrt(3) / 2
    core = d <= half_diagonal * cell * (1 + 1e-9)
    far = ~np.isfinite(d) | (d > BAND * cell)
    if far.any():
        edt = ndimage.distance_transform_edt(~core)
        d = np.where(far, np.maximum(BAND, edt - half_diagonal) * cell, d)
    return d


def ray_windings(tri: np.ndarray, origin: np.ndarray, cell: float, dims, report) -> tuple[np.ndarray, np.ndarray]:
    """(sum of the six ray winding numbers (dims) int32, whether all six agree (dims) bool) at the grid's
    samples: from each end of the rows along x, y and z, the crossings counted with their orientation."""
    n = np.array(dims)
    total = np.zeros(dims, np.int32)
    first = None
    agree = np.ones(dims, bool)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        inc = _crossings(tri, origin, cell, n, a, b, c)  # (n[a] + 1, n[b], n[c])
        before = np.cumsum(inc[:-1], axis=0, dtype=np.int32)
        after = before - inc.sum(axis=0, dtype=np.int32)[None]
        back = np.argsort([a, b, c])
        for est in (before, after):
            est = np.transpose(est, back)
            if first is None:
                first = est.copy()
            else:
                agree &= est == first
            total += est
        report((a + 1) / 3)
    return total, agree


def _crossings(tri, origin, cell, n, a, b, c) -> np.ndarray:
    """Along rows in axis ``a`` (one per sample of the (b, c) plane): +1 where a row enters a triangle
    (its normal's a component negative), -1 where it leaves, at the first sample past the crossing."""
    inc = np.zeros((n[a] + 1, n[b], n[c]), np.int32)
    pb, pc, pa = tri[:, :, b], tri[:, :, c], tri[:, :, a]
    area = (pb[:, 1] - pb[:, 0]) * (pc[:, 2] - pc[:, 0]) - (pc[:, 1] - pc[:, 0]) * (pb[:, 2] - pb[:, 0])
    keep = np.flatnonzero(area != 0)
    lo_b = np.ceil((pb[keep].min(axis=1) - origin[b]) / cell).astype(np.int64)
    hi_b = np.floor((pb[keep].max(axis=1) - origin[b]) / cell).astype(np.int64)
    lo_c = np.ceil((pc[keep].min(axis=1) - origin[c]) / cell).astype(np.int64)
    hi_c = np.floor((pc[keep].max(axis=1) - origin[c]) / cell).astype(np.int64)
    lo_b, lo_c = np.maximum(lo_b, 0), np.maximum(lo_c, 0)
    hi_b, hi_c = np.minimum(hi_b, n[b] - 1), np.minimum(hi_c, n[c] - 1)
    span = np.stack([hi_b - lo_b + 1, hi_c - lo_c + 1], axis=1)
    ok = (span > 0).all(axis=1)
    keep, span = keep[ok], span[ok]
    lo = np.stack([lo_b[ok], lo_c[ok]], axis=1)
    for t, rc in _pairs(lo, span, PAIRS):
        f = keep[t]
        qb, qc = origin[b] + cell * rc[:, 0], origin[c] + cell * rc[:, 1]
        e = [_edge(pb[f, i], pc[f, i], pb[f, j], pc[f, j], qb, qc) for i, j in ((1, 2), (2, 0), (0, 1))]
        signs = [np.where(raw != 0, np.sign(raw), tie) for raw, tie in e]
        hit = ((signs[0] > 0) & (signs[1] > 0) & (signs[2] > 0)) | ((signs[0] < 0) & (signs[1] < 0) & (signs[2] < 0))
        if not hit.any():
            continue
        f, rc = f[hit], rc[hit]
        w = np.stack([raw[hit] for raw, _ in e], axis=1) / area[f, None]
        t_a = np.sum(w * pa[f], axis=1)
        j = np.clip(np.floor((t_a - origin[a]) / cell).astype(np.int64) + 1, 0, n[a])
        np.add.at(inc, (j, rc[:, 0], rc[:, 1]), -np.sign(area[f]).astype(np.int32))
    return inc


def _edge(ub, uc, vb, vc, qb, qc):
    """(the edge function of edge u -> v at q, its sign under the perturbation q + (eps, eps^2)), both
    computed from the edge's endpoints in a fixed order, so the two triangles sharing an edge get the
    same numbers with opposite signs, and a row through the edge crosses exactly one of them."""
    swap = (ub > vb) | ((ub == vb) & (uc > vc))
    sb, sc = np.where(swap, vb, ub), np.where(swap, vc, uc)
    tb, tc = np.where(swap, ub, vb), np.where(swap, uc, vc)
    raw = (tb - sb) * (qc - sc) - (tc - sc) * (qb - sb)
    tie = np.where(tc != sc, -np.sign(tc - sc), np.sign(tb - sb))
    flip = np.where(swap, -1.0, 1.0)
    return raw * flip, tie * flip


def winding_numbers(tri: np.ndarray, points: np.ndarray, report=lambda f: None) -> np.ndarray:
    """The generalised winding number (N,) of the triangles at ``points`` (N, 3): each triangle's solid
    angle (Van Oosterom and Strackee) over 4 pi; 1 inside a closed outward mesh, 0 outside."""
    w = np.zeros(len(points))
    step = max(1, PAIRS // max(len(tri), 1))
    for s in range(0, len(points), step):
        p = points[s:s + step, None, :]
        a, b, c = tri[None, :, 0] - p, tri[None, :, 1] - p, tri[None, :, 2] - p
        la, lb, lc = (np.sqrt(np.sum(x * x, axis=-1)) for x in (a, b, c))
        det = np.sum(a * np.cross(b, c), axis=-1)
        den = la * lb * lc + np.sum(a * b, -1) * lc + np.sum(b * c, -1) * la + np.sum(c * a, -1) * lb
        w[s:s + step] = np.arctan2(det, den).sum(axis=1) / (2 * math.pi)
        report(min(s + step, len(points)) / len(points))
    return w


# -- sampling: the twin of sd_mesh -----------------------------------------------------------------------

def sample(grid: MeshGrid, q: np.ndarray) -> np.ndarray:
    """The grid's field at local points ``q`` (N, 3): trilinear inside its box; outside, the larger of two
    lower bounds. One is the length of (distance d to the box, a bound b of the distance at the box's
    nearest point c): the mesh lies inside the convex box, so every path to it from outside passes c at a
    right angle or more; b is the value of the sample s nearest to c less |c - s| (distances are
    1-Lipschitz and the samples are exact or lower bounds). The other is d + PAD cells: the mesh lies inside
    the box shrunk by PAD cells, and outside a box the distance to it shrunk by m is at least the distance
    to it plus m (|a + m e| >= |a| + m for a >= 0 and e the indicator of a's non-zero components, since
    |a|_1 >= |a|)."""
    origin, h = np.asarray(grid.origin), grid.cell
    n = np.array(grid.dims)
    v = grid.values
    local = (q - origin) / h
    c = np.clip(local, 0, n - 1)
    out = np.sqrt(np.sum(((local - c) * h) ** 2, axis=1))
    s = np.rint(c).astype(np.int64)  # (rounding half to even, as WGSL's round)
    b = np.maximum(v[s[:, 0], s[:, 1], s[:, 2]] - np.sqrt(np.sum(((c - s) * h) ** 2, axis=1)), 0)
    i = np.clip(np.floor(c).astype(np.int64), 0, n - 2)
    t = c - i
    g = np.zeros(len(q))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                wgt = (np.where(dx, t[:, 0], 1 - t[:, 0]) * np.where(dy, t[:, 1], 1 - t[:, 1])
                       * np.where(dz, t[:, 2], 1 - t[:, 2]))
                g += wgt * v[i[:, 0] + dx, i[:, 1] + dy, i[:, 2] + dz]
    return np.where(out > 0, np.maximum(out + PAD * h, np.sqrt(out * out + b * b)), g)


def import_mesh(path, resolution: int, progress: Progress | None = None, cancel=None,
                builder=build_grid) -> tuple[str, MeshGrid, np.ndarray]:
    """(content hash, grid, box centre in the file's frame) of the mesh file at ``path``, kept for nodes
    of that hash and resolution. ``builder``: the function computing the grid (build_grid, the CPU's, or
    the GPU's: the caller that knows both layers chooses, ``copper.mesh_shape``)."""
    if isinstance(resolution, bool) or not isinstance(resolution, int) or not (
            mesh_grid.MIN_RESOLUTION <= resolution <= mesh_grid.MAX_RESOLUTION):
        raise ValueError(f"mesh resolution must be an integer in {mesh_grid.MIN_RESOLUTION} .. "
                         f"{mesh_grid.MAX_RESOLUTION}, got {resolution!r}")
    vertices, faces, digest = read_mesh(path)
    grid, centre = builder(vertices, faces, resolution, progress, cancel)
    return digest, mesh_grid.remember(digest, resolution, grid), centre


def node_grid(node, builder=build_grid) -> MeshGrid:
    """Compute ``node``'s grid from its file (checked against its hash) with ``builder`` and keep it."""
    vertices, faces, digest = read_mesh(node.path)
    if node.digest and digest != node.digest:
        raise SceneError(f"{node.path}: the mesh file changed since node '{node.name}' was made from it "
                         f"(hash {digest[:19]}..., expected {node.digest[:19]}...); import it again")
    grid, _ = builder(vertices, faces, node.resolution)
    return mesh_grid.remember(node.digest or digest, node.resolution, grid)


SPEC = register(PrimitiveSpec(
    "mesh", 15, lambda p, half, slot: NotImplemented, wgsl="sd_mesh",
    node_distance=lambda node, q: sample(node.grid, q),
    bounds=lambda half, slot: (0.0, half),
    # the box's centre may lie outside the mesh (a torus): no point is known to be inside, so the BVH's
    # hints skip it (NaN) rather than bound by a wrong one
    inside=lambda half, slot: np.full(np.shape(half), np.nan)))
