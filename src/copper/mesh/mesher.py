"""``mesh(shape)``: the scene's isosurface as a welded, closed, outward ``trimesh.Trimesh`` with vertex colours."""

from __future__ import annotations

import numpy as np

from ..scene import Node, Scene, SceneError
from .dual_contour import Pieces, contour
from .grid import Grid, plan
from .progress import CancelEvent, ProgressCallback, Reporter
from .sampler import GridSampler

SLICE = 1 << 20  # quads welded and split at a time
PLANAR = 0.05  # quads bent by more than this many voxels choose their diagonal by the field


def mesh(shape: Scene | Node, resolution: int | None = None, *, voxel: float | None = None, bounds=None,
         progress: ProgressCallback | None = None, cancel: CancelEvent | None = None, evaluator=None,
         max_bytes: int | None = None, stats: dict | None = None):
    """The surface of ``shape`` as a ``trimesh.Trimesh`` (world units), with the scene's colour at each vertex.

    Arguments:
        resolution: voxels along the longest side of the bounds (default 128); or give ``voxel``.
        voxel: the voxel size in world units.
        bounds: ``(x0, y0, z0, x1, y1, z1)``; default the scene's node bounds. A shape the bounds cut is
            closed where they cut it.
        progress: called as ``progress(fraction, stage)``; returning False cancels (``MeshCancelled``).
        cancel: an event (anything with ``is_set()``); once set, the export stops with ``MeshCancelled``.
        stats: a dict that receives counts (chunks, GPU points) for benchmarks.
    """
    import trimesh

    from ..gpu.field import shared_evaluator

    scene = Scene.of(shape)
    report = Reporter(progress, cancel)
    report(0.0, "planning")
    grid = plan(scene, resolution, voxel, bounds, max_bytes)
    ev = evaluator or shared_evaluator()
    ev.scene.update(scene)
    sampler = GridSampler(ev, grid)
    chunks = sampler.active_chunks()
    h = grid.voxel

    def gradient(p):
        return _gradient(ev, grid, p)

    pieces: list[Pieces] = []
    done = 0
    for batch in sampler.batches(chunks):
        report(0.9 * done / max(len(chunks), 1), "sampling")
        pieces.append(contour(batch, grid.origin, h, grid.cells, sampler.distance, gradient))
        done += len(batch.bases)
    report(0.9, "welding")
    pieces = [p for p in pieces if len(p.quads)]
    if not pieces:
        raise SceneError("no surface inside the bounds: the field does not change sign anywhere on the grid")
    keys = np.concatenate([p.keys for p in pieces])
    points = np.concatenate([p.points for p in pieces])
    quads = np.concatenate([p.quads for p in pieces])
    del pieces
    ukeys, first = np.unique(keys, return_index=True)
    del keys
    verts = points[first]
    del points, first
    q = np.empty(quads.shape, np.int32 if len(ukeys) < 2**31 else np.int64)
    for start in range(0, len(quads), SLICE):  # in slices, so no temporary grows with the whole mesh
        part = quads[start:start + SLICE]
        idx = np.searchsorted(ukeys, part)
        if np.any(ukeys[np.minimum(idx, len(ukeys) - 1)] != part):
            raise RuntimeError("mesher: a quad names a vertex no chunk made (a bug)")
        q[start:start + SLICE] = idx
    del quads, ukeys
    faces = np.concatenate([_triangulate(q[s:s + SLICE], verts, sampler, h) for s in range(0, len(q), SLICE)])
    del q
    report(0.95, "colouring")
    _, rgb, _ = ev.evaluate(scene, verts)
    m = trimesh.Trimesh(verts, faces, vertex_colors=_rgba(rgb), process=False)
    m = _clean(m, verts, faces)
    del faces, rgb
    if stats is not None:
        stats.update(chunks=len(chunks), gpu_points=sampler.evaluated, voxel=h, cells=grid.cells)
    report(1.0, "done")
    return m


def _gradient(ev, grid: Grid, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance, gradient) of the (cropped) field at points, on the GPU."""
    ds, g = ev.gradients(None, p, grid.voxel * 0.05)
    g = g.astype(np.float64)
    if grid.crop is not None:
        from .sampler import box_distance

        db = box_distance(p, *grid.crop)
        use = db > ds
        ds = np.maximum(ds, db)
        if use.any():
            e = grid.voxel * 0.05
            gb = np.stack([(box_distance(p[use] + e * np.eye(3)[a], *grid.crop)
                            - box_distance(p[use] - e * np.eye(3)[a], *grid.crop)) / (2 * e) for a in range(3)], 1)
            g[use] = gb
    return ds, g


def _triangulate(q: np.ndarray, v: np.ndarray, sampler: GridSampler, h: float) -> np.ndarray:
    """Two triangles per quad, split along the diagonal that stays on the surface (a crease, on a crease)."""
    a, b, c, d = (v[q[:, i]] for i in range(4))
    n = np.cross(c - a, d - b)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    bend = np.abs(np.einsum("ij,ij->i", (b + d) / 2 - (a + c) / 2, n))
    use_bd = np.zeros(len(q), bool)
    bent = np.nonzero(bend > PLANAR * h)[0]
    if len(bent):
        mid = np.concatenate([(a[bent] + c[bent]) / 2, (b[bent] + d[bent]) / 2])
        dm = np.abs(sampler.distance(mid))
        use_bd[bent] = dm[len(bent):] < dm[:len(bent)]
    t1 = np.where(use_bd[:, None], q[:, [0, 1, 3]], q[:, [0, 1, 2]])
    t2 = np.where(use_bd[:, None], q[:, [1, 2, 3]], q[:, [0, 2, 3]])
    return np.concatenate([t1, t2]).astype(q.dtype)


def _rgba(rgb: np.ndarray) -> np.ndarray:
    out = np.full((len(rgb), 4), 255, np.uint8)
    out[:, :3] = np.clip(np.round(np.asarray(rgb) * 255), 0, 255)
    return out


def _areas(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Triangle areas in slices (trimesh's ``area_faces`` would hold every triangle's corners at once)."""
    out = np.empty(len(faces))
    for s in range(0, len(faces), SLICE):
        f = faces[s:s + SLICE]
        a = verts[f[:, 0]]
        out[s:s + SLICE] = 0.5 * np.linalg.norm(np.cross(verts[f[:, 1]] - a, verts[f[:, 2]] - a), axis=1)
    return out


def _clean(m, verts: np.ndarray, faces: np.ndarray):
    """Drops faces of no area (two vertices of a quad in one place): merge those vertices first so no hole opens."""
    scale = float(np.max(np.ptp(verts, axis=0))) if len(verts) else 1.0
    if np.all(_areas(verts, faces) > 1e-14 * max(scale, 1e-9) ** 2):
        return m
    m.merge_vertices(merge_tex=True, merge_norm=True, digits_vertex=9)
    m.update_faces(m.nondegenerate_faces())
    m.remove_unreferenced_vertices()
    return m
