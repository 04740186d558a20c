"""The viewport: the renderer's image of the scene on the canvas, and what lies under a canvas point.

The renderer marches into its own textures; a fullscreen pass presents the colour, scaled up where the
frame was rendered smaller, and the GUI draws on top in the same pass. Picking reads the id and depth
textures of the last rendered frame.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np
import wgpu

from ..gpu import shaders
from ..gpu.renderer import Renderer
from ..scene import Scene


class Viewport:
    """The renderer, the present pass, the render scale, frame timing and capture on ``canvas``."""

    # Where a full-size frame is slow (software Vulkan, large windows), frames drawn while the user drags
    # or zooms are rendered at 1/2 to 1/4 of the size and scaled up, so the view keeps up with the hand.
    FRAME_BUDGET_MS = 50.0
    # While the view and the scene are still, each frame adds a sample to every pixel, up to this many:
    # the image is smooth by 16 and settled by 64 (docs/shading.md); then the viewport rests.
    SAMPLES = 64

    def __init__(self, canvas, device):
        self.canvas, self.device = canvas, device
        self.renderer = Renderer(device)
        self.dirty = True  # the scene or view changed since the last render
        self.full_render_ms = 0.0  # the last full-size render's frame time, which sets the scale
        # ... and the last partial one's (an edit with the view still: Renderer.partial), which a drag of
        # the gizmo or a slider takes
        self.partial_ms = 0.0
        self._view_key = None  # the view of the last frame rendered (the camera, the light, the settings)
        self.rendered_scale = 0
        self.samples = 0  # summed in the image on screen; 0: nothing rendered yet
        self._still_key = None  # what the image on screen shows (scene, selection, view, size, scale)
        self.stats = {"fps": 0.0, "cpu_ms": 0.0, "gpu_ms": None, "render_ms": 0.0, "frames": 0}
        self.capture_to: Path | None = None  # the next frame is written there as PNG
        self.error: str | None = None  # why the last render failed (the image is the one before)
        self._frame_times: list[float] = []
        ctx = canvas.get_wgpu_context()
        # The renderer's colour is already sRGB-encoded and ImGui's colours are too: present without
        # a second encoding.
        fmt = ctx.get_preferred_format(device.adapter).replace("-srgb", "")
        try:  # COPY_SRC lets the app read back its own composited frame (screenshots)
            ctx.configure(device=device, format=fmt,
                          usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
        except Exception:
            ctx.configure(device=device, format=fmt)
        self.context, self.format = ctx, fmt
        module = shaders.module(device, "present.wgsl")
        self._present = device.create_render_pipeline(
            layout="auto",
            vertex={"module": module, "entry_point": "vs_main", "buffers": []},
            primitive={"topology": wgpu.PrimitiveTopology.triangle_list},
            fragment={"module": module, "entry_point": "fs_main", "targets": [{"format": fmt}]},
        )
        self._present_bind = None
        self._present_key = None
        self._present_params = device.create_buffer(size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self._timing = None
        if "timestamp-query" in device.features:
            qs = device.create_query_set(type=wgpu.QueryType.timestamp, count=2)
            buf = device.create_buffer(size=16, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC)
            self._timing = (qs, buf)

    def logical_size(self) -> tuple[float, float]:
        """The canvas size in logical pixels (at least 1 x 1)."""
        w, h = self.canvas.get_logical_size()
        return max(float(w), 1.0), max(float(h), 1.0)

    def render_scale(self, interacting: bool, view_still: bool = False) -> int:
        """How many canvas pixels one rendered pixel spans this frame (1 unless slow and interacting; an
        edit with the view still draws partial frames, and stays sharp while they are in budget)."""
        if view_still and self.partial_ms <= self.FRAME_BUDGET_MS and self.rendered_scale == 1:
            return 1
        if not interacting or self.full_render_ms <= self.FRAME_BUDGET_MS:
            return 1
        return int(min(4, np.ceil(np.sqrt(self.full_render_ms / self.FRAME_BUDGET_MS))))

    # -- one frame ------------------------------------------------------------------------------------
    def draw(self, scene: Scene, selected: frozenset[int], overlay: Callable, *, interacting: bool,
             frozen: bool) -> tuple[bool, int]:
        """Render ``scene`` if it changed (not while ``frozen``), present it and ``overlay(pass)`` on top.

        Returns (whether it rendered, the render scale). A scene the renderer refuses leaves the last image
        on screen and ``error`` set, so the GUI goes on drawing.
        """
        physical = tuple(max(1, int(v)) for v in self.canvas.get_physical_size())
        view = (physical, *self.view_key(scene))
        scale = self.render_scale(interacting, view == self._view_key)
        size = tuple(max(1, -(-v // scale)) for v in physical)
        if self.renderer.size != size and not frozen:
            self.renderer.resize(size)
            self.dirty = True
        if self.rendered_scale != scale:
            self.dirty = True
        key = self.still_key(scene, selected, size, scale)
        restart = self.dirty or key != self._still_key
        # still: add a sample to the image on screen (not at a reduced scale, which is a moving view's)
        rendered = not frozen and (restart or (scale == 1 and 0 < self.samples < self.SAMPLES))
        if rendered:
            frame = 0 if restart else self.samples
            try:
                self.renderer.update(scene, selected, frame=frame)
                self.error = None
                self.samples = frame + 1
            except Exception as e:
                traceback.print_exc()
                self.error = f"cannot render the scene: {type(e).__name__}: {e}"
                rendered = False
                self.samples = 0
            self.dirty = False
            self._still_key, self._view_key = key, view
        enc = self.device.create_command_encoder()
        if rendered:
            tw = None
            if self._timing:
                tw = {"query_set": self._timing[0], "beginning_of_pass_write_index": 0, "end_of_pass_write_index": 1}
            self.renderer.encode(enc, timestamp_writes=tw)
            self.rendered_scale = scale
            self.device.queue.write_buffer(self._present_params, 0, np.array(
                [physical[0] / size[0], physical[1] / size[1], 0, 0], dtype=np.float32))
            if self._timing:
                enc.resolve_query_set(self._timing[0], 0, 2, self._timing[1], 0)
        target = self.context.get_current_texture()
        rp = enc.begin_render_pass(color_attachments=[{
            "view": target.create_view(), "resolve_target": None, "clear_value": (0, 0, 0, 1),
            "load_op": wgpu.LoadOp.clear, "store_op": wgpu.StoreOp.store}])
        rp.set_pipeline(self._present)
        rp.set_bind_group(0, self._present_group())
        rp.draw(3, 1, 0, 0)
        overlay(rp)
        rp.end()
        self.device.queue.submit([enc.finish()])
        if self.capture_to is not None:
            self._capture(target)
        if rendered:
            self._read_gpu_time()
        if rendered and 0 < self.samples < self.SAMPLES and scale == 1:
            self.canvas.request_draw()  # the next sample
        return rendered, scale

    @staticmethod
    def still_key(scene: Scene, selected, size, scale) -> tuple:
        """What the image shows: while it stays equal, samples add up (any change starts again)."""
        return (id(scene), scene.revision, frozenset(selected), size, scale, *Viewport.view_key(scene))

    @staticmethod
    def view_key(scene: Scene) -> tuple:
        """How the scene is seen: the floor, the camera, the light and the render settings."""
        return (scene.floor, tuple(scene.camera.field_values().values()), tuple(scene.light.field_values().values()),
                tuple(scene.render.field_values().values()))

    def frame_done(self, t0: float, rendered: bool, scale: int) -> None:
        """Account the frame that began at ``t0`` (perf_counter seconds) in ``stats``."""
        now = time.perf_counter()
        s = self.stats
        s["cpu_ms"] = (now - t0) * 1000
        if rendered:
            s["render_ms"] = s["cpu_ms"]
            if scale == 1 and self.renderer.partial:
                self.partial_ms = s["cpu_ms"]
            elif scale == 1:
                self.full_render_ms = s["cpu_ms"]
        s["frames"] += 1
        self._frame_times = [t for t in self._frame_times if now - t < 1.0] + [now]
        s["fps"] = float(len(self._frame_times))

    def _present_group(self):
        tex = self.renderer.targets["color"]
        if self._present_key is not tex:
            self._present_bind = self.device.create_bind_group(
                layout=self._present.get_bind_group_layout(0),
                entries=[{"binding": 0, "resource": tex.create_view()},
                         {"binding": 1, "resource": {"buffer": self._present_params, "offset": 0, "size": 16}}])
            self._present_key = tex
        return self._present_bind

    def _read_gpu_time(self) -> None:
        try:
            t = np.frombuffer(self.device.queue.read_buffer(self._timing[1]), dtype=np.uint64)
            self.stats["gpu_ms"] = float(t[1] - t[0]) / 1e6 if t[1] > t[0] else None
        except Exception:  # timing is a nicety; a driver without it must not stop the app
            self.stats["gpu_ms"] = None

    def _capture(self, target) -> None:
        """Write the composited frame (viewport and panels) to ``capture_to`` as PNG."""
        from .. import save_png

        w, h = target.size[:2]
        row = -(-w * 4 // 256) * 256
        data = self.device.queue.read_texture({"texture": target, "origin": (0, 0, 0), "mip_level": 0},
                                              {"offset": 0, "bytes_per_row": row, "rows_per_image": h}, (w, h, 1))
        img = np.frombuffer(data, dtype=np.uint8).reshape(h, row)[:, : w * 4].reshape(h, w, 4).copy()
        if str(target.format).startswith("bgra"):
            img = img[:, :, [2, 1, 0, 3]]
        img[:, :, 3] = 255
        save_png(img, self.capture_to)
        self.capture_to = None

    # -- what is under a point ------------------------------------------------------------------------
    def render_pixel(self, x: float, y: float) -> tuple[int, int]:
        """The renderer's pixel under logical canvas point (x, y), whatever the render scale."""
        w, h = self.renderer.size
        lw, lh = self.logical_size()
        return min(max(int(x / lw * w), 0), w - 1), min(max(int(y / lh * h), 0), h - 1)

    def id_at(self, x: float, y: float) -> int:
        """The node id drawn at logical point (x, y) in the last frame (0 floor, negative sky, none yet: -1)."""
        if not self.renderer.size[0]:
            return -1
        return int(self.renderer.read_pixel("ids", *self.render_pixel(x, y)))

    def depth_at(self, x: float, y: float) -> float | None:
        """The distance along the ray to what is drawn at (x, y) (a node or the floor), world units; None: sky."""
        if self.id_at(x, y) < 0:
            return None
        return float(self.renderer.read_pixel("depth", *self.render_pixel(x, y)))
