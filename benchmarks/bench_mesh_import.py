"""Mesh import: the time to turn a triangle mesh into its distance grid, and the render cost of a mesh node.

    python benchmarks/bench_mesh_import.py                       # 100k triangles at 128 (software Vulkan)
    python benchmarks/bench_mesh_import.py --triangles 1000000 --resolution 256 --render 1920x1080 --around 1000

Prints one line per measurement. The grid is computed by each of ``--paths``: ``cpu``
(copper.sdf.mesh_field.build_grid) and ``gpu`` (copper.gpu.mesh_build.build_grid, after a warm-up build of
a small mesh so that the shader compile is not counted), each with its stages' times (cleaning: the
clean-up alone) and the largest difference between the two grids. The render rows time the frame the
modeler draws as ``copper bench`` does (copper.bench: the renderer's pass alone, with GPU timestamps where
the device has them, else the wall time of a submit and a sync; each row says which, and which pipeline
drew): the mesh node alone (its grid the first path's), the same torus as a primitive, and with
``--around`` the mesh node among that many spheres.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from contextlib import nullcontext
from unittest import mock

import numpy as np
import trimesh

import copper
from copper.bench.modes import CopperMode
from copper.bench.timing import FrameTimes, time_frames
from copper.gpu.device import describe as device_name
from copper.gpu.device import device
from copper.scene import MeshShape, mesh_grid
from copper.sdf import mesh_field


def torus(triangles: int) -> trimesh.Trimesh:
    """A torus of about ``triangles`` triangles (2 per quad, 5 around the ring per 1 around the tube)."""
    minor = max(3, int(round(np.sqrt(triangles / 10))))
    return trimesh.creation.torus(1.0, 0.35, major_sections=5 * minor, minor_sections=minor)


def frame_times(scene, size, frames: int, kinds: bool = False) -> tuple[FrameTimes, str]:
    """(the frame times of ``scene`` as copper bench takes them, the pipeline that drew); ``kinds``: by the
    kinds pipeline even where the unrolled one would win the race (what a mesh node gets: the unrolled
    shader does not bind its grid)."""
    mode = CopperMode("copper", device(), accelerate=True)
    if kinds:
        mode.renderer.specialiser.race = lambda special, base: False
    mode.prepare(scene, size)  # upload, a first frame, the specialised pipeline where one is faster
    pipeline = mode.renderer.drawn_by()
    return time_frames(mode.renderer.device, mode.encode, frames), pipeline


def render_row(what: str, scene, size, frames: int, kinds: bool = False) -> float:
    """Print the row of ``scene`` and return its median frame time (ms)."""
    t, pipeline = frame_times(scene, size, frames, kinds)
    print(f"render {size[0]}x{size[1]}: {what}: median {t.median:.2f} ms, p95 {t.p95:.2f} ms "
          f"({1000 / t.median:.0f} FPS; {t.method} timing, wall median {t.wall_median:.2f} ms; drawn by {pipeline})")
    return t.median


def build(path: str, m: trimesh.Trimesh, resolution: int):
    """The grid of ``m`` by the ``path`` builder (cpu, gpu, or gpu-host: the gpu path with every dispatch
    skipped, so its CPU, upload and readback share; its grid is not valid), its time and its stages'
    printed; (grid, box centre), None for gpu-host."""
    from copper.gpu import mesh_build

    builder = {"cpu": mesh_field.build_grid, "gpu": mesh_build.build_grid, "gpu-host": mesh_build.build_grid}[path]
    where = f"the CPU ({os.cpu_count()} cores)" if path == "cpu" else device_name()
    if path != "cpu":
        small = trimesh.creation.icosphere(1)
        builder(small.vertices, small.faces, 16)  # compile the shaders
    stages: dict[str, float] = {}
    last = [time.perf_counter(), None]

    def progress(fraction, stage):
        now = time.perf_counter()
        if last[1] is not None:
            stages[last[1]] = stages.get(last[1], 0.0) + now - last[0]
        last[:] = [now, stage]

    t, cpu = time.perf_counter(), time.process_time()
    with mock.patch.object(mesh_build._Run, "_dispatch", lambda *a, **k: None) if path == "gpu-host" else nullcontext():
        grid, centre = builder(np.asarray(m.vertices), np.asarray(m.faces), resolution, progress)
    total, cpu = time.perf_counter() - t, time.process_time() - cpu
    detail = ", ".join(f"{k} {v:.2f}" for k, v in stages.items())
    print(f"grid: {len(m.faces)} triangles at {resolution} ({'x'.join(map(str, grid.dims))} samples): "
          f"{total:.2f} s by the {path} path on {where} ({detail}; process CPU time {cpu:.2f} s)")
    return None if path == "gpu-host" else (grid, centre)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--triangles", type=int, default=100_000)
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--paths", default="cpu,gpu", help="grid builders to time: cpu, gpu, gpu-host (the gpu path "
                    "without its dispatches: its CPU share), comma-separated")
    ap.add_argument("--render", default="320x180", help="WxH of the render rows; 0 skips them")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--around", type=int, default=0, help="primitives around the mesh node in a last render row")
    args = ap.parse_args()
    m = torus(args.triangles)
    grids = {name: build(name, m, args.resolution) for name in args.paths.split(",")}
    grids = {name: g for name, g in grids.items() if g is not None}
    if len(grids) == 2:
        (a, _), (b, _) = grids.values()
        print(f"grid: largest difference cpu - gpu {np.abs(a.values - b.values).max() / a.cell:.2e} cells")
    if args.render == "0" or not grids:
        return
    with tempfile.TemporaryDirectory() as tmp:  # a node of the first path's grid, as mesh_shape makes it
        path = os.path.join(tmp, "torus.stl")
        m.export(path)
        with open(path, "rb") as f:
            digest = mesh_field.file_digest(f.read())
        grid, centre = next(iter(grids.values()))
        mesh_grid.remember(digest, args.resolution, grid)
        node = MeshShape(path, digest, args.resolution, position=tuple(float(c) for c in centre))
        size = tuple(int(v) for v in args.render.split("x"))
        print(f"render rows on {device_name()}")
        cam = copper.Camera(distance=4.5, pitch=25)
        mesh_ms = render_row("the mesh node", copper.Scene(copper.group(node), camera=cam), size, args.frames)
        prim = copper.Scene(copper.group(copper.torus(1.0, 0.35)), camera=cam)
        prim_ms = render_row("the same torus as a primitive", prim, size, args.frames)
        kinds_ms = render_row("the primitive by the kinds pipeline", prim, size, args.frames, kinds=True)
        print(f"render {size[0]}x{size[1]}: the mesh node costs {mesh_ms / prim_ms:.2f}x the primitive as drawn, "
              f"{mesh_ms / kinds_ms:.2f}x the primitive by the same pipeline")
        if args.around:
            rng = np.random.default_rng(1)
            spheres = [copper.sphere(0.08).translated(*rng.uniform(-3, 3, 3)) for _ in range(args.around)]
            for what, first in (("the mesh node", node), ("the torus primitive", copper.torus(1.0, 0.35))):
                crowd = copper.Scene(copper.group(first, *spheres), camera=copper.Camera(distance=8, pitch=25))
                render_row(f"{what} and {args.around} spheres", crowd, size, args.frames)


if __name__ == "__main__":
    main()
