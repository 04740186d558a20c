"""Samples the field on the export grid in chunks, on the GPU, touching only what lies near the surface.

The grid is cut into chunks of ``CELLS`` voxels a side; each chunk is sampled with one voxel more on
every side (``SIDE`` points), so it holds every cell and edge its own cells and edges touch and can be
meshed alone. A chunk whose centre distance exceeds its half diagonal (plus a voxel) is skipped, and
inside the others only the bricks of 4^3 points near the surface are sent to the GPU, and there the
shader skips each 2^3 octant that its centre proves farther than ``BAND`` voxels from the surface. The
field is a distance bound (1-Lipschitz), so the distance at a centre proves how far everything around it
is from the surface. Everything skipped gets that bound, with the right sign, which is all the mesher
reads there: crossed edges have both ends within a voxel of the surface, and the neighbours the grid
gradient reads within two.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..gpu.field import FieldEvaluator
from .grid import Grid

SIDE = 36          # samples per chunk axis (multiple of the shader's brick of 4)
CELLS = SIDE - 2   # voxels a chunk owns per axis
BRICK = 4
BRICKS = SIDE // BRICK
BAND = 2.0          # voxels: exact samples within this distance of the surface (the normals stencil)
BATCH = 96         # chunks meshed together: about 18 MB of samples


@dataclass
class Batch:
    bases: np.ndarray    # (B, 3) int64: grid index of each chunk's sample (0, 0, 0), i.e. its first cell - 1
    d: np.ndarray        # (B, SIDE, SIDE, SIDE) float32 distances, world units
    exact: np.ndarray    # (B, BRICKS, BRICKS, BRICKS) bool: bricks evaluated point by point


def box_distance(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Signed distance to an axis-aligned box (world units)."""
    c, e = (lo + hi) / 2, (hi - lo) / 2
    q = np.abs(points - c) - e
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


class GridSampler:
    """The field of one scene on one grid, chunk by chunk; the scene must already be uploaded."""

    def __init__(self, evaluator: FieldEvaluator, grid: Grid):
        self.ev = evaluator
        self.grid = grid
        self.counts = np.array([-(-(n + 1) // CELLS) for n in grid.cells])  # chunks per axis (n + 1 points)
        self.evaluated = 0  # points evaluated on the GPU, for the benchmark

    def distance(self, points: np.ndarray) -> np.ndarray:
        """The (cropped) field at world points, float32."""
        d = self.ev.distances(None, points)
        self.evaluated += len(points)
        if self.grid.crop is not None:
            d = np.maximum(d, box_distance(points, *self.grid.crop).astype(np.float32))
        return d

    def active_chunks(self) -> np.ndarray:
        """Grid bases (C, 3) of the chunks that may hold surface."""
        g, h = self.grid, self.grid.voxel
        idx = np.stack(np.meshgrid(*[np.arange(n) for n in self.counts], indexing="ij"), -1).reshape(-1, 3)
        bases = idx * CELLS - 1
        centres = g.origin + h * (bases + (SIDE - 1) / 2)
        d = self.distance(centres)
        reach = h * (SIDE - 1) / 2 * math.sqrt(3) + h
        return bases[np.abs(d) <= reach]

    def batches(self, bases: np.ndarray) -> Iterator[Batch]:
        for start in range(0, len(bases), BATCH):
            yield self.sample(bases[start:start + BATCH])

    def sample(self, bases: np.ndarray) -> Batch:
        g, h = self.grid, self.grid.voxel
        nb = len(bases)
        b = np.arange(BRICKS)
        brick = np.stack(np.meshgrid(b, b, b, indexing="ij"), -1).reshape(-1, 3) * BRICK  # (BRICKS^3, 3)
        corners = (bases[:, None, :] + brick[None]).reshape(-1, 3)
        dc = self.distance(g.origin + h * (corners + (BRICK - 1) / 2))
        radius = h * (BRICK - 1) / 2 * math.sqrt(3)
        near = np.abs(dc) - radius <= h  # else every point of the brick is farther than a voxel
        bound = (np.sign(dc) * np.maximum(np.abs(dc) - radius, h)).astype(np.float32)
        d6 = np.empty((nb, BRICKS, BRICK, BRICKS, BRICK, BRICKS, BRICK), np.float32)
        d6[...] = bound.reshape(nb, BRICKS, 1, BRICKS, 1, BRICKS, 1)
        if near.any():
            sel = corners[near]
            vals, _ = self.ev.eval_blocks(None, g.origin, h, sel, (BRICK, BRICK, BRICK), band=BAND * h)
            self.evaluated += vals.size
            if g.crop is not None:
                pts = g.origin + h * (sel[:, None, None, None, :] + _offsets())
                vals = np.maximum(vals, box_distance(pts, *g.crop).astype(np.float32))
            which = np.nonzero(near.reshape(nb, BRICKS, BRICKS, BRICKS))
            d6[which[0], which[1], :, which[2], :, which[3], :] = vals
        d = d6.reshape(nb, SIDE, SIDE, SIDE)
        # outside the grid nothing is solid: the surface stays inside the padded bounds
        lo_out = bases < 0
        hi_index = bases + SIDE - 1 - np.asarray(g.cells)
        for axis in range(3):
            for i in np.nonzero(lo_out[:, axis])[0]:
                _slab(d[i], axis, slice(0, -bases[i, axis]))
            for i in np.nonzero(hi_index[:, axis] > 0)[0]:
                _slab(d[i], axis, slice(SIDE - hi_index[i, axis], SIDE))
        return Batch(bases, d, near.reshape(nb, BRICKS, BRICKS, BRICKS))


def _offsets() -> np.ndarray:
    o = np.arange(BRICK)
    return np.stack(np.meshgrid(o, o, o, indexing="ij"), -1)


def _slab(a: np.ndarray, axis: int, sl: slice) -> None:
    idx = [slice(None)] * 3
    idx[axis] = sl
    a[tuple(idx)] = np.maximum(np.abs(a[tuple(idx)]), np.float32(1e-3))
