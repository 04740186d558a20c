"""The compute-pass sphere tracer: colour, depth and id images of a scene (``wgsl/render.wgsl``)."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
import wgpu

from ..scene import Camera, Scene
from . import shaders
from .device import device as default_device
from .grid import shadow_reach, typical_size
from .layout import Bindings, Struct
from .readback import read_texture
from .scene_buffers import SceneBuffers
from .specialise import Specialiser

WORKGROUP = 8
FLAG_FLOOR, FLAG_SHADOWS, FLAG_AO, FLAG_OUTLINE, FLAG_UNBOUNDED, FLAG_PARTIAL = 1, 2, 4, 8, 16, 32
MAX_SIZE = 8192
MAX_SAMPLES = 4096
PARAMS = Struct("RenderParams", [
    ("eye", "vec4f", "xyz eye; w: tan(fov / 2)"),
    ("forward", "vec4f", "xyz; w: aspect (width / height)"),
    ("right", "vec4f", ""),
    ("up", "vec4f", ""),
    ("light_pos", "vec4f", "xyz; w: shadow softness"),
    ("light_color", "vec4f", "linear"),
    ("bg_top", "vec4f", "linear"),
    ("bg_bottom", "vec4f", ""),
    ("box_lo", "vec4f", "the world box that holds the scene's surface (empty: lo > hi)"),
    ("box_hi", "vec4f", "w: the scene's size (the box's diagonal; world units)"),
    ("scale", "vec4f", "world units: x floor grid spacing, y far, z shadow and occlusion reach, w floor height"),
    ("shade", "vec4f", "x exposure, y ambient, z occlusion strength, w occlusion radius (world units)"),
    ("jitter", "vec4f", "xy: this frame's sample in its pixel (0.5, 0.5: centre); z: occlusion tap offset"),
    ("dirty_lo", "vec4f", "FLAG_PARTIAL: the world box outside which the scene is as it was drawn; w: its margin"),
    ("dirty_hi", "vec4f", ""),
    ("size", "vec2u", ""),
    ("max_steps", "u32", ""),
    ("flags", "u32", "FLAG_FLOOR | FLAG_SHADOWS | FLAG_AO | FLAG_OUTLINE | FLAG_UNBOUNDED | FLAG_PARTIAL"),
    ("frame", "u32", "samples summed before this one (0: the first, which writes depth and ids)"),
])
PARAMS_BYTES = PARAMS.nbytes
BINDINGS = Bindings("render_bindings", [
    ("params", 2, "uniform", "RenderParams", ""),
    ("out_color", 3, "", "texture_storage_2d<rgba8unorm, write>", "sRGB, the samples' mean"),
    ("out_depth", 4, "", "texture_storage_2d<r32float, write>", "the first sample's"),
    ("out_id", 5, "", "texture_storage_2d<r32sint, write>", "the first sample's"),
    # Per pixel, the samples' running mean (linear rgb) and where the selection is, packed in 8 bytes
    # (render.wgsl's pack_mean), in two textures that swap each frame
    ("sum_prev", 6, "", "texture_2d<u32>", "the mean so far (resolve: the one just written)"),
    ("sum_next", 7, "", "texture_storage_2d<rg32uint, write>", "the mean with this frame's sample"),
    # the tiles that need the scene: plain lists them, render reads them (one buffer: _tile_buffer)
    ("tiles", 8, "storage, read_write", "array<atomic<u32>>", "plain's"),
    ("listed", 9, "storage, read", "array<u32>", "render's"),
    # a partial frame's: the depth as the frames before left it (a copy of out_depth), which says which
    # pixels the edit may have changed
    ("depth_prev", 10, "", "texture_2d<f32>", "the first sample's, before this frame"),
])
MAX_GROUPS = 65535  # workgroups along a dimension (render.wgsl's)
_B = BINDINGS.numbers
# The occlusion's radius, where the file leaves it to the scene, in typical primitive sizes
AO_RADIUS = 0.4
FAR = 100.0  # the floor reaches this many times the scene's size or the eye's distance
FLOOR_BELOW = 1.0  # where the scene has no box, the floor lies this far below the camera's target, in ...
EMPTY_SIZE = 4.0  # ... the size an empty scene is taken to have (world units, or the camera's distance)
# The view's box is the scene's bounds rounded out, along each axis, to a lattice of a power of two near
# 1 / VIEW_STEPS of their extent there: an edit that moves the bounds by less than a step leaves it, and
# every parameter that comes from it (the light placed by the box, the floor's reach, the march's span), as
# it was, so that its frame is partial. Without it, a move of the object that bounds the scene redrew
# every pixel.
VIEW_STEPS = 64


def srgb_to_linear(c) -> np.ndarray:
    """sRGB colour components (each in [0, 1]) as linear light (the twin of render.wgsl's)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def sobol(i: int) -> tuple[float, float]:
    """The ``i``-th point (i >= 0) of the two-dimensional Sobol sequence, digitally shifted by (1/2, 1/2)
    (its top bits flipped, so the 0th is the centre). Its first 2^m points, for every m, put one point
    in each of any 2^m equal boxes that tile the square (a (0, m, 2)-net; the shift keeps that)."""
    x, y, v, bit = 0, 0, 1 << 31, 1 << 31
    while i:
        if i & 1:
            x ^= bit
            y ^= v
        i >>= 1
        bit >>= 1
        v ^= v >> 1
    top = 1 << 31
    return ((x ^ top) / 2**32, (y ^ top) / 2**32)


def sample_offset(frame: int) -> tuple[float, float]:
    """Where frame ``frame``'s sample lies in its pixel: the shifted Sobol points, so the first is the
    centre and the first 16, 64, 256 ... stratify the pixel exactly (the sum converges fastest there)."""
    return sobol(frame)


@dataclass
class Frame:
    """One rendered image: ``color`` (H, W, 4) uint8 RGBA, ``depth`` (H, W) float32 distance along the
    ray in world units (inf where nothing was hit), ``ids`` (H, W) int32 node ids (floor 0, background -1)."""

    color: np.ndarray
    depth: np.ndarray
    ids: np.ndarray


TARGET_FORMATS = {"color": wgpu.TextureFormat.rgba8unorm, "depth": wgpu.TextureFormat.r32float,
                  "ids": wgpu.TextureFormat.r32sint}


def create_targets(device: wgpu.GPUDevice, size: tuple[int, int], names, usage) -> dict[str, wgpu.GPUTexture]:
    """The render targets ``names`` (of TARGET_FORMATS) of ``size`` pixels."""
    return {name: device.create_texture(size=(size[0], size[1], 1), format=TARGET_FORMATS[name], usage=usage,
                                        label=name) for name in names}


def check_size(size) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height) in pixels, got {size!r}") from None
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise ValueError(f"size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE} pixels, got {w}x{h}")
    return w, h


