"""One benchmark run: every scene x N x floor x shadows x mode, timed on the same device in one process."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from ..gpu.device import describe
from ..gpu.device import device as default_device
from ..gpu.renderer import Renderer
from . import scenes
from .edits import drag_latency, drag_out_latency, edit_latency, orbit_latency
from .modes import MODES, SEED_MODES, CopperMode, make
from .timing import has_timestamps, time_frames

DEFAULT_N = (20, 50, 100, 200, 1000, 5000, 10000)


@dataclass
class Config:
    """What to run. ``size`` is (width, height) in pixels; ``seed_max_n`` caps the seed modes' N."""

    scenes: tuple[str, ...] = ("row", "mixed", "clustered")
    ns: tuple[int, ...] = DEFAULT_N
    modes: tuple[str, ...] = MODES
    floors: tuple[bool, ...] = (False, True)
    shadows: tuple[bool, ...] = (True,)
    frames: int = 50
    size: tuple[int, int] = (1920, 1080)
    seed_max_n: int = 1000
    timing: str | None = None  # 'timestamp', 'wall', or None: timestamps where the device has them
    edits: bool = True
    edit_reps: int = 5
    count: bool = True  # evaluations per pixel (Copper's modes: one frame of a counting build)
    extra: dict = field(default_factory=dict)

    def check(self) -> Config:
        for s in self.scenes:
            if s not in scenes.SCENES:
                raise ValueError(f"unknown scene {s!r}; one of {', '.join(scenes.SCENES)}")
        for m in self.modes:
            if m not in MODES:
                raise ValueError(f"unknown mode {m!r}; one of {', '.join(MODES)}")
        if any(n < 1 for n in self.ns):
            raise ValueError(f"every N must be at least 1, got {', '.join(map(str, self.ns))}")
        if self.frames < 1:
            raise ValueError(f"frames must be at least 1, got {self.frames}")
        if self.timing not in (None, "timestamp", "wall"):
            raise ValueError(f"timing must be 'timestamp' or 'wall', got {self.timing!r}")
        return self


def header(config: Config, device=None) -> dict:
    """What the rows were measured on and how."""
    device = device or default_device()
    method = config.timing or ("timestamp" if has_timestamps(device) else "wall")
    if method == "timestamp" and not has_timestamps(device):
        raise ValueError("this adapter has no 'timestamp-query' feature; use wall timing")
    return {"device": describe(), "timing": method, "size": list(config.size), "frames": config.frames}


def run(config: Config, device=None, progress: Callable[[str], None] | None = None,
        info: dict | None = None) -> Iterator[dict]:
    """Yield one row (a dict) per scene, N, floor, shadows and mode, as each is measured.

    ``info``, where given, receives ``pipeline_s``: the one-off pipeline creation of Copper's modes.
    """
    config.check()
    device = device or default_device()
    method = header(config, device)["timing"]
    modes = {name: make(name, device) for name in config.modes}
    counters: dict[str, Renderer] = {}
    if info is not None:
        info["pipeline_s"] = {name: m.pipeline_s for name, m in modes.items() if m.pipeline_s is not None}
    size = tuple(config.size)
    for kind in config.scenes:
        for floor in config.floors:
            for shadows in config.shadows:
                for n in config.ns:
                    scene = scenes.build(kind, n, floor, size)
                    scene.render.shadows = shadows
                    prims = scenes.primitive_count(scene)
                    for name, mode in modes.items():
                        row = {"scene": kind, "n": prims, "floor": floor, "shadows": shadows, "mode": name,
                               "size": f"{size[0]}x{size[1]}", "frames": config.frames, "timing": method,
                               "median_ms": None, "p95_ms": None, "wall_median_ms": None, "fps": None, "build_s": None,
                               "edit_move_ms": None, "edit_add_ms": None, "edit_delete_ms": None,
                               "rebuild_ms": None, "edit_partial": None, "drag_ms": None, "drag_max_ms": None,
                               "drag_out_ms": None, "drag_out_max_ms": None,
                               "still_ms": None, "orbit_ms": None,
                               "evals_per_px": None, "pipeline": None, "skipped": None}
                        if name in SEED_MODES and n > config.seed_max_n:
                            row["skipped"] = f"seed modes capped at N <= {config.seed_max_n} (--seed-max-n)"
                            yield row
                            continue
                        if name in SEED_MODES and not shadows:
                            row["skipped"] = "the original always draws shadows"
                            yield row
                            continue
                        if progress:
                            progress(f"{kind} n={prims} floor {'on' if floor else 'off'} {name}")
                        row["build_s"] = mode.prepare(scene, size)
                        if isinstance(mode, CopperMode) and mode.renderer.specialiser is not None:
                            row["pipeline"] = mode.renderer.drawn_by()  # (' fused': in one pass)
                        times = time_frames(device, mode.encode, config.frames, method)
                        row["median_ms"], row["p95_ms"] = times.median, times.p95
                        row["wall_median_ms"], row["timing"] = times.wall_median, times.method
                        row["fps"] = 1e3 / times.median if times.median > 0 else None
                        if config.edits and name == "copper" and isinstance(mode, CopperMode):
                            e = edit_latency(mode.renderer, scene, reps=min(config.edit_reps, config.frames))
                            row["edit_move_ms"], row["edit_add_ms"] = e["move"], e["add"]
                            row["edit_delete_ms"], row["rebuild_ms"] = e["delete"], e["rebuild"]
                            row["edit_partial"] = e["partial"]
                            d = drag_latency(mode.renderer, scene, frames=max(5, min(config.frames, 30)))
                            row["drag_ms"], row["drag_max_ms"] = d["drag"], d["drag_max"]
                            d = drag_out_latency(mode.renderer, scene, frames=max(5, min(config.frames, 10)))
                            row["drag_out_ms"], row["drag_out_max_ms"] = d["drag_out"], d["drag_out_max"]
                            o = orbit_latency(mode.renderer, scene, frames=max(2, min(config.frames, 20)))
                            row["still_ms"], row["orbit_ms"] = o["still"], o["orbit"]
                        if config.count and isinstance(mode, CopperMode):
                            row["evals_per_px"] = evaluations_per_pixel(counters, mode, scene, size)
                        yield row


def evaluations_per_pixel(counters: dict, mode: CopperMode, scene, size) -> float:
    """The mean number of primitives a pixel of ``mode`` evaluates in one frame of ``scene``."""
    if mode.name not in counters:
        counters[mode.name] = Renderer(mode.renderer.device, accelerate=mode.renderer.scene.cull, count=True)
    return float(counters[mode.name].render(scene, size).depth.mean())
