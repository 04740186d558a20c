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


_evaluator: FieldEvaluator | None = None


def shared_evaluator() -> FieldEvaluator:
    global _evaluator
    if _evaluator is None:
        _evaluator = FieldEvaluator()
    return _evaluator
