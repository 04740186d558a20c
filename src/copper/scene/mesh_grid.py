"""A mesh node's signed distance grid as plain data, and the process's grids by content hash.

The grid samples the field at the corners of cubic cells over the mesh's box in the node's own frame
(centred on its origin), padded by ``PAD`` cells. ``copper.sdf.mesh_field`` computes it and samples it
(trilinear inside the box; outside, the box's distance and the value at the nearest box point), the GPU
samples the same numbers. A grid is kept here by (content hash, resolution), so copies of a node, undo
snapshots and reloaded scenes share one array instead of each holding its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PAD = 2  # cells of margin around the mesh's box, so the surface never touches the grid's border
MIN_RESOLUTION, MAX_RESOLUTION = 8, 512  # cells along the box's longest side


@dataclass(frozen=True, eq=False)
class MeshGrid:
    """Signed distances (local units) at ``origin + cell * (i, j, k)`` for ``values[i, j, k]``."""

    origin: tuple[float, float, float]  # the low corner, in the node's own frame
    cell: float  # the edge of a cell (local units)
    values: np.ndarray  # (nx, ny, nz) float32, negative inside

    def __post_init__(self):
        v = self.values
        if v.ndim != 3 or min(v.shape) < 2 or v.dtype != np.float32:
            raise ValueError(f"a mesh grid is (nx, ny, nz) float32 with at least 2 samples an axis, got "
                             f"{v.dtype} {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("a mesh grid holds only finite distances")
        v.flags.writeable = False

    @property
    def dims(self) -> tuple[int, int, int]:
        return self.values.shape  # type: ignore[return-value]

    @property
    def half(self) -> tuple[float, float, float]:
        """Half extents of the grid's box (local units); the box is centred on the node's origin."""
        return tuple(float(-o) for o in self.origin)  # type: ignore[return-value]


GRIDS: dict[tuple[str, int], MeshGrid] = {}


def remember(digest: str, resolution: int, grid: MeshGrid) -> MeshGrid:
    GRIDS[(digest, resolution)] = grid
    return grid


def recall(digest: str, resolution: int) -> MeshGrid | None:
    return GRIDS.get((digest, resolution))


# Computes a node's grid from its file: set by the copper package (which knows the layers above: the numpy
# builder and the GPU's), so that a node made from a scene file without an embedded grid gets one where it
# is first needed.
BUILD = None


def grid_of(node) -> MeshGrid:
    """``node``'s grid: the one this process holds for its file and resolution, else computed now."""
    grid = recall(node.digest, node.resolution)
    if grid is None:
        if BUILD is None:
            raise RuntimeError("no mesh grid builder: import copper")
        grid = BUILD(node)
    return grid
