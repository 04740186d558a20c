"""The mesh nodes' distance grids on the GPU: every grid of an encoded scene packed into one r32float 3D
texture (``mesh_atlas``), a header of one vec4u per grid (``mesh_grids``), and the slot of each mesh
instruction written into its parameters.

Texel axes: a grid's samples ``values[i, j, k]`` (z fastest in memory) sit at texel ``corner + (k, j, i)``,
so each grid uploads as it is held, without a transposed copy. ``pack`` places the grids: layers along
the texture's z, shelves along its y within a layer, grids side by side along its x within a shelf, the
tallest first; the side of the layers is the one of a few candidates that gives the smallest atlas, within
the device's ``maxTextureDimension3D``. A single grid is its own atlas, with no texel to spare.

The header, one vec4u: x the corner's texel x | y << 16, y its texel z | samples along the grid's x << 16,
z samples along y | along z << 16, w the grid's ``reach`` (f32 bits): the cells from its box beyond which
the field is the distance to the box plus PAD cells (see ``reach``). The cell's edge is the instruction's
half extents over the samples: the grid is centred on the node's origin.
"""

from __future__ import annotations

import math

import numpy as np
import wgpu

from ..scene import MeshGrid
from ..scene.mesh_grid import PAD
from ..sdf.mesh_field import SPEC
from .program import CODE, P0, Program

TEXEL_BYTES = 4  # r32float


def wgsl_definitions() -> dict[str, str]:
    return {"mesh_constants": f"const MESH_PAD: f32 = {PAD:.1f};  // cells between a mesh's box and its grid's"}


def assign(program: Program) -> list[MeshGrid]:
    """The grids of ``program``'s mesh instructions, in slot order, with each instruction's parameter w set
    to its grid's slot; nodes showing one grid (copies of a node, one file at one resolution) share it."""
    rows = np.flatnonzero(program.data[:, CODE].view(np.int32) == SPEC.code) if program.count else []
    slots: dict[int, int] = {}
    grids: list[MeshGrid] = []
    for r in rows.tolist() if len(rows) else []:
        grid = program.nodes[r].grid
        slot = slots.setdefault(id(grid), len(grids))
        if slot == len(grids):
            grids.append(grid)
        program.data[r, P0 + 3] = slot
    return grids


def extent(grid: MeshGrid) -> tuple[int, int, int]:
    """The grid's size in texels (texel axes: its z, y, x)."""
    nx, ny, nz = grid.dims
    return nz, ny, nx


def pack(extents: list[tuple[int, int, int]], limit: int) -> tuple[list[tuple[int, int, int]], tuple[int, int, int]]:
    """(the texel corner of each box of ``extents``, the atlas's size) with every box inside the atlas, none
    overlapping and the atlas at most ``limit`` texels an axis; a ValueError naming the sizes where they do
    not fit."""
    if not extents:
        return [], (1, 1, 1)
    if max(max(e) for e in extents) > limit:
        raise ValueError(f"a mesh grid of {max(extents, key=max)} texels exceeds the device's 3D texture "
                         f"limit of {limit} an axis: import it at a lower resolution")
    volume = sum(math.prod(e) for e in extents)
    widest = max(max(e[0], e[1]) for e in extents)
    best = None
    for side in sorted({widest, max(widest, math.ceil(volume ** (1 / 3))), 2 * widest, limit}):
        if side > limit:
            continue
        placed = _shelves(extents, side)
        size = tuple(max(c[a] + e[a] for c, e in zip(placed, extents)) for a in range(3))
        if size[2] <= limit and (best is None or math.prod(size) < math.prod(best[1])):
            best = placed, size
    if best is None:
        raise ValueError(f"{len(extents)} mesh grids ({', '.join('x'.join(map(str, e[::-1])) for e in extents)} "
                         f"samples) do not fit one 3D texture of the device's limit of {limit} texels an axis")
    return best


