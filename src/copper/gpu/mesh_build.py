"""A mesh's signed distance grid computed on the GPU (``wgsl/mesh_build.wgsl``): the CPU builder's steps
(``copper.sdf.mesh_field.build_grid``) as compute passes, chunked, with progress and cancel.

- **distance**: the (triangle, sample) pairs of every triangle's box grown by BAND cells, ``PAIRS`` a
  dispatch; each writes its exact distance with ``atomicMax`` of the complemented f32 bits (non-negative
  floats order as their bits, and a cleared buffer then means "none yet"). The far bound's distance
  transform runs one axis at a time, a row per invocation;
- **sign**: the (triangle, row) pairs of rows along x, y and z, an ``atomicAdd`` of +-1 at the first
  sample past each crossing, then a prefix along every row compared with the first axis's estimates;
- **winding numbers** where the estimates disagree: the samples that ``settle`` picks, a pass over a
  chunk of triangles per dispatch.

The work runs in grid units (samples at integer coordinates), where float32 is ample. The pairs are
planned on the CPU (boxes, counts and offsets: array operations) and each chunk finds its triangle by a
binary search over its entries' first pairs, so a large triangle spreads over many invocations.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np
import wgpu

from ..scene import SceneError
from ..scene.mesh_grid import MeshGrid
from ..sdf import mesh_field as mf
from . import shaders
from .device import GPUUnavailable, adapter, sync
from .device import device as default_device
from .layout import Bindings, Struct

WORKGROUP = 64
PAIRS = 1 << 22  # (triangle, sample) or (triangle, row) pairs a dispatch
WINDING_PAIRS = 1 << 24  # (point, triangle) pairs a dispatch
PARAMS = Struct("MeshBuildParams", [
    ("count", "u32", "invocations"),
    ("row", "u32", "invocations per row of the 2D dispatch"),
    ("first", "u32", "the chunk's first entry (band, cross_rows) or triangle (winding)"),
    ("entries", "u32", "entries or triangles in the chunk"),
    ("nx", "u32", "samples along x"),
    ("ny", "u32", ""),
    ("nz", "u32", ""),
    ("mode", "u32", "rows: 0 on the first axis; edt: 0 reads the band distances"),
    ("axis", "u32", "cross_rows: the rows' axis"),
    ("n_a", "u32", "rows, edt: samples along the pass's axis"),
    ("stride_a", "u32", "their stride"),
    ("n_w", "u32", "rows are numbered u * n_w + w over the other two axes"),
    ("st_u", "u32", "stride of u"),
    ("st_w", "u32", "stride of w"),
    ("cell", "f32", "finish: the cell edge (local units)"),
    ("band", "f32", "finish: cells of exact distances"),
])
BINDINGS = Bindings("mesh_build_bindings", [
    ("build", 0, "uniform", "MeshBuildParams", ""),
    ("tris", 1, "storage, read", "array<vec4f>", "3 a triangle: its corners in grid units"),
    ("boxes", 2, "storage, read", "array<vec4i>", "2 an entry: (triangle, low corner), span"),
    ("starts", 3, "storage, read", "array<i32>", "each entry's first pair, relative to the chunk"),
    ("dist", 4, "storage, read_write", "array<atomic<u32>>", "~f32 bits of the band distance (cells)"),
    ("inc", 5, "storage, read_write", "array<atomic<i32>>", "crossings (n_a + 1, rows) of one axis"),
    ("state", 6, "storage, read_write", "array<vec2i>", "(first estimate, sum or DOUBT); then (doubt, 0)"),
    ("edt_in", 7, "storage, read", "array<f32>", ""),
    ("edt_out", 8, "storage, read_write", "array<f32>", "squared distances (cells²); values; winding sums"),
    ("scratch", 9, "storage, read_write", "array<vec2f>", "edt: (site, envelope bound) per row"),
    ("points", 10, "storage, read", "array<vec4f>", "winding: points in grid units"),
])
USES = {  # the bindings each entry point reads (the pipelines' layouts are "auto")
    "band": ("build", "tris", "boxes", "starts", "dist"),
    "cross_rows": ("build", "tris", "boxes", "starts", "inc"),
    "rows": ("build", "inc", "state"),
    "edt": ("build", "dist", "edt_in", "edt_out", "scratch"),
    "finish": ("build", "dist", "state", "edt_in", "edt_out"),
    "winding": ("build", "tris", "points", "edt_out"),
}


class GridTooLarge(RuntimeError):
    """The grid's buffers exceed the device's storage binding limit (the CPU builder takes it)."""


def build_grid(vertices: np.ndarray, faces: np.ndarray, resolution: int, progress=None, cancel=None,
               device: wgpu.GPUDevice | None = None) -> tuple[MeshGrid, np.ndarray]:
    """(the signed distance grid, the box centre it is centred on) of a mesh, on the GPU: the CPU's
    ``build_grid`` within float32 rounding. ``progress``/``cancel`` as there (MeshCancelled)."""
    report = mf.reporter(progress, cancel)
    report(0.0, "cleaning")
    vertices, faces = mf.clean(vertices, faces)
    if not len(faces):
        raise SceneError("the mesh has no triangles of non-zero area")
    report(0.0, "distance")  # the clean-up is a stage of its own in the benchmark's times
    centre, cell, dims, origin = mf.grid_frame(vertices, resolution)
    run = _Run(device or default_device(), vertices - centre, faces, origin, cell, dims)
    run.band(lambda f: report(0.5 * f, "distance"))
    run.distance_transform()
    report(0.5, "sign")
    run.crossings(lambda f: report(0.5 + 0.3 * f, "sign"))
    values, doubt = run.finish()
    report(0.8, "winding")
    if doubt.any():
        distance = np.abs(values).astype(np.float64)
        inside = values < 0
        tri = (vertices - centre)[faces]  # only here: the GPU holds the triangles for the winding numbers
        mf.settle(inside, doubt, distance, tri, origin, cell, lambda f: report(0.8 + 0.2 * f, "winding"),
                  winding=run.winding_numbers)
        values = np.where(inside, -distance, distance).astype(np.float32)
    report(1.0, "done")
    return MeshGrid(tuple(float(o) for o in origin), cell, values), centre


class _Run:
    """The buffers and pipelines of one grid's computation."""

    def __init__(self, dev, vertices: np.ndarray, faces: np.ndarray, origin, cell: float, dims):
        """``vertices`` (V, 3) in the grid's frame, ``faces`` (F, 3)."""
        self.dev, self.triangles, self.origin, self.cell = dev, len(faces), np.asarray(origin), cell
        self.dims = n = tuple(int(d) for d in dims)
        self.samples = int(np.prod(n))
        self.strides = (n[1] * n[2], n[2], 1)
        limit = dev.limits.get("max-storage-buffer-binding-size", 1 << 27)
        biggest = max(8 * self.samples, 48 * self.triangles,
                      *(4 * (n[a] + 1) * n[(a + 1) % 3] * n[(a + 2) % 3] for a in range(3)))
        if biggest > limit:
            raise GridTooLarge(f"a {n[0]}x{n[1]}x{n[2]} grid of {self.triangles} triangles needs a {biggest >> 20} MiB "
                               f"buffer; the device binds {limit >> 20} MiB")
        S, usage = wgpu.BufferUsage.STORAGE, wgpu.BufferUsage
        units = (vertices - self.origin) / cell  # grid units, float64: the numbers (tri - origin) / cell gives
        # each triangle's box, for the band, a corner at a time (by columns: a reduction over an axis of 3,
        # or indexing by rows, is several times slower)
        first, corner = np.take(units, faces[:, 0], axis=0), np.take(units, faces[:, 1], axis=0)
        self.low, self.high = np.minimum(first, corner), np.maximum(first, corner, out=first)
        corner = np.take(units, faces[:, 2], axis=0)
        np.minimum(self.low, corner, out=self.low)
        np.maximum(self.high, corner, out=self.high)
        padded = np.zeros((len(units), 4), np.float32)
        padded[:, :3] = units
        corners = np.take(padded, faces, axis=0)  # (F, 3, 4): the shader's vec4f corners
        self.grid_units = corners[:, :, :3]
        self.buffers = {
            "build": dev.create_buffer(size=PARAMS.nbytes, usage=usage.UNIFORM | usage.COPY_DST),
            "tris": dev.create_buffer_with_data(data=corners, usage=S),
            "dist": dev.create_buffer(size=4 * self.samples, usage=S | usage.COPY_DST | usage.COPY_SRC),
            "state": dev.create_buffer(size=8 * self.samples, usage=S | usage.COPY_SRC),
            "A": dev.create_buffer(size=4 * self.samples, usage=S | usage.COPY_SRC),
            "B": dev.create_buffer(size=4 * self.samples, usage=S | usage.COPY_SRC),
            "scratch": dev.create_buffer(size=8 * max(self.samples // n[a] * (n[a] + 1) for a in range(3)),
                                         usage=S),
            "inc": dev.create_buffer(size=4 * max((n[a] + 1) * self.samples // n[a] for a in range(3)),
                                     usage=S | usage.COPY_DST | usage.COPY_SRC),
        }

    # -- plumbing ----------------------------------------------------------------------------------------

    def _pipeline(self, entry: str):
        return _pipeline(self.dev, entry)

    def _dispatch(self, entry: str, count: int, buffers: dict[str, str] | None = None, **params) -> None:
        """One dispatch of ``entry`` over ``count`` invocations; ``buffers`` names the buffer bound to a
        binding where it differs from the binding's own name (edt_in and edt_out: A or B)."""
        if count == 0:
            return
        groups = -(-count // WORKGROUP)
        gx = min(groups, 65535)
        gy = -(-groups // gx)
        head = PARAMS.zeros()
        head["count"], head["row"] = count, gx * WORKGROUP
        head["nx"], head["ny"], head["nz"] = self.dims
        head["cell"], head["band"] = self.cell, mf.BAND
        for k, v in params.items():
            head[k] = v
        self.dev.queue.write_buffer(self.buffers["build"], 0, head)
        pipeline = self._pipeline(entry)
        names = buffers or {}
        bind = self.dev.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
            {"binding": BINDINGS.numbers[b], "resource": {"buffer": self.buffers[names.get(b, b)], "offset": 0,
                                                          "size": self.buffers[names.get(b, b)].size}}
            for b in USES[entry]])
        enc = self.dev.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(pipeline)
        cp.set_bind_group(0, bind)
        cp.dispatch_workgroups(gx, gy, 1)
        cp.end()
        self.dev.queue.submit([enc.finish()])

    def _clear(self, name: str) -> None:
        enc = self.dev.create_command_encoder()
        enc.clear_buffer(self.buffers[name])
        self.dev.queue.submit([enc.finish()])

    def _sync(self) -> None:
        sync(self.dev)

    def _scatter(self, entry: str, boxes: np.ndarray, counts: np.ndarray, report, **params) -> None:
        """Run ``entry`` over every pair of the entries ``boxes`` ((E, 2, 4) int32, ``counts`` pairs each, all
        > 0), PAIRS a dispatch, reporting the fraction done after each (the GPU caught up)."""
        if not len(boxes):
            report(1.0)
            return
        self.buffers["boxes"] = self.dev.create_buffer_with_data(data=boxes, usage=wgpu.BufferUsage.STORAGE)
        ends = np.cumsum(counts)
        first = ends - counts
        total = int(ends[-1])
        self.buffers["starts"] = self.dev.create_buffer(
            size=4 * (min(len(boxes), PAIRS) + 1), usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_DST)
        for p0 in range(0, total, PAIRS):
            m = min(PAIRS, total - p0)
            t0 = int(np.searchsorted(ends, p0, "right"))
            t1 = int(np.searchsorted(ends, p0 + m - 1, "right")) + 1
            self.dev.queue.write_buffer(self.buffers["starts"], 0, (first[t0:t1] - p0).astype(np.int32))
            self._dispatch(entry, m, first=t0, entries=t1 - t0, **params)
            self._sync()
            report((p0 + m) / total)

    def _axis(self, a: int) -> dict[str, int]:
        """The row numbering of the rows along axis ``a``: u, w the next two axes (as the inc array's)."""
        b, c = (a + 1) % 3, (a + 2) % 3
        return {"n_a": self.dims[a], "stride_a": self.strides[a], "n_w": self.dims[c], "st_u": self.strides[b],
                "st_w": self.strides[c]}

    # -- the steps ---------------------------------------------------------------------------------------

    def band(self, report) -> None:
        """Exact distances within BAND cells of each triangle's box (the same boxes as the CPU's)."""
        boxes, counts = plan_band(self.low, self.high, self.dims)
        self._clear("dist")
        self._scatter("band", boxes, counts, report)

    def distance_transform(self) -> None:
        """Squared distances (cells²) to the nearest core sample, into B: x (from the band), y, z."""
        for a, (src, dst) in enumerate((("A", "B"), ("B", "A"), ("A", "B"))):
            self._dispatch("edt", self.samples // self.dims[a], {"edt_in": src, "edt_out": dst}, mode=int(a > 0),
                           **self._axis(a))

    def crossings(self, report) -> None:
        """The rows along x, y and z: their crossings counted, then the prefix sums into the state."""
        rows = plan_rows(self.grid_units, self.low.astype(np.float32), self.high.astype(np.float32), self.dims)
        for a, (boxes, counts) in enumerate(rows):
            self._clear("inc")
            self._scatter("cross_rows", boxes, counts, lambda f, a=a: report((a + f) / 3), axis=a)
            self._dispatch("rows", self.samples // self.dims[a], mode=int(a > 0), **self._axis(a))

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """(signed values (dims) float32, where the six estimates disagree (dims) bool)."""
        self._dispatch("finish", self.samples, {"edt_in": "B", "edt_out": "A"})
        q = self.dev.queue
        values = np.frombuffer(q.read_buffer(self.buffers["A"]), np.float32).reshape(self.dims)
        doubt = np.frombuffer(q.read_buffer(self.buffers["state"]), np.int32)[0::2].reshape(self.dims) != 0
        return values.copy(), doubt

    def winding_numbers(self, tri: np.ndarray, points: np.ndarray, report=lambda f: None) -> np.ndarray:
        """The generalised winding number at ``points`` (local units), as mf.winding_numbers (of this run's
        triangles, which ``tri`` is)."""
        if not len(points):
            return np.zeros(0)
        pts = np.zeros((len(points), 4), np.float32)
        pts[:, :3] = (points - self.origin) / self.cell
        usage = wgpu.BufferUsage
        self.buffers["points"] = self.dev.create_buffer_with_data(data=pts, usage=usage.STORAGE)
        self.buffers["sums"] = self.dev.create_buffer(size=4 * len(pts),
                                                      usage=usage.STORAGE | usage.COPY_SRC | usage.COPY_DST)
        self._clear("sums")
        step = max(1, WINDING_PAIRS // len(pts))
        total = self.triangles
        for t0 in range(0, total, step):
            self._dispatch("winding", len(pts), {"edt_out": "sums"}, first=t0, entries=min(step, total - t0))
            self._sync()
            report(min(t0 + step, total) / total)
        w = np.frombuffer(self.dev.queue.read_buffer(self.buffers["sums"]), np.float32)
        return w.astype(np.float64) / (2 * math.pi)


def plan_band(low: np.ndarray, high: np.ndarray, dims) -> tuple[np.ndarray, np.ndarray]:
    """(entries (F, 2, 4) int32: (triangle, low corner), span; their pairs (F,)) of the band: each
    triangle's box (``low``, ``high`` (F, 3): its corners in grid units, float64) grown by BAND cells, as
    the CPU's band_distances (the same numbers: (min(x) - o) / h is min((x - o) / h) in floating point)."""
    n = np.array(dims) - 1
    lo, hi = low - mf.BAND, high + mf.BAND
    np.clip(np.floor(lo, out=lo), 0, n, out=lo)
    np.clip(np.ceil(hi, out=hi), 0, n, out=hi)
    boxes = np.zeros((len(low), 2, 4), np.int32)
    boxes[:, 0, 0] = np.arange(len(low))
    boxes[:, 0, 1:] = lo
    span = boxes[:, 1, :3]
    span[:] = hi
    span -= boxes[:, 0, 1:]
    span += 1
    return boxes, span[:, 0].astype(np.int64) * span[:, 1] * span[:, 2]


def plan_rows(grid_units: np.ndarray, low: np.ndarray, high: np.ndarray, dims) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per axis a of x, y, z: (entries (E, 2, 4) int32: (triangle, first row's b and c), rows in b and c;
    their pairs (E,)) of the triangles whose box in the (b, c) plane holds a row and whose projection has
    non-zero area, planned from the very float32 corners ``grid_units`` (F, 3, 3) that the shader tests,
    so that a row through a corner is tested; ``low``, ``high`` (F, 3) their least and greatest."""
    n = np.array(dims)
    # by contiguous columns: indexing an (F, 3) array's column by a list gathers strided, several times slower
    lo = [np.maximum(np.ceil(low[:, k]), 0).astype(np.int32) for k in range(3)]  # float32: whole numbers exact
    span = [np.minimum(np.floor(high[:, k]), n[k] - 1).astype(np.int32) - lo[k] + 1 for k in range(3)]
    g = grid_units
    e1 = [np.subtract(g[:, 1, k], g[:, 0, k], dtype=np.float64) for k in range(3)]  # exact in float64
    e2 = [np.subtract(g[:, 2, k], g[:, 0, k], dtype=np.float64) for k in range(3)]
    out = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        area = e1[b] * e2[c] != e1[c] * e2[b]  # twice the projection's area in the (b, c) plane, non-zero
        keep = np.flatnonzero(area & (span[b] > 0) & (span[c] > 0))
        boxes = np.zeros((len(keep), 2, 4), np.int32)
        boxes[:, 0, 0], boxes[:, 0, 1], boxes[:, 0, 2] = keep, lo[b][keep], lo[c][keep]
        boxes[:, 1, 0], boxes[:, 1, 1] = span[b][keep], span[c][keep]
        out.append((boxes, boxes[:, 1, 0].astype(np.int64) * boxes[:, 1, 1]))
    return out


@functools.cache
def _pipeline(dev, entry: str) -> wgpu.GPUComputePipeline:
    return dev.create_compute_pipeline(layout="auto", compute={
        "module": shaders.module(dev, "mesh_build.wgsl"), "entry_point": entry})


def software() -> bool:
    """Whether the adapter is a CPU one (lavapipe, SwiftShader)."""
    return str(adapter().info.get("adapter_type", "")).lower() in ("cpu", "adaptertype.cpu")


def choose():
    """The builder to use: COPPER_MESH_GRID=gpu or cpu if set; else the GPU's on a hardware adapter and
    the CPU's on a software one (where the measurements in docs/mesh-import.md found it slower), or
    where there is no adapter or the grid does not fit its buffers."""
    want = os.environ.get("COPPER_MESH_GRID", "auto").lower()
    if want == "cpu":
        return mf.build_grid
    try:
        if want != "gpu" and software():
            return mf.build_grid
    except GPUUnavailable:
        return mf.build_grid

    def gpu_or_cpu(vertices, faces, resolution, progress=None, cancel=None):
        try:
            return build_grid(vertices, faces, resolution, progress, cancel)
        except GridTooLarge:
            return mf.build_grid(vertices, faces, resolution, progress, cancel)

    return gpu_or_cpu
