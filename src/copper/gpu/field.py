"""The scene's field on the GPU at arbitrary points (compute pass over ``wgsl/field.wgsl``)."""

from __future__ import annotations

import numpy as np
import wgpu

from ..scene import Node, Scene
from . import shaders
from .device import device as default_device
from .scene_buffers import SceneBuffers

WORKGROUP = 64
CHUNK = 1 << 22  # points per dispatch: 48 MiB in, 80 MiB out


class FieldEvaluator:
    """Evaluates distance, colour and id of a scene at points; reuse it to keep its buffers."""

    def __init__(self, device: wgpu.GPUDevice | None = None, accelerate: bool = True):
        self.device = device or default_device()
        self.scene = SceneBuffers(self.device, cull=accelerate)
        self.pipeline = self.device.create_compute_pipeline(
            layout="auto", compute={"module": shaders.module(self.device, "field.wgsl"), "entry_point": "eval_points"})
        self.params = self.device.create_buffer(size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)

    def evaluate(self, scene: Scene | Node, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distance (N,), colour (N, 3), id (N,)) at world ``points`` (N, 3), as float32 / int32."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float32).reshape(-1, 3))
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        self.scene.update(scene)
        n = len(pts)
        d = np.empty(n, np.float32)
        rgb = np.empty((n, 3), np.float32)
        ids = np.empty(n, np.int32)
        for start in range(0, n, CHUNK):
            stop = min(n, start + CHUNK)
            s, i = self._run(pts[start:stop])
            d[start:stop], rgb[start:stop], ids[start:stop] = s[:, 0], s[:, 1:4], i
        return d, rgb, ids

    def _run(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dev, n = self.device, len(pts)
        usage = wgpu.BufferUsage
        inp = dev.create_buffer_with_data(data=pts, usage=usage.STORAGE)
        out_s = dev.create_buffer(size=max(n, 1) * 16, usage=usage.STORAGE | usage.COPY_SRC)
        out_i = dev.create_buffer(size=max(n, 1) * 4, usage=usage.STORAGE | usage.COPY_SRC)
        groups = -(-n // WORKGROUP)
        gx = min(groups, 65535)
        gy = -(-groups // gx)
        dev.queue.write_buffer(self.params, 0, np.array([n, gx * WORKGROUP, 0, 0], dtype=np.uint32))
        bind = dev.create_bind_group(layout=self.pipeline.get_bind_group_layout(0), entries=[
            *self.scene.entries(),
            {"binding": 2, "resource": {"buffer": self.params, "offset": 0, "size": 16}},
            {"binding": 3, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
            {"binding": 4, "resource": {"buffer": out_s, "offset": 0, "size": out_s.size}},
            {"binding": 5, "resource": {"buffer": out_i, "offset": 0, "size": out_i.size}},
        ])
        enc = dev.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(self.pipeline)
        cp.set_bind_group(0, bind)
        cp.dispatch_workgroups(gx, gy, 1)
        cp.end()
        dev.queue.submit([enc.finish()])
        s = np.frombuffer(dev.queue.read_buffer(out_s), dtype=np.float32).reshape(-1, 4)[:n]
        i = np.frombuffer(dev.queue.read_buffer(out_i), dtype=np.int32)[:n]
        return s, i

    def distances(self, scene: Scene | Node | None, points) -> np.ndarray:
        """Distance alone (N,) float32 at world ``points`` (cheaper than :meth:`evaluate`); ``scene`` None keeps the uploaded one."""
        if scene is not None:
            self.scene.update(scene)
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float32).reshape(-1, 3))
        cache = self.__dict__.setdefault("_grid_pipelines", {})
        if "dist" not in cache:
            cache["dist"] = self.device.create_compute_pipeline(layout="auto", compute={
                "module": shaders.module(self.device, "field.wgsl"), "entry_point": "eval_distances"})
        pipeline, dev, usage = cache["dist"], self.device, wgpu.BufferUsage
        out_all = np.empty(len(pts), np.float32)
        for start in range(0, len(pts), CHUNK):
            chunk = pts[start:start + CHUNK]
            m = len(chunk)
            if m == 0:
                break
            inp = dev.create_buffer_with_data(data=chunk, usage=usage.STORAGE)
            out = dev.create_buffer(size=m * 4, usage=usage.STORAGE | usage.COPY_SRC)
            groups = -(-m // WORKGROUP)
            gx = min(groups, 65535)
            gy = -(-groups // gx)
            dev.queue.write_buffer(self.params, 0, np.array([m, gx * WORKGROUP, 0, 0], dtype=np.uint32))
            bind = dev.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
                *self.scene.entries(),
                {"binding": 2, "resource": {"buffer": self.params, "offset": 0, "size": 16}},
                {"binding": 3, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
                {"binding": 8, "resource": {"buffer": out, "offset": 0, "size": out.size}},
            ])
            enc = dev.create_command_encoder()
            cp = enc.begin_compute_pass()
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, bind)
            cp.dispatch_workgroups(gx, gy, 1)
            cp.end()
            dev.queue.submit([enc.finish()])
            out_all[start:start + m] = np.frombuffer(dev.queue.read_buffer(out), dtype=np.float32)
        return out_all

    def gradients(self, scene: Scene | Node | None, points, eps: float) -> tuple[np.ndarray, np.ndarray]:
        """(distance (N,), gradient (N, 3)) at ``points``, by tetrahedral differences of step ``eps`` (world units).

        The distance is the mean of the four samples (exact for a linear field). ``scene`` None keeps the
        scene already uploaded.
        """
        if scene is not None:
            self.scene.update(scene)
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float32).reshape(-1, 3))
        n = len(pts)
        d = np.empty(n, np.float32)
        g = np.empty((n, 3), np.float32)
        cache = self.__dict__.setdefault("_grid_pipelines", {})
        if "grad" not in cache:
            cache["grad"] = self.device.create_compute_pipeline(layout="auto", compute={
                "module": shaders.module(self.device, "field.wgsl"), "entry_point": "eval_gradients"})
            cache["grad_params"] = self.device.create_buffer(
                size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        pipeline, params = cache["grad"], cache["grad_params"]
        dev, usage = self.device, wgpu.BufferUsage
        for start in range(0, n, CHUNK):
            chunk = pts[start:start + CHUNK]
            m = len(chunk)
            inp = dev.create_buffer_with_data(data=chunk, usage=usage.STORAGE)
            out = dev.create_buffer(size=m * 16, usage=usage.STORAGE | usage.COPY_SRC)
            groups = -(-m // WORKGROUP)
            gx = min(groups, 65535)
            gy = -(-groups // gx)
            head = np.zeros(4, np.uint32)
            head[:2] = (m, gx * WORKGROUP)
            head.view(np.float32)[2] = eps
            dev.queue.write_buffer(params, 0, head)
            bind = dev.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
                *self.scene.entries(),
                {"binding": 3, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
                {"binding": 4, "resource": {"buffer": out, "offset": 0, "size": out.size}},
                {"binding": 10, "resource": {"buffer": params, "offset": 0, "size": 16}},
            ])
            enc = dev.create_command_encoder()
            cp = enc.begin_compute_pass()
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, bind)
            cp.dispatch_workgroups(gx, gy, 1)
            cp.end()
            dev.queue.submit([enc.finish()])
            s = np.frombuffer(dev.queue.read_buffer(out), dtype=np.float32).reshape(-1, 4)
            d[start:start + m], g[start:start + m] = s[:, 0], s[:, 1:4]
        return d, g

    # -- regular grids (the mesher) -------------------------------------------------------------------
    def eval_grid(self, scene: Scene | Node, origin, voxel: float, dims, color: bool = False,
                  band: float = float("inf")):
        """The field on the grid ``origin + voxel * (i, j, k)`` for ``0 <= (i, j, k) < dims``, generated on the GPU.

        Returns distance (nx, ny, nz) float32 (world units), and with ``color=True`` also colour
        (nx, ny, nz, 3). A finite ``band`` (world units) lets points provably farther than it from the
        surface get a bound of their distance (right sign, magnitude > band) instead of the exact value.
        Large grids go in slabs along x so no dispatch exceeds ``CHUNK`` points.
        """
        nx, ny, nz = (int(n) for n in dims)
        if min(nx, ny, nz) < 1:
            raise ValueError(f"grid dims must be positive, got {tuple(dims)}")
        py, pz = -(-ny // 4) * 4, -(-nz // 4) * 4
        slab = max(4, min(-(-nx // 4) * 4, CHUNK // (py * pz) // 4 * 4))
        bases = np.array([(x, 0, 0) for x in range(0, nx, slab)], dtype=np.int32)
        self.scene.update(scene)
        out = self.eval_blocks(None, origin, voxel, bases, (slab, py, pz), color=color, band=band)
        d = out[0].reshape(-1, py, pz)[:nx, :ny, :nz]
        if not color:
            return d
        return d, out[1].reshape(-1, py, pz, 3)[:nx, :ny, :nz]

    def eval_blocks(self, scene: Scene | Node | None, origin, voxel: float, bases, dims, color: bool = False,
                    band: float = float("inf")):
        """The field on blocks of one grid: block b holds grid indices ``bases[b] + [0, dims)``.

        ``dims`` must be multiples of 4 (the shader's bricks); ``band`` as in :meth:`eval_grid` (ignored
        with ``color``). ``scene`` None keeps the scene already uploaded. Returns (distance (B, *dims)
        float32, colour (B, *dims, 3) or None).
        """
        if any(int(n) % 4 for n in dims):
            raise ValueError(f"block dims must be multiples of 4, got {tuple(dims)}")
        if scene is not None:
            self.scene.update(scene)
        bases = np.asarray(bases, dtype=np.int32).reshape(-1, 3)
        dims = tuple(int(n) for n in dims)
        per = dims[0] * dims[1] * dims[2]
        step = max(1, CHUNK // per)
        ds, cs = [], []
        for start in range(0, len(bases), step):
            d, c = self._run_grid(origin, voxel, bases[start:start + step], dims, color, band)
            ds.append(d)
            cs.append(c)
        d = np.concatenate(ds).reshape(len(bases), *dims)
        if not color:
            return d, None
        return d, np.concatenate(cs).reshape(len(bases), *dims, 3)

    def _grid_pipeline(self, color: bool):
        key = "eval_grid_color" if color else "eval_grid"
        cache = self.__dict__.setdefault("_grid_pipelines", {})
        if key not in cache:
            cache[key] = self.device.create_compute_pipeline(
                layout="auto", compute={"module": shaders.module(self.device, "field.wgsl"), "entry_point": key})
            cache.setdefault("params", self.device.create_buffer(
                size=48, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST))
        return cache[key], cache["params"]

    def _run_grid(self, origin, voxel, bases, dims, color, band):
        dev = self.device
        usage = wgpu.BufferUsage
        pipeline, params = self._grid_pipeline(color)
        n = len(bases) * dims[0] * dims[1] * dims[2]
        base4 = np.zeros((len(bases), 4), np.int32)
        base4[:, :3] = bases
        inp = dev.create_buffer_with_data(data=base4, usage=usage.STORAGE)
        out_d = dev.create_buffer(size=n * 4, usage=usage.STORAGE | usage.COPY_SRC)
        groups = -(-n // WORKGROUP)
        gx = min(groups, 65535)
        gy = -(-groups // gx)
        head = np.zeros(12, np.float32)
        head[0:3] = origin
        head[3] = voxel
        head.view(np.uint32)[4:9] = (*dims, n, gx * WORKGROUP)
        head[9] = min(band, 3e38)
        dev.queue.write_buffer(params, 0, head)
        entries = [
            *self.scene.entries(),
            {"binding": 6, "resource": {"buffer": params, "offset": 0, "size": 48}},
            {"binding": 7, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
            {"binding": 8, "resource": {"buffer": out_d, "offset": 0, "size": out_d.size}},
        ]
        if color:
            out_c = dev.create_buffer(size=n * 16, usage=usage.STORAGE | usage.COPY_SRC)
            entries.append({"binding": 9, "resource": {"buffer": out_c, "offset": 0, "size": out_c.size}})
        bind = dev.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=entries)
        enc = dev.create_command_encoder()
        cp = enc.begin_compute_pass()
        cp.set_pipeline(pipeline)
        cp.set_bind_group(0, bind)
        if not color:  # a workgroup per brick of 64 points
            gx = min(n // 64, 65535)
            gy = -(-(n // 64) // gx)
        cp.dispatch_workgroups(gx, gy, 1)
        cp.end()
        dev.queue.submit([enc.finish()])
        d = np.frombuffer(dev.queue.read_buffer(out_d), dtype=np.float32)
        c = np.frombuffer(dev.queue.read_buffer(out_c), dtype=np.float32).reshape(-1, 4)[:, :3] if color else None
        return d, c


_evaluator: FieldEvaluator | None = None


def shared_evaluator() -> FieldEvaluator:
    global _evaluator
    if _evaluator is None:
        _evaluator = FieldEvaluator()
    return _evaluator
