"""GPU time per frame: timestamp queries where the adapter has 'timestamp-query', else wall time with a sync."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import wgpu

from ..gpu.device import sync

Encode = Callable[[wgpu.GPUCommandEncoder, dict | None], None]


def has_timestamps(device: wgpu.GPUDevice) -> bool:
    return "timestamp-query" in device.features




@dataclass
class FrameTimes:
    """Per-frame GPU times in milliseconds and how they were taken ('timestamp' or 'wall')."""

    ms: np.ndarray
    method: str
    wall_ms: np.ndarray | None = None  # submit-to-sync wall time of the same frames

    @property
    def wall_median(self) -> float:
        return float(np.median(self.ms if self.wall_ms is None else self.wall_ms))

    @property
    def median(self) -> float:
        return float(np.median(self.ms))

    @property
    def p95(self) -> float:
        return float(np.percentile(self.ms, 95))


def time_frames(device: wgpu.GPUDevice, encode: Encode, frames: int, method: str | None = None) -> FrameTimes:
    """Run ``frames`` frames of ``encode`` (one pass each, one submit each) and time every one.

    ``method`` forces 'timestamp' or 'wall'; by default timestamps are used where the device has them.
    With timestamps each pass carries begin/end queries, so the number is the pass's own GPU time; with
    wall time each frame is submitted and waited for on its own, so it includes the submit and the sync.
    Each frame's wall time is taken in both cases; where the timestamps say far less than the wall clock
    (lavapipe's compute-pass timestamps can, after a render pass has used timestamps), the wall times are
    returned instead, with method 'wall (timestamps implausible)'.
    """
    if frames < 1:
        raise ValueError(f"frames must be at least 1, got {frames}")
    method = method or ("timestamp" if has_timestamps(device) else "wall")
    if method == "wall":
        ms = []
        for _ in range(frames):
            t0 = time.perf_counter()
            enc = device.create_command_encoder()
            encode(enc, None)
            device.queue.submit([enc.finish()])
            sync(device)
            ms.append((time.perf_counter() - t0) * 1e3)
        return FrameTimes(np.array(ms), "wall")
    if method != "timestamp":
        raise ValueError(f"method must be 'timestamp' or 'wall', got {method!r}")
    queries = device.create_query_set(type=wgpu.QueryType.timestamp, count=2 * frames)
    resolved = device.create_buffer(size=16 * frames, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC)
    wall = []
    for i in range(frames):
        t0 = time.perf_counter()
        enc = device.create_command_encoder()
        encode(enc, {"query_set": queries, "beginning_of_pass_write_index": 2 * i,
                     "end_of_pass_write_index": 2 * i + 1})
        device.queue.submit([enc.finish()])
        sync(device)  # frames one at a time, as a viewer draws them, so frames never overlap
        wall.append((time.perf_counter() - t0) * 1e3)
    enc = device.create_command_encoder()
    enc.resolve_query_set(queries, 0, 2 * frames, resolved, 0)
    device.queue.submit([enc.finish()])
    ticks = np.frombuffer(device.queue.read_buffer(resolved), dtype=np.uint64).reshape(frames, 2)
    ns = (ticks[:, 1] - ticks[:, 0]).astype(np.float64)  # wgpu reports timestamps in nanoseconds
    queries.destroy()
    resolved.destroy()
    gpu, wall_ms = ns / 1e6, np.array(wall)
    if plausible(float(np.median(gpu)), float(np.median(wall_ms))):
        return FrameTimes(gpu, "timestamp", wall_ms)
    return FrameTimes(wall_ms, "wall (timestamps implausible)", wall_ms)


def plausible(gpu_ms: float, wall_ms: float) -> bool:
    """Whether a pass's timestamp time fits the wall time around it: never more than the wall time
    (beyond clock noise), and less only by what a submit and a sync can cost (2 ms or half the frame)."""
    return gpu_ms <= 1.1 * wall_ms + 0.1 and wall_ms - gpu_ms <= max(2.0, 0.5 * wall_ms)
