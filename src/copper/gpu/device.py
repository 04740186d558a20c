"""The one wgpu device of the process, with the adapter's larger buffer limits where it has them."""

from __future__ import annotations

import functools
import os
import stat
import tempfile

import wgpu


class GPUUnavailable(RuntimeError):
    """No WebGPU adapter could be had (no GPU driver and no software Vulkan)."""


def keep_shader_cache() -> str | None:
    """Where Mesa's on-disk shader cache cannot make its default folder (no HOME, a read-only one), point it
    at a private folder under the temporary directory, so that it keeps working; the folder, or None where
    nothing was changed. lavapipe compiles each pipeline at its first dispatch, and a later process finds the
    result there (docs/performance.md, start-up: 2 to 3 times faster one-shot exports)."""
    env = os.environ
    if "MESA_SHADER_CACHE_DIR" in env or env.get("MESA_SHADER_CACHE_DISABLE", "").lower() in ("1", "true", "yes"):
        return None
    # as Mesa chooses it: $XDG_CACHE_HOME if set (even empty), else $HOME/.cache
    home = env.get("HOME")
    base = env["XDG_CACHE_HOME"] if "XDG_CACHE_HOME" in env else os.path.join(home, ".cache") if home else None
    if base and _can_make(base):
        return None
    folder = os.path.join(tempfile.gettempdir(), f"copper-mesa-cache-{os.getuid()}")
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
        st = os.lstat(folder)
    except OSError:
        return None
    # the cache holds machine code that the driver runs: only a folder of this user's that no one else can
    # write will do
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
        return None
    env["MESA_SHADER_CACHE_DIR"] = folder
    return folder


def _can_make(path: str) -> bool:
    """Whether ``path`` is a writable folder, or one Mesa could make (it makes one level: the parent must be
    a writable folder)."""
    if os.path.isdir(path):
        return os.access(path, os.W_OK | os.X_OK)
    parent = os.path.dirname(os.path.abspath(path))
    return not os.path.exists(path) and os.path.isdir(parent) and os.access(parent, os.W_OK | os.X_OK)


@functools.cache
def adapter() -> wgpu.GPUAdapter:
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    keep_shader_cache()
    try:
        a = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    except Exception as e:  # wgpu raises a bare RuntimeError when no backend has an adapter
        a, err = None, e
    else:
        err = None
    if a is None:
        raise GPUUnavailable(
            "no GPU adapter found; install a Vulkan driver (on Debian: apt-get install mesa-vulkan-drivers)"
            + (f" ({err})" if err else ""))
    return a


@functools.cache
def device() -> wgpu.GPUDevice:
    a = adapter()
    limits = {}
    for name in ("max-storage-buffer-binding-size", "max-buffer-size", "max-storage-buffers-per-shader-stage"):
        if name in a.limits:
            limits[name] = a.limits[name]
    features = [f for f in ("timestamp-query",) if f in a.features]
    return a.request_device_sync(required_limits=limits, required_features=features)


def describe() -> str:
    """One line naming the adapter, its backend and driver."""
    info = adapter().info
    return f"{info['device']} ({info['backend_type']}, {info['adapter_type']}; driver {info['description']})"


_probes: dict[int, wgpu.GPUBuffer] = {}


def sync(device: wgpu.GPUDevice) -> None:
    """Block until everything submitted so far has finished on the GPU.

    By reading back a tiny buffer: the queue orders the copy after all earlier work. (wgpu-py 0.32's
    ``on_submitted_work_done_sync`` fails on wgpu-native's newer callback signature.)
    """
    probe = _probes.get(id(device))
    if probe is None:
        probe = _probes[id(device)] = device.create_buffer(
            size=16, usage=wgpu.BufferUsage.COPY_SRC | wgpu.BufferUsage.COPY_DST)
    device.queue.read_buffer(probe, 0, 4)