@dataclass
class View:
    """Where a scene is drawn, in world units, from its box and the camera: what keeps rendering
    independent of the scene's scale (0.001 to 10000 units alike)."""

    size: float  # the scene's size: its box's diagonal
    box_lo: np.ndarray  # the box the march and the shadows are bounded by (``view_box``), empty (lo > hi) ...
    box_hi: np.ndarray  # ... where the scene has none
    far: float  # the floor and the march end there
    floor: float  # the floor's height
    grid: float  # the floor's grid spacing: a power of 10
    reach: float  # the soft shadow's and the occlusion's reach (the world grid is exact within it)
    ao_radius: float
    light: np.ndarray  # the light's position

    @classmethod
    def of(cls, scene: Scene, cam: Camera, bounds, unit: float, reach: float) -> View:
        """``bounds`` (lo, hi) of the surface or None; ``unit`` its typical primitive size; ``reach`` where
        its pruned field is exact (world units)."""
        r = scene.render
        if bounds is None:
            size = EMPTY_SIZE * min(cam.distance, 1e6) / 10.0
            centre, low = np.asarray(cam.target, float), float(cam.target[1]) - FLOOR_BELOW * size / EMPTY_SIZE
            reach, unit = size / EMPTY_SIZE, size / EMPTY_SIZE
            box = np.ones(3), -np.ones(3)
        else:
            # (the floor stands at the surface's lowest point itself, not the rounded box's)
            low = float(bounds[0][1])
            box = view_box(*bounds)
            size, centre = max(float(np.linalg.norm(box[1] - box[0])), 1e-12), (box[0] + box[1]) / 2
        floor = low if r.floor_height is None else r.floor_height
        eye_to = float(np.linalg.norm(cam.eye() - centre))
        # (the typical size to 2^(1/8): an edit that moves the median a little leaves the occlusion, and so
        # every pixel away from it, as it was: a partial frame)
        unit = 2.0 ** (round(8 * math.log2(max(unit, 1e-30))) / 8)
        ao_radius = min(r.ao_radius if r.ao_radius is not None else AO_RADIUS * unit, reach)
        return cls(size, *box, FAR * max(size, eye_to), floor, 10.0 ** math.floor(math.log10(size / 4)), reach,
                   ao_radius, scene.light.placed(None if bounds is None else box))