def _shelves(extents, side: int) -> list[tuple[int, int, int]]:
    """Corners of ``extents`` in layers along z, shelves along y within a layer and rows along x within a
    shelf, each at most ``side`` wide and high; the deepest and tallest first."""
    order = sorted(range(len(extents)), key=lambda j: (-extents[j][2], -extents[j][1], -extents[j][0]))
    corners: list[tuple[int, int, int]] = [(0, 0, 0)] * len(extents)
    x = y = z = shelf = layer = 0
    for j in order:
        w, h, d = extents[j]
        if x + w > side:  # the next shelf
            x, y, shelf = 0, y + shelf, 0
        if y + h > side:  # the next layer
            x, y, z, shelf, layer = 0, 0, z + layer, 0, 0
        corners[j] = (x, y, z)
        x, shelf, layer = x + w, max(shelf, h), max(layer, d)
    return corners


def reach(grid: MeshGrid) -> float:
    """Cells from the grid's box beyond which its field outside the box, max(d + PAD, sqrt(d² + b²)) (d the
    distance to the box, b at most the largest value G on the grid's faces, in cells), is d + PAD: past
    (G² - PAD²) / (2 PAD), (d + PAD)² > d² + G². With a margin, so that float rounding does not matter; 0
    where G <= PAD."""
    v = np.abs(grid.values)
    g = max(float(v[[0, -1]].max()), float(v[:, [0, -1]].max()), float(v[:, :, [0, -1]].max())) / grid.cell
    return max(0.0, (g * g - PAD * PAD) / (2 * PAD)) * (1 + 1e-3) + 1e-3


def heads(grids: list[MeshGrid], corners: list[tuple[int, int, int]]) -> np.ndarray:
    """The grids' headers, (max(len, 1), 4) uint32 (see the module's docstring)."""
    out = np.zeros((max(len(grids), 1), 4), np.uint32)
    for j, (g, (cx, cy, cz)) in enumerate(zip(grids, corners)):
        nx, ny, nz = g.dims
        out[j] = [cx | cy << 16, cz | nx << 16, ny | nz << 16, np.float32(reach(g)).view(np.uint32)]
    return out


class Atlas:
    """The atlas texture and the header buffer of a scene's grids, rewritten by ``write`` (a scene without
    mesh nodes binds a 1x1x1 texture)."""

    def __init__(self, device: wgpu.GPUDevice):
        self.device = device
        self.texture = self._texture((1, 1, 1))
        self.view = self.texture.create_view()
        self.heads = self._heads(np.zeros((1, 4), np.uint32))
        self.grids: list[MeshGrid] = []
        self.corners: list[tuple[int, int, int]] = []

    def _texture(self, size) -> wgpu.GPUTexture:
        return self.device.create_texture(size=size, dimension="3d", format=wgpu.TextureFormat.r32float,
                                          usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)

    def _heads(self, data: np.ndarray) -> wgpu.GPUBuffer:
        return self.device.create_buffer_with_data(data=data, usage=wgpu.BufferUsage.STORAGE)

    def write(self, grids: list[MeshGrid]) -> None:
        """Pack ``grids`` and upload them (a new texture and header buffer: bind groups must be rebuilt)."""
        extents = [extent(g) for g in grids]
        corners, size = pack(extents, min(self.device.limits["max-texture-dimension-3d"], 1 << 16))
        self.texture = self._texture(size)
        self.view = self.texture.create_view()
        queue = self.device.queue
        for g, corner, (w, h, d) in zip(grids, corners, extents):
            queue.write_texture({"texture": self.texture, "origin": corner, "mip_level": 0}, g.values,
                                {"offset": 0, "bytes_per_row": w * TEXEL_BYTES, "rows_per_image": h}, (w, h, d))
        self.heads = self._heads(heads(grids, corners))
        self.grids, self.corners = grids, corners  # held, so their ids are not reused