def view_box(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Bounds ``lo .. hi`` rounded out, along each axis, to the lattice of about 1 / VIEW_STEPS of their
    extent along it (a power of two; View.box_lo): a long row's box stays as thin as the row."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    step = 2.0 ** np.round(np.log2(np.maximum(hi - lo, 1e-30) / VIEW_STEPS))
    return np.floor(lo / step) * step, np.ceil(hi / step) * step


class Renderer:
    """Owns the pipelines, the scene buffers, the target textures and the mean of the samples; reuse one
    across frames. Each :meth:`encode` folds frame ``self.frame``'s sample into the pixels' means and
    stores them in the colour target."""

    def __init__(self, device: wgpu.GPUDevice | None = None, accelerate: bool = True, count: bool = False,
                 shade: bool = True, fused: bool | None = None):
        """``count``: the benchmark's counting build, whose depth image holds the primitives each pixel
        evaluated instead of the depth. ``shade`` False: the march alone (the benchmark's split).
        ``fused``: whether a frame is one fused pass (True) or the plain pass and the listed tiles (False);
        None: measured per pipeline and size (:meth:`drawing_pipeline`), never for the brute-force reference."""
        self.device = device or default_device()
        self.scene = SceneBuffers(self.device, cull=accelerate, grid=True)
        render_constants = {"COUNT_EVALUATIONS": float(count), "SHADE": float(shade)}
        module = shaders.module(self.device, "render.wgsl")
        # plain: every pixel without the scene's code (the sky, the floor away from the scene), listing the
        # tiles that need it, with the floor's code or without (frames without the floor); render (this or
        # a specialised pipeline): those tiles; resolve: the outline
        self.plains = {floor: self.device.create_compute_pipeline(layout="auto", compute={
            "module": module, "entry_point": "plain", "constants": {**render_constants, "FLOOR": float(floor)}})
            for floor in (False, True)}
        self.pipeline = self.device.create_compute_pipeline(layout="auto", compute={
            "module": module, "entry_point": "render", "constants": {**self.scene.constants, **render_constants}})
        self.resolver = self.device.create_compute_pipeline(layout="auto", compute={
            "module": module, "entry_point": "resolve"})
        self._module, self._constants = module, {**self.scene.constants, **render_constants}
        if fused not in (None, True, False):
            raise ValueError(f"fused must be None, True or False, got {fused!r}")
        self.fused = fused
        self._twin: wgpu.GPUComputePipeline | None = None  # the interpreter's fused pipeline, once asked for
        # per (pipeline, frame pixels, to a power of 2): whether its fused twin draws, or "race" until the
        # twin is built and raced
        self._fuses_now: dict[tuple, bool | str] = {}
        # small scenes draw with a pipeline specialised to their structure once one is built and measured
        # faster (copper.gpu.specialise); the brute-force reference always interprets
        self.specialiser = Specialiser(self.device, render_constants, self._warm, self._race, interpreter={
            **self.scene.constants, **render_constants}) if accelerate else None
        self.counting = count
        self.params = self.device.create_buffer(size=PARAMS_BYTES,
                                                usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self.size: tuple[int, int] = (0, 0)
        self.targets: dict[str, wgpu.GPUTexture] = {}
        self.sums: tuple[wgpu.GPUTexture, wgpu.GPUTexture] | None = None
        self.tiles: wgpu.GPUBuffer | None = None
        self.depth_prev: wgpu.GPUTexture | None = None
        self.frame = 0  # the sample the next encode() adds: 0 starts the sum again
        # partial frames: after an edit that SceneBuffers patched, with the view as it was, a first sample
        # redraws only the pixels whose rays (the eye's to what they hit, and that point's to the light)
        # pass near the world box where the field changed (SceneBuffers.last_region); the others keep what
        # the frames before drew, which is what a full frame would draw again (docs/architecture.md)
        self.partial_frames = True
        self.partial = False  # whether the next frame is partial (update decides)
        self._dirty: list | None = None  # the world boxes changed since the last frame drawn (None: all)
        self._edited = False  # whether an update since the last frame drawn patched the scene
        self._drawn: tuple | None = None  # (size, the view's params) of the last frame drawn
        self._drawn_frame = 0
        self._written = 1  # which of the two sums holds the mean of the frames drawn ...
        self._parity = 0  # ... and which the next frame writes
        self.view: View | None = None  # of the last update
        self._binds: dict[tuple, tuple] = {}  # per (pipeline, frame parity): (key, bind group, pipeline)
        self._params_now = None  # the last uploaded RenderParams

    # -- targets --------------------------------------------------------------------------------------
    def resize(self, size) -> None:
        size = check_size(size)
        if size == self.size:
            return
        usage = (wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.COPY_SRC | wgpu.TextureUsage.TEXTURE_BINDING
                 | wgpu.TextureUsage.COPY_DST)  # (COPY_DST: a test marks the pixels a partial frame keeps)
        self.targets = create_targets(self.device, size, TARGET_FORMATS, usage)
        self.sums = _sum_textures(self.device, size)
        self.tiles = _tile_buffer(self.device, size)
        self.depth_prev = _depth_prev(self.device, size)
        self.size = size
        self.frame = 0
        self._binds = {}
        self._drawn = None

    def _entries(self, pipeline, params, targets, sums, tiles, parity: int, depth_prev=None) -> list[dict]:
        """Frame parity p writes sums[p] and reads sums[1 - p]; the resolve reads sums[p]."""
        def entry(name, resource):
            return {"binding": _B[name], "resource": resource}

        uniform = entry("params", {"buffer": params, "offset": 0, "size": PARAMS_BYTES})
        color = entry("out_color", targets["color"].create_view())
        if pipeline is self.resolver:
            return [uniform, entry("sum_prev", sums[parity].create_view()), color]
        plain = any(pipeline is p for p in self.plains.values())
        scene = [] if plain else self.scene.entries()  # (plain has no scene)
        if pipeline is not self.pipeline and pipeline is not self._twin and not plain:
            scene = self.specialiser.bind_entries(pipeline, scene)
        # (a fused pipeline reads no tiles)
        tile = [] if self._is_fused(pipeline) else [
            entry("tiles" if plain else "listed", {"buffer": tiles, "offset": 0, "size": tiles.size})]
        return [*scene, uniform, color, entry("sum_prev", sums[1 - parity].create_view()),
                entry("sum_next", sums[parity].create_view()),
                entry("out_depth", targets["depth"].create_view()), entry("out_id", targets["ids"].create_view()),
                *tile, *([entry("depth_prev", (depth_prev or self.depth_prev).create_view())]
                         if plain or self._is_fused(pipeline) else [])]  # (render draws its tiles whole)

    def _is_fused(self, pipeline) -> bool:
        return pipeline is not None and (pipeline is self._twin or (
            self.specialiser is not None and self.specialiser.is_fused(pipeline)))

    def _bind_group(self, pipeline):
        key = (self.scene.generation, self.size)
        slot = (id(pipeline), self._parity)
        cached = self._binds.get(slot)
        if cached is None or cached[0] != key or cached[2] is not pipeline:
            group = self.device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=self._entries(
                pipeline, self.params, self.targets, self.sums, self.tiles, self._parity))
            self._binds = {k: v for k, v in self._binds.items() if v[0] == key}
            cached = self._binds[slot] = (key, group, pipeline)
        return cached[1]

    # -- per frame ------------------------------------------------------------------------------------
    def update(self, scene: Scene, selected=frozenset(), camera: Camera | None = None, frame: int = 0,
               partial: bool = True) -> None:
        """Upload the scene (instructions and settings) for sample ``frame`` (0 starts the sum again);
        ``camera`` overrides the scene's own. A first sample after a patched edit, the view unchanged, is
        a partial frame (``partial_frames``; ``partial`` False: not this one)."""
        if not 0 <= frame < MAX_SAMPLES:
            raise ValueError(f"frame must be in [0, {MAX_SAMPLES}), got {frame}")
        program = self.scene.update(scene, selected)
        region = self.scene.last_region
        if self._dirty is not None:
            self._dirty = None if region is None else self._dirty + region
        # (a first sample asked for again of a scene that did not change is drawn whole: what the caller
        # asked, and what a frame's timing measures)
        self._edited = self._edited or self.scene.last_update == "patched"
        self.frame = frame
        params = self._params(scene, camera or scene.camera, program, bool(selected))
        view = _view_of(params)
        self.partial = (partial and self.partial_frames and frame == 0 and not self.counting
                        and self._edited and self._dirty is not None and self._drawn == (self.size, view)
                        and not program.unbounded)
        if self.partial:
            boxes = self._dirty or [(np.full(3, 1e20), np.full(3, -1e20))]  # (none: no pixel redrawn)
            lo, hi = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
            if program.bounds is not None:  # (the field is read only this near the view's box: the march in
                # the box, the shadow within reach of it, the floor's occlusion taps within 3 radii)
                pad = self.view.reach + 3 * self.view.ao_radius + 2e-3 * self.view.size
                lo = np.maximum(lo, self.view.box_lo - pad)
                hi = np.minimum(hi, self.view.box_hi + pad)
            params["dirty_lo"][:3], params["dirty_hi"][:3] = lo, hi
            # (the normal's taps, the shadow ray's start off the surface, the occlusion's taps)
            params["dirty_lo"][3] = self.view.ao_radius + 2e-3 * self.view.reach + 1e-5 * self.view.size
            params["flags"] |= FLAG_PARTIAL
        # a partial frame writes its pixels over the mean the frames before left; a full one the other sum
        self._parity = self._written if self.partial else 1 - self._written
        self._params_now = params
        self.device.queue.write_buffer(self.params, 0, self._params_now)
        if self.specialiser is not None:
            self.specialiser.offer(program)

    def _params(self, scene: Scene, cam: Camera, program, outline: bool) -> np.ndarray:
        w, h = self.size
        forward, right, up = cam.basis()
        r = scene.render
        box = program.bounds
        view = self.view = View.of(scene, cam, box, typical_size(program), shadow_reach(program))
        u = PARAMS.zeros()
        u["eye"][:3], u["eye"][3] = cam.eye(), math.tan(math.radians(cam.fov) / 2)
        u["forward"][:3], u["forward"][3] = forward, w / h
        u["right"][:3], u["up"][:3] = right, up
        u["light_pos"][:3], u["light_pos"][3] = view.light, r.softness
        u["light_color"][:3] = srgb_to_linear(scene.light.color)
        u["bg_top"][:3], u["bg_bottom"][:3] = srgb_to_linear(r.background_top), srgb_to_linear(r.background_bottom)
        u["box_lo"][:3], u["box_hi"][:3] = view.box_lo, view.box_hi
        u["box_hi"][3] = view.size
        u["scale"] = view.grid, view.far, view.reach, view.floor
        u["shade"] = r.exposure, r.ambient, r.ambient_occlusion, view.ao_radius
        u["jitter"][:3] = *sample_offset(self.frame), 0.5
        u["size"], u["max_steps"], u["frame"] = (w, h), r.max_steps, self.frame
        # a plane in a union is the ground where there is one: the floor shows only where it is placed by hand
        floor = scene.floor and (not program.unbounded or r.floor_height is not None)
        u["flags"] = ((FLAG_FLOOR if floor else 0) | (FLAG_SHADOWS if r.shadows else 0)
                      | (FLAG_AO if r.ambient_occlusion > 0 else 0) | (FLAG_OUTLINE if outline else 0)
                      | (FLAG_UNBOUNDED if program.unbounded else 0))
        return u

    def encode(self, encoder: wgpu.GPUCommandEncoder, timestamp_writes=None) -> None:
        """Record the sample into ``encoder`` (after :meth:`update`): every pixel without the scene, then the
        tiles that need it (or both in one fused pass), then, where something is selected, the resolve with
        its outline."""
        self._record(encoder, self.drawing_pipeline(), timestamp_writes)

    def _record(self, encoder: wgpu.GPUCommandEncoder, pipeline, timestamp_writes=None) -> None:
        w, h = self.size
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        groups = (-(-w // WORKGROUP), -(-h // WORKGROUP), 1)
        fused = self._is_fused(pipeline)
        if self.partial:
            encoder.copy_texture_to_texture({"texture": self.targets["depth"]}, {"texture": self.depth_prev},
                                            (w, h, 1))
        if not fused:
            n = _tile_total(self.size)
            encoder.clear_buffer(self.tiles, 0, 4 * (n + 3))  # no tile listed: the flags, count, dispatch x, y
        cp = encoder.begin_compute_pass(**kw)
        if fused:
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, self._bind_group(pipeline))
            cp.dispatch_workgroups(*groups)
        else:
            plain = self.plain_pipeline()
            cp.set_pipeline(plain)
            cp.set_bind_group(0, self._bind_group(plain))
            cp.dispatch_workgroups(*groups)
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, self._bind_group(pipeline))
            cp.dispatch_workgroups_indirect(self.tiles, 4 * (n + 1))
        if self._params_now is None or self._params_now["flags"] & FLAG_OUTLINE:
            cp.set_pipeline(self.resolver)
            cp.set_bind_group(0, self._bind_group(self.resolver))
            cp.dispatch_workgroups(*groups)
        cp.end()
        self._written, self._dirty, self._edited, self._drawn_frame = self._parity, [], False, self.frame
        if self._params_now is not None:
            self._drawn = (self.size, _view_of(self._params_now))

    def plain_pipeline(self):
        """The pipeline of the next frame's pixels without the scene: with the floor's code where it shows."""
        return self.plains[self._params_now is None or bool(self._params_now["flags"] & FLAG_FLOOR)]

    def active_pipeline(self):
        """The pipeline the next frame draws the scene with: the scene's specialised one where it is built
        and faster, else the interpreter."""
        special = self.specialiser.pipeline() if self.specialiser is not None else None
        return special or self.pipeline

    def drawing_pipeline(self, timeout: float | None = 0.0):
        """The active pipeline, or its fused twin where that draws the frame faster (or ``fused`` says).

        Measured per pipeline and frame size (to a factor of 2 in pixels, so that a window dragged to a new
        size does not race at every step), without ``fused``: a frame of the split is drawn and timed
        once; where it takes at most FUSE_SECONDS, the twin is built in the background (only a specialised
        pipeline's: the interpreter's would be compiled here) and raced against it (:meth:`_race_frames`)
        once it is built; ``timeout``: seconds to wait for that build (settle's)."""
        base = self.active_pipeline()
        if self.fused is False or not self.targets:
            return base
        if self.fused:
            return self._twin_of(base, timeout) or base
        key = (id(base), round(math.log2(self.size[0] * self.size[1])))
        state = self._fuses_now.get(key)
        if self.partial and state in (None, "race"):  # (a partial frame is no measure of a whole one)
            return base
        if state is None:
            if len(self._fuses_now) > 64:
                self._fuses_now = {}
            # (timed again where the first draw, which may have compiled, was not far over)
            cheap = base is not self.pipeline and self._draw(base) <= 10 * self.FUSE_SECONDS
            cheap = cheap and self._draw(base) <= self.FUSE_SECONDS
            state = self._fuses_now[key] = "race" if cheap else False
        if state == "race":
            twin = self._twin_of(base, timeout)
            if twin is None:
                return base
            state = self._fuses_now[key] = self._race_frames(base, twin)
        return (self._twin_of(base) if state else None) or base

    def drawn_by(self) -> str:
        """What draws the next frame: 'interp', 'narrow', 'kinds', 'unrolled' or 'straight', with ' fused' where one
        pass does."""
        pipeline = self.drawing_pipeline()
        name = (self.specialiser.variant(pipeline) if self.specialiser is not None else None) or "interp"
        return name + (" fused" if self._is_fused(pipeline) else "")

    def _twin_of(self, pipeline, timeout: float | None = 0.0):
        """The fused twin of ``pipeline``: a specialised pipeline's once it is built (its build started on
        the worker thread; ``timeout`` as Specialiser.twin's); the interpreter's, built here at once."""
        if pipeline is self.pipeline:
            if self._twin is None:
                self._twin = self.device.create_compute_pipeline(layout="auto", compute={
                    "module": self._module, "entry_point": "fused", "constants": self._constants})
            return self._twin
        return self.specialiser.twin(pipeline, build=True, timeout=timeout)

    def settle(self, timeout: float | None = None) -> bool:
        """Wait until the current scene's specialised pipeline, and its fused twin where that is raced, are
        built and measured (what the benchmark does before it times frames; the modeler never waits). True
        if the specialised pipeline draws the next frames."""
        special = self.specialiser is not None and self.specialiser.settle(timeout) is not None
        self.drawing_pipeline(timeout)
        return special

    # the size at which a ready specialised pipeline is timed against the interpreter: small enough to
    # cost a fraction of a frame, large enough to hold the scene's view
    RACE_PIXELS = 160 * 100
    # ... unless one more frame there adds less than this to a timing: then the race is at the frame's own size.
    # On a GPU the small frame is a few microseconds of work under the dispatch's own cost, and the race picked
    # the slower pipeline of the row of 1 in 3 of 8 processes on an H200 (ninth session)
    RACE_WHOLE_SECONDS = 5e-5
    RACE_ROUNDS = 5
    RACE_SECONDS = 0.005  # what each timing of the race should take, by repeating the frame ...
    RACE_REPEAT = 64  # ... at most this many times (one submission)
    # a frame drawn split in at most this long races its fused twin (drawing_pipeline): longer, the pass
    # and the clear that the fused pass saves (tens of microseconds on a GPU) are under 2 % of it
    FUSE_SECONDS = 0.002

    def _race(self, special, base=None) -> bool:
        """Whether ``special`` draws the current scene faster than ``base`` (None: the interpreter): a few
        frames of each at RACE_PIXELS with the current view, interleaved, least wall time to a finished
        frame (:meth:`_faster`), or at the frame's own size where such a frame takes under
        RACE_WHOLE_SECONDS. Each timing draws the frame as many times as fill about RACE_SECONDS in one
        submission, so that on a fast GPU, where one such frame takes microseconds, the frames rather than
        the submit and the wait decide."""
        w, h = self.size
        s = math.sqrt(self.RACE_PIXELS / max(w * h, 1))
        size = (max(1, round(w * s)), max(1, round(h * s)))
        params = self._params_now.copy()
        params["flags"] &= ~np.uint32(FLAG_PARTIAL)

        def timed(draw):
            def seconds(repeat: int) -> float:
                t0 = time.perf_counter()
                draw(repeat)
                return time.perf_counter() - t0
            return seconds
        each = None  # (what one more frame of the base adds, where it was timed at the size raced)
        for whole in (False, True):
            params["size"] = size
            draws = [self._offscreen(p, size, params) for p in (base or self.pipeline, special)]
            for draw in draws:  # both warmed up
                draw()
            if whole or w * h <= size[0] * size[1]:
                break
            each = self._each(timed(draws[0]))[1]
            if each >= self.RACE_WHOLE_SECONDS:
                break
            size, each = (w, h), None
        return self._faster(*map(timed, draws), each=each)

    def _each(self, seconds) -> tuple[float, float]:
        """A frame's timing drawn once (``seconds(repeat)``: submitted and waited for), and what each frame
        more in the same submission adds (that alone where the submit and the wait are most of it)."""
        one = seconds(1)
        if one >= self.RACE_SECONDS:
            return one, one
        return one, max((seconds(8) - one) / 7, one / self.RACE_REPEAT)

    def _faster(self, base, other, each: float | None = None) -> bool:
        """Whether ``other`` draws faster than ``base`` (each a function of a repeat count giving seconds):
        RACE_ROUNDS timings of each, interleaved, each repeating the frame as many times as fill about
        RACE_SECONDS (at most RACE_REPEAT, from what a frame of ``base`` adds: ``each``, else :meth:`_each`),
        least times compared:
        on a shared machine other work only ever adds to a frame, and the median of five still picked the
        slower one under a load of 9 (docs/performance.md)."""
        each = self._each(base)[1] if each is None else each
        repeat = int(min(self.RACE_REPEAT, max(1, self.RACE_SECONDS // max(each, 1e-6))))
        times = [[], []]
        for r in range(self.RACE_ROUNDS):
            for j in (0, 1) if r % 2 else (1, 0):
                times[j].append((base, other)[j](repeat))
        return min(times[1]) < min(times[0])

    def _race_frames(self, split, fused) -> bool:
        """Whether a frame drawn by ``fused`` (one pass) takes less than one drawn by ``split`` (the plain
        pass, the clear of its tiles and the listed tiles), both whole frames of the current scene and
        view at the frame's own size, into the frame's own targets (drawing a frame again leaves them as
        they were: it reads one mean and writes the other). Each timing repeats the frame to about
        RACE_SECONDS in one submission (:meth:`_faster`). Not at RACE_PIXELS: there a frame is a few
        microseconds of GPU work under the dispatches' own latency, which the fused pass saves whatever
        the frame's own size does."""
        self._draw(fused)  # warmed up (split was: it was timed to get here)
        return self._faster(*(functools.partial(self._draw, p) for p in (split, fused)))

    def _draw(self, pipeline, repeat: int = 1) -> float:
        """Seconds to draw the current frame ``repeat`` times with ``pipeline`` (split or fused) in one
        submission, into the frame's own targets, with the submit and the wait."""
        t0 = time.perf_counter()
        enc = self.device.create_command_encoder()
        for _ in range(repeat):
            self._record(enc, pipeline)
        self.device.queue.submit([enc.finish()])
        read_texture(self.device, self.targets["ids"], (0, 0), (1, 1))  # returns once the frames are done
        return time.perf_counter() - t0

    def _warm(self, special) -> None:
        """Draw one pixel with ``special`` (on the builder's thread): a driver may compile at first use."""
        params = PARAMS.zeros()
        params["size"] = (1, 1)
        self._offscreen(special, (1, 1), params)()

    def _offscreen(self, pipeline, size, params):
        """A function that draws a frame of the current scene with ``pipeline`` and ``params`` into targets
        of its own of ``size`` pixels (every tile listed: no plain pass, no resolve), and waits for it."""
        buffer = self.device.create_buffer_with_data(data=params.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
        targets = create_targets(self.device, size, TARGET_FORMATS,
                                 wgpu.TextureUsage.STORAGE_BINDING | wgpu.TextureUsage.COPY_SRC)
        tiles, groups = _tile_buffer(self.device, size, listed=True), _tile_groups(size)
        if self._is_fused(pipeline):  # every pixel
            groups = (-(-size[0] // WORKGROUP), -(-size[1] // WORKGROUP), 1)
        group = self.device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=self._entries(
            pipeline, buffer, targets, _sum_textures(self.device, size), tiles, 0, _depth_prev(self.device, (1, 1))))

        def draw(repeat: int = 1) -> None:
            enc = self.device.create_command_encoder()
            cp = enc.begin_compute_pass()
            cp.set_pipeline(pipeline)
            cp.set_bind_group(0, group)
            for _ in range(repeat):
                cp.dispatch_workgroups(*groups)
            cp.end()
            self.device.queue.submit([enc.finish()])
            read_texture(self.device, targets["ids"], (0, 0), (1, 1))  # returns once the frame is done
        return draw

    def render(self, scene: Scene, size=(640, 480), selected=frozenset(), camera: Camera | None = None,
               samples: int = 1) -> Frame:
        """Render ``scene`` with ``samples`` samples a pixel (the first at its centre) and read back colour,
        depth and ids."""
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
            raise ValueError(f"samples must be a whole number in [1, {MAX_SAMPLES}], got {samples!r:.40}")
        self.resize(size)
        # (partial over a one-sample image only: a partial frame keeps the pixels it does not redraw, and
        # those of a mean of several samples are not what this call's samples give)
        partial = samples == 1 and self._drawn_frame == 0
        for frame in range(samples):
            self.update(scene, selected, camera, frame, partial)
            enc = self.device.create_command_encoder()
            self.encode(enc)
            self.device.queue.submit([enc.finish()])
        return self.read()

    def read(self) -> Frame:
        w, h = self.size
        color = read_texture(self.device, self.targets["color"]).reshape(h, w, 4)
        depth = read_texture(self.device, self.targets["depth"]).view(np.float32).reshape(h, w).copy()
        ids = read_texture(self.device, self.targets["ids"]).view(np.int32).reshape(h, w)
        if not self.counting:
            depth[ids == -1] = np.inf
        return Frame(color, depth, ids)

    def read_pixel(self, name: str, x: int, y: int):
        """One texel of a target (``ids`` or ``depth``) of the last frame: the picking read."""
        texel = read_texture(self.device, self.targets[name], (x, y), (1, 1))
        return texel.view(np.int32 if name == "ids" else np.float32)[0, 0, 0]


def _view_of(params: np.ndarray) -> bytes:
    """RenderParams without what differs between the frames of one view: the sample, and a partial
    frame's box (the bytes that must match for a partial frame to keep the pixels drawn before)."""
    flags = np.uint32(params["flags"] & ~np.uint32(FLAG_PARTIAL))
    return b"".join(flags.tobytes() if name == "flags" else params[name].tobytes()
                    for name in params.dtype.names if name not in ("frame", "jitter", "dirty_lo", "dirty_hi"))


def _depth_prev(device: wgpu.GPUDevice, size) -> wgpu.GPUTexture:
    """The copy of the depth target that a partial frame reads."""
    return device.create_texture(size=(size[0], size[1], 1), format=wgpu.TextureFormat.r32float, label="depth_prev",
                                 usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)


def _sum_textures(device: wgpu.GPUDevice, size) -> tuple[wgpu.GPUTexture, wgpu.GPUTexture]:
    """The two textures that hold the samples' running means, swapping each frame."""
    return tuple(device.create_texture(size=(size[0], size[1], 1), format=wgpu.TextureFormat.rg32uint,
                                       label="sum", usage=wgpu.TextureUsage.STORAGE_BINDING
                                       | wgpu.TextureUsage.TEXTURE_BINDING) for _ in range(2))


def _tile_total(size) -> int:
    """The number of tiles (WORKGROUP pixels square) of ``size``."""
    return -(-size[0] // WORKGROUP) * -(-size[1] // WORKGROUP)


def _tile_groups(size) -> tuple[int, int, int]:
    """The dispatch of render.wgsl's render over every tile of ``size``."""
    n = _tile_total(size)
    return min(n, MAX_GROUPS), -(-n // MAX_GROUPS), 1


def _tile_buffer(device: wgpu.GPUDevice, size, listed: bool = False) -> wgpu.GPUBuffer:
    """render.wgsl's tiles of ``size`` (a flag each, the count listed, the dispatch over them, the list);
    none listed (plain lists them), or with ``listed`` every tile."""
    cols, n = -(-size[0] // WORKGROUP), _tile_total(size)
    y, x = np.divmod(np.arange(n, dtype=np.uint32), np.uint32(cols))
    head = [n, *_tile_groups(size)] if listed else [0, 0, 0, 1]
    data = np.concatenate([np.full(n, int(listed), np.uint32), np.array(head, np.uint32),
                           (x | (y << np.uint32(16))) if listed else 0 * x])
    usage = wgpu.BufferUsage
    return device.create_buffer_with_data(data=data.tobytes(), usage=usage.STORAGE | usage.INDIRECT | usage.COPY_DST
                                          | usage.COPY_SRC)


_renderer: Renderer | None = None


def shared_renderer() -> Renderer:
    global _renderer
    if _renderer is None:
        _renderer = Renderer()
    return _renderer

