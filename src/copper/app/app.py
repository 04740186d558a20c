"""The modeler: owns the scene, the renderer, the canvas and the GUI, and turns input events into scene edits.

The canvas may be a window (rendercanvas.glfw) or offscreen (rendercanvas.offscreen, for tests): the app
only talks to the canvas's wgpu context and its events. A frame first builds the GUI (so that any edit it
makes shows in this very frame), then renders the viewport where something changed, presents it with a
fullscreen pass and draws ImGui on top.
"""

from __future__ import annotations

import json
import os
import threading
import time
import traceback
from pathlib import Path

import numpy as np
import wgpu
from imgui_bundle import imgui
from wgpu.utils.imgui import ImguiRenderer

from .. import demo
from ..gpu import shaders
from ..gpu.device import device as default_device
from ..gpu.renderer import Renderer
from ..scene import PRIMITIVES, Group, Node, Scene, SceneError, load, save
from ..sdf.bounds import all_shape_bounds, shape_bounds
from . import orbit_camera, panels
from .autosave import Autosave
from .file_browser import MESH_FILTERS, FileBrowser
from .gizmo import Gizmo
from .history import History, snapshot

CLICK_SLOP = 4.0  # pixels a press may wander and still count as a click
MAX_RECENT = 8
EXPORT_RESOLUTION = (16, 1024)  # the resolutions File > Export offers


class ExportJob:
    """One mesh export in a background thread, on a copy of the scene; the app polls it every frame.

    The thread meshes on the shared GPU device while the main thread keeps drawing the GUI (wgpu-native's
    device and queue may be used from several threads); the app does not re-render the viewport meanwhile.
    """

    def __init__(self, scene: Scene, path: Path, resolution: int):
        self.scene, self.path, self.resolution = scene, path, resolution
        self.cancel = threading.Event()
        self.fraction, self.stage = 0.0, "starting"
        self.mesh = None
        self.error: str | None = None
        self.cancelled = False
        self.thread = threading.Thread(target=self._run, name="copper-export", daemon=True)

    def start(self) -> None:
        self.thread.start()

    def done(self) -> bool:
        return not self.thread.is_alive()

    def _progress(self, fraction: float, stage: str) -> None:  # the mesher's callback, in the thread
        self.fraction, self.stage = fraction, stage

    def _run(self) -> None:
        from .. import mesh as meshing

        try:
            m = meshing.mesh(self.scene, self.resolution, progress=self._progress, cancel=self.cancel)
            if self.cancel.is_set():
                raise meshing.MeshCancelled("mesh export cancelled")
            self.stage = "writing"
            meshing.write(m, self.path, meshing.shape_name(self.scene))
            self.mesh = m
            self.fraction = 1.0
        except meshing.MeshCancelled:
            self.cancelled = True
        except (SceneError, ValueError, OSError) as e:
            self.error = str(e)
        except Exception as e:  # a GPU or memory failure must not take the app down: show it
            traceback.print_exc()
            self.error = f"{type(e).__name__}: {e}"


def config_dir() -> Path:
    return Path(os.environ.get("COPPER_CONFIG_DIR") or os.path.join(
        os.environ.get("XDG_CONFIG_HOME") or os.path.expanduser("~/.config"), "copper"))


class App:
    """The interactive modeler on ``canvas``, editing the scene of ``path`` (or the demo)."""

    def __init__(self, canvas, path: str | os.PathLike | None = None, *, device=None,
                 recovery_path: str | os.PathLike | None = None, native_dialogs: bool | None = None,
                 ini_file: bool = True):
        self.canvas = canvas
        self.device = device or default_device()
        self.renderer = Renderer(self.device)
        self.scene: Scene = demo()
        self.path: Path | None = None
        self.selected: set[int] = set()
        self._primary: int | None = None  # the node the gizmo and inspector work on
        self.history = History()
        self.saved_state = snapshot(self.scene)
        self.unsaved = False
        self.errors: list[str] = []
        self.status = ""
        self.confirm: tuple[str, object] | None = None  # (question, action after "discard")
        self.offer_recovery = False
        self.quit_requested = False
        self.show = {"outliner": True, "inspector": True, "settings": False, "stats": True}
        self.recent: list[str] = self._load_recent()
        self.autosave = Autosave(Path(recovery_path) if recovery_path else None)
        self.files = FileBrowser(native=native_dialogs)
        self.gizmo = Gizmo()
        self.stats = {"fps": 0.0, "cpu_ms": 0.0, "gpu_ms": None, "render_ms": 0.0, "frames": 0}
        self._frame_times: list[float] = []
        self._render_dirty = True
        self._drag: dict | None = None
        self._ui_rects: list = []
        self._euler: dict[int, tuple] = {}
        self.last_frame: np.ndarray | None = None
        self.export_dialog = False  # File > Export's window is open
        self.export_path = ""
        self.export_resolution = 128
        self.export_job: ExportJob | None = None

        self._setup_gpu(ini_file)
        if path is not None:
            self.open_file(path)
        if self.autosave.exists():
            self.offer_recovery = True
        self._update_title()

    # -- GPU setup ------------------------------------------------------------------------------------
    def _setup_gpu(self, ini_file: bool) -> None:
        ctx = self.canvas.get_wgpu_context()
        fmt = ctx.get_preferred_format(self.device.adapter)
        # The renderer's colour is already sRGB-encoded and ImGui's colours are too: present without
        # a second encoding.
        fmt = fmt.replace("-srgb", "")
        try:  # COPY_SRC lets the app read back its own composited frame (screenshots)
            ctx.configure(device=self.device, format=fmt,
                          usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
        except Exception:
            ctx.configure(device=self.device, format=fmt)
        self.capture_to: Path | None = None
        self.context = ctx
        module = shaders.module(self.device, "present.wgsl")
        self._present = self.device.create_render_pipeline(
            layout="auto",
            vertex={"module": module, "entry_point": "vs_main", "buffers": []},
            primitive={"topology": wgpu.PrimitiveTopology.triangle_list},
            fragment={"module": module, "entry_point": "fs_main", "targets": [{"format": fmt}]},
        )
        self._present_bind = None
        self._present_key = None
        self._present_params = self.device.create_buffer(
            size=16, usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST)
        self._full_render_ms = 0.0
        self._rendered_scale = 0
        self._last_wheel = -1.0
        self.imgui = ImguiRenderer(self.device, self.canvas, render_target_format=fmt)
        io = imgui.get_io()
        ini = config_dir() / "imgui.ini"
        if ini_file:
            ini.parent.mkdir(parents=True, exist_ok=True)
        io.set_ini_filename(str(ini) if ini_file else None)
        self._timing = None
        if "timestamp-query" in self.device.features:
            qs = self.device.create_query_set(type=wgpu.QueryType.timestamp, count=2)
            buf = self.device.create_buffer(size=16, usage=wgpu.BufferUsage.QUERY_RESOLVE | wgpu.BufferUsage.COPY_SRC)
            self._timing = (qs, buf)
        c = self.canvas
        # Pointer handlers run before ImGui's, and decide by what the last frame drew under the cursor:
        # ImGui's want_capture_mouse lags a frame behind (and ImGuizmo raises it after a hover).
        c.add_event_handler(self._on_pointer_down, "pointer_down", order=-100)
        c.add_event_handler(self._on_pointer_move, "pointer_move", order=-100)
        c.add_event_handler(self._on_pointer_up, "pointer_up", order=-100)
        c.add_event_handler(self._on_wheel, "wheel", order=-100)
        c.add_event_handler(self._on_key, "key_down")
        c.add_event_handler(self._on_resize, "resize")
        c.request_draw(self.draw_frame)

    # -- frames ---------------------------------------------------------------------------------------
    def request_draw(self, render: bool = False) -> None:
        if render:
            self._render_dirty = True
        self.canvas.request_draw()

    def logical_size(self) -> tuple[float, float]:
        w, h = self.canvas.get_logical_size()
        return max(float(w), 1.0), max(float(h), 1.0)

    def draw_frame(self) -> None:
        t0 = time.perf_counter()
        imgui.set_current_context(self.imgui.imgui_context)
        io = self.imgui.backend.io
        ratio = self.canvas.get_pixel_ratio()
        io.display_framebuffer_scale = (ratio, ratio)
        io.display_size = self.logical_size()
        imgui.new_frame()
        try:
            self._gui()
        finally:
            imgui.render()
        draw_data = imgui.get_draw_data()

        physical = tuple(max(1, int(v)) for v in self.canvas.get_physical_size())
        scale = self._render_scale()
        size = tuple(max(1, -(-v // scale)) for v in physical)
        exporting = self.exporting()  # the viewport keeps its last image while an export meshes
        if self.renderer.size != size and not exporting:
            self.renderer.resize(size)
            self._render_dirty = True
        if self._rendered_scale != scale:
            self._render_dirty = True
        enc = self.device.create_command_encoder()
        rendered = self._render_dirty and not exporting
        if rendered:
            self.renderer.update(self.scene, frozenset(self.selected))
            tw = None
            if self._timing:
                tw = {"query_set": self._timing[0], "beginning_of_pass_write_index": 0,
                      "end_of_pass_write_index": 1}
            self.renderer.encode(enc, timestamp_writes=tw)
            self._rendered_scale = scale
            self.device.queue.write_buffer(self._present_params, 0,
                                           np.array([physical[0] / size[0], physical[1] / size[1], 0, 0],
                                                    dtype=np.float32))
            if self._timing:
                enc.resolve_query_set(self._timing[0], 0, 2, self._timing[1], 0)
            self._render_dirty = False
        target = self.context.get_current_texture()
        rp = enc.begin_render_pass(color_attachments=[{
            "view": target.create_view(), "resolve_target": None, "clear_value": (0, 0, 0, 1),
            "load_op": wgpu.LoadOp.clear, "store_op": wgpu.StoreOp.store}])
        rp.set_pipeline(self._present)
        rp.set_bind_group(0, self._present_group())
        rp.draw(3, 1, 0, 0)
        self.imgui.backend.render(draw_data, rp)
        rp.end()
        self.device.queue.submit([enc.finish()])
        if self.capture_to is not None:
            self._capture(target)
        if rendered:
            self._read_gpu_time()
        self._frame_done(t0, rendered)
        if rendered and scale == 1:
            self._full_render_ms = self.stats["cpu_ms"]
        if rendered and scale > 1 and not self.interacting():
            self.request_draw(render=True)  # the interaction is over: draw it sharp

    # Where a full-size frame is slow (software Vulkan, large windows), frames drawn while the user drags
    # or zooms are rendered at 1/2 to 1/4 of the size and scaled up, so the view keeps up with the hand.
    FRAME_BUDGET_MS = 50.0

    def interacting(self) -> bool:
        return self._drag is not None or time.perf_counter() - self._last_wheel < 0.3

    def _render_scale(self) -> int:
        if not self.interacting() or self._full_render_ms <= self.FRAME_BUDGET_MS:
            return 1
        return int(min(4, np.ceil(np.sqrt(self._full_render_ms / self.FRAME_BUDGET_MS))))

    def render_pixel(self, x: float, y: float) -> tuple[int, int]:
        """The renderer's pixel under logical canvas point (x, y), whatever the render scale."""
        w, h = self.renderer.size
        lw, lh = self.logical_size()
        return min(max(int(x / lw * w), 0), w - 1), min(max(int(y / lh * h), 0), h - 1)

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

    def _frame_done(self, t0: float, rendered: bool) -> None:
        now = time.perf_counter()
        self.stats["cpu_ms"] = (now - t0) * 1000
        if rendered:
            self.stats["render_ms"] = self.stats["cpu_ms"]
        self.stats["frames"] += 1
        self._frame_times = [t for t in self._frame_times if now - t < 1.0] + [now]
        self.stats["fps"] = float(len(self._frame_times))
        if self.autosave.tick(self.scene, self.unsaved):
            self.status = f"recovery file written: {self.autosave.path}"
        self._update_title()
        if self.quit_requested:
            self.canvas.close()

    # -- the GUI of one frame ---------------------------------------------------------------------------
    def _gui(self) -> None:
        self._poll_export()
        self.gizmo.begin_frame()
        self._viewport_gizmo()
        panels.draw_all(self)
        self.files.draw()
        # An edit made by a widget or the gizmo closes when nothing holds the mouse any more, so that a
        # whole slider drag or gizmo drag is one undo step.
        if self.history.pending and not imgui.is_any_item_active() and not self.gizmo.is_using():
            self.end_edit()
        self._ui_rects = self._window_rects()

    def _window_rects(self) -> list[tuple[float, float, float, float]]:
        """Screen rectangles (x0, y0, x1, y1) of the panels drawn this frame (the pointer's no-go zones)."""
        rects = []
        for w in imgui.get_current_context().windows:
            # ImGuizmo's begin_frame opens a window of its own, "gizmo", that draws the handles only, and
            # ImGui keeps its implicit "Debug##Default" window open until the frame ends
            if w.name in ("gizmo", "Debug##Default"):
                continue
            if w.active and not w.hidden and not (w.flags & imgui.WindowFlags_.no_inputs):
                rects.append((w.pos.x, w.pos.y, w.pos.x + w.size.x, w.pos.y + w.size.y))
        return rects

    def ui_at(self, x: float, y: float) -> bool:
        """Whether a panel, menu or dialog covers logical pixel (x, y), or a widget holds the mouse."""
        if imgui.get_current_context() is not None and imgui.is_any_item_active():
            return True
        return any(x0 <= x < x1 and y0 <= y < y1 for x0, y0, x1, y1 in self._ui_rects)

    def _viewport_gizmo(self) -> None:
        node = self.primary()
        self.gizmo.shown = node is not None
        if node is None:
            return
        flags = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.no_background
                 | imgui.WindowFlags_.no_inputs | imgui.WindowFlags_.no_saved_settings
                 | imgui.WindowFlags_.no_bring_to_front_on_focus | imgui.WindowFlags_.no_nav
                 | imgui.WindowFlags_.no_focus_on_appearing)
        w, h = self.logical_size()
        imgui.set_next_window_pos((0, 0))
        imgui.set_next_window_size((w, h))
        imgui.begin("##viewport", None, flags)
        self.gizmo.gz.set_drawlist()
        # open the undo step before the gizmo can change anything: whenever the button is down on it
        if imgui.is_mouse_down(0) and (self.gizmo.is_using() or self.gizmo.hovered() != "none"):
            self.begin_edit(f"{self.gizmo.mode} {node.name}")
        try:
            if self.gizmo.manipulate(self.scene, node, (w, h), imgui.get_io().key_ctrl):
                self.begin_edit(f"{self.gizmo.mode} {node.name}")
                self.request_draw(render=True)
        except SceneError as e:
            self.report(str(e))
        imgui.end()

    # -- selection ------------------------------------------------------------------------------------
    def primary(self) -> Node | None:
        """The selected node the gizmo and inspector work on (the last one picked)."""
        ids = ([self._primary] if self._primary in self.selected else []) + sorted(self.selected)
        for nid in ids:
            n = self.scene.find(nid)
            if n is not None and n is not self.scene.root:
                return n
        return None

    def select(self, node_id: int | None, add: bool = False) -> None:
        if not add:
            self.selected = set()
        if node_id is not None and self.scene.find(node_id) is not None:
            if add and node_id in self.selected:
                self.selected.discard(node_id)
            else:
                self.selected.add(node_id)
                self._primary = node_id
        self.request_draw(render=True)

    def pick(self, x: float, y: float, add: bool = False) -> int:
        """Select what is under logical pixel (x, y); empty space and floor deselect. Returns the id read."""
        px, py = self.render_pixel(x, y)
        nid = int(self.renderer.read_pixel("ids", px, py))
        if nid > 0:
            self.select(nid, add)
        elif not add:
            self.select(None)
        return nid

    # -- edits ----------------------------------------------------------------------------------------
    def begin_edit(self, label: str) -> None:
        self.history.begin(self.scene, label)

    def end_edit(self) -> None:
        if self.history.end(self.scene):
            self._changed()

    def edit(self, label: str, fn) -> bool:
        """Run ``fn`` as one undoable edit; a SceneError it raises is reported and undone."""
        before = snapshot(self.scene)
        self.history.end(self.scene)
        self.history.begin(self.scene, label)
        try:
            fn()
            self.scene.validate()
        except SceneError as e:
            self.history.cancel()
            self._replace(self._restore(before))
            self.report(str(e))
            return False
        self.end_edit()
        return True

    def _restore(self, state: str) -> Scene:
        from .history import restore

        return restore(state, self.scene.camera)

    def _changed(self) -> None:
        self.unsaved = snapshot(self.scene) != self.saved_state
        self._update_title()
        self.request_draw(render=True)

    def _replace(self, scene: Scene) -> None:
        self.scene = scene
        self.selected = {i for i in self.selected if scene.find(i) is not None}
        self.request_draw(render=True)

    def report(self, message: str) -> None:
        self.errors.append(message)
        self.status = message
        self.request_draw()

    def undo(self) -> None:
        s = self.history.undo(self.scene)
        if s is not None:
            self._replace(s)
            self._changed()

    def redo(self) -> None:
        s = self.history.redo(self.scene)
        if s is not None:
            self._replace(s)
            self._changed()

    def add_primitive(self, kind: str) -> Node:
        node = PRIMITIVES[kind](position=tuple(self.scene.camera.target)) if kind != "group" else None
        if node is None:
            return self.group_selection()
        self.edit(f"add {kind}", lambda: self.scene.add(node, self._insert_parent()))
        self.select(node.id)
        return node

    def _insert_parent(self) -> Group:
        n = self.primary()
        return n if isinstance(n, Group) else (self.scene.parent_of(n) if n is not None else None) or self.scene.root

    def group_selection(self) -> Group:
        """A new group holding the selected nodes of one parent (or an empty group)."""
        group = Group(name=None)
        nodes = [self.scene.find(i) for i in self.selected]
        nodes = [n for n in nodes if n is not None and n is not self.scene.root]
        parents = {id(self.scene.parent_of(n)) for n in nodes}

        def do():
            if nodes and len(parents) == 1:
                parent = self.scene.parent_of(nodes[0])
                index = min(parent.children.index(n) for n in nodes)
                for n in nodes:
                    self.scene.remove(n)
                    group.add(n)
                self.scene.add(group, parent, index)
            else:
                self.scene.add(group, self._insert_parent())

        self.edit("group", do)
        self.select(group.id)
        return group

    def delete_selected(self) -> None:
        nodes = [self.scene.find(i) for i in self.selected]
        nodes = [n for n in nodes if n is not None and n is not self.scene.root]
        if not nodes:
            return

        def do():
            for n in nodes:
                if self.scene.parent_of(n) is not None:
                    self.scene.remove(n)

        self.edit("delete", do)
        self.select(None)

    def duplicate_selected(self) -> None:
        nodes = [self.scene.find(i) for i in self.selected]
        nodes = [n for n in nodes if n is not None and n is not self.scene.root]
        copies = []

        def do():
            for n in nodes:
                parent = self.scene.parent_of(n)
                dup = n.copy()
                self.scene.add(dup, parent, parent.children.index(n) + 1)
                copies.append(dup)

        if nodes and self.edit("duplicate", do):
            self.selected = {c.id for c in copies}
            self.request_draw(render=True)

    def move_node(self, node: Node, parent: Group, index: int | None) -> None:
        """Move ``node`` under ``parent`` at ``index`` (refused into itself or its own descendants)."""
        if any(n is parent for n in node.walk()):
            self.report(f"cannot move '{node.name}' into itself")
            return

        def do():
            old = self.scene.parent_of(node)
            i = index
            if old is parent and i is not None and old.children.index(node) < i:
                i -= 1
            self.scene.remove(node)
            parent.add(node, i)

        self.edit(f"move {node.name}", do)

    # -- camera ---------------------------------------------------------------------------------------
    def frame_selection(self) -> None:
        boxes = all_shape_bounds(self.scene)
        chosen = [boxes.get(i) for i in self.selected] if self.selected else [shape_bounds(self.scene)]
        chosen = [b for b in chosen if b is not None]
        if not chosen:
            return
        lo = np.min([b[0] for b in chosen], axis=0)
        hi = np.max([b[1] for b in chosen], axis=0)
        w, h = self.logical_size()
        orbit_camera.frame(self.scene.camera, lo, hi, w / h)
        self.request_draw(render=True)

    def reset_view(self) -> None:
        from ..scene import Camera

        fov = self.scene.camera.fov
        self.scene.camera = Camera(fov=fov)
        self.request_draw(render=True)

    def view_preset(self, name: str) -> None:
        orbit_camera.preset(self.scene.camera, name)
        self.request_draw(render=True)

    # -- files ----------------------------------------------------------------------------------------
    def _load_recent(self) -> list[str]:
        try:
            data = json.loads((config_dir() / "recent.json").read_text())
            return [str(p) for p in data if isinstance(p, str)][:MAX_RECENT]
        except (OSError, ValueError):
            return []

    def _remember(self, path: Path) -> None:
        p = str(path.resolve())
        self.recent = [p] + [r for r in self.recent if r != p][: MAX_RECENT - 1]
        try:
            config_dir().mkdir(parents=True, exist_ok=True)
            (config_dir() / "recent.json").write_text(json.dumps(self.recent))
        except OSError:
            pass

    def open_file(self, path: str | os.PathLike) -> bool:
        """Load ``path``; on failure report it and keep the current scene."""
        path = Path(path)
        try:
            scene = load(path)
        except (SceneError, OSError, ValueError) as e:
            self.report(f"cannot open {path}: {e}" if str(path) not in str(e) else str(e))
            return False
        self.scene, self.path, self.selected = scene, path, set()
        self.history.clear()
        self.saved_state = snapshot(scene)
        self.unsaved = False
        self._remember(path)
        self.status = f"opened {path}"
        self._update_title()
        self.request_draw(render=True)
        return True

    def save_file(self, path: str | os.PathLike | None = None) -> bool:
        """Save to ``path`` (default: the current file; none yet asks for one)."""
        if path is None and self.path is None:
            self.save_as()
            return False
        path = Path(path) if path is not None else self.path
        try:
            save(self.scene, path)
        except (SceneError, OSError, ValueError) as e:
            self.report(f"cannot save {path}: {e}" if str(path) not in str(e) else str(e))
            return False
        self.path = path
        self.saved_state = snapshot(self.scene)
        self.unsaved = False
        self.autosave.discard()
        self._remember(path)
        self.status = f"saved {path}"
        self._update_title()
        self.request_draw()
        return True

    def save_as(self) -> None:
        self.files.open("Save scene as", self.save_file, saving=True,
                        start=self.path or Path.cwd() / "untitled.copper.json")

    # -- mesh export ------------------------------------------------------------------------------------
    def ask_export(self) -> None:
        """File > Export...: open the export window (a path and a resolution)."""
        if not self.export_path:
            stem = self.path.name.split(".")[0] if self.path else "untitled"
            folder = self.path.parent if self.path else Path.cwd()
            self.export_path = str(folder / f"{stem}.glb")
        self.export_dialog = True
        self.request_draw()

    def browse_export(self) -> None:
        """The export window's Browse button: the Save As file dialog, for mesh files."""
        def chosen(path: str) -> None:
            from ..mesh import FORMATS

            if Path(path).suffix.lower() not in FORMATS:  # a desktop dialog may leave the extension off
                path += ".glb"
            self.export_path = path
            self.export_dialog = True
            self.request_draw()

        self.files.open("Export mesh as", chosen, saving=True, start=self.export_path or None, filters=MESH_FILTERS)

    def exporting(self) -> bool:
        return self.export_job is not None

    def start_export(self, path: str | os.PathLike | None = None, resolution: int | None = None) -> bool:
        """Mesh the scene at ``resolution`` and write ``path`` in the background (the Export button).

        Returns whether the export started; a bad path or resolution is reported at once. The frames that
        follow show its progress; when it ends the status line tells where the mesh went, or the error
        dialog why not.
        """
        if self.export_job is not None:
            self.report("an export is already running")
            return False
        path = Path(os.path.expanduser(str(self.export_path if path is None else path)))
        resolution = self.export_resolution if resolution is None else resolution
        lo, hi = EXPORT_RESOLUTION
        try:
            if not isinstance(resolution, int) or not lo <= resolution <= hi:
                raise ValueError(f"resolution must be a whole number from {lo} to {hi}, not {resolution!r}")
            from ..mesh import check_path
            from ..scene.files import dumps, parse_json

            check_path(path)
            scene = parse_json(dumps(self.scene))  # the export's own copy: edits meanwhile cannot race it
        except (SceneError, ValueError, OSError) as e:
            self.report(f"cannot export {path}: {e}" if str(path) not in str(e) else str(e))
            return False
        self.export_path, self.export_resolution = str(path), resolution
        self.export_job = ExportJob(scene, path, resolution)
        self.export_job.start()
        self.status = f"exporting {path.name}..."
        self.request_draw()
        return True

    def cancel_export(self) -> None:
        """The progress window's Cancel button: the mesher stops at its next step and writes nothing."""
        if self.export_job is not None:
            self.export_job.cancel.set()
            self.export_job.stage = "cancelling"
            self.request_draw()

    def _poll_export(self) -> None:
        """Each frame: while an export runs, ask for the next frame (so its bar moves); when it ends, report it."""
        job = self.export_job
        if job is None:
            return
        if not job.done():
            self.request_draw()
            return
        self.export_job = None
        if job.mesh is not None:
            m = job.mesh
            self.status = f"exported {job.path}: {len(m.vertices):,} vertices, {len(m.faces):,} triangles"
            self.export_dialog = False
        elif job.cancelled:
            self.report(f"export cancelled: nothing was written to {job.path}")
        else:
            self.report(f"cannot export {job.path}: {job.error}" if str(job.path) not in str(job.error)
                        else str(job.error))
        self.request_draw(render=True)  # the viewport catches up with any change it skipped

    def wait_export(self, timeout: float | None = None) -> bool:
        """Block until the running export ends (scripts and tests); whether it has."""
        job = self.export_job
        if job is not None:
            job.thread.join(timeout)
        return job is None or job.done()

    def ask_open(self) -> None:
        self._unless_unsaved("Open another file?", lambda: self.files.open(
            "Open scene", self.open_file, start=self.path.parent if self.path else None))

    def open_recent(self, path: str) -> None:
        self._unless_unsaved("Open another file?", lambda: self.open_file(path))

    def new_scene(self) -> None:
        def do():
            self.scene, self.path, self.selected = Scene(), None, set()
            self.history.clear()
            self.saved_state = snapshot(self.scene)
            self.unsaved = False
            self.autosave.discard()
            self.request_draw(render=True)

        self._unless_unsaved("Start a new scene?", do)

    def quit(self) -> None:
        def do():
            self.cancel_export()
            self.autosave.discard()
            self.quit_requested = True
            self.request_draw()

        self._unless_unsaved("Quit Copper?", do)

    def _unless_unsaved(self, question: str, action) -> None:
        if self.unsaved:
            self.confirm = (question, action)
            self.request_draw()
        else:
            action()

    def restore_recovery(self) -> bool:
        try:
            scene = self.autosave.load()
        except (SceneError, OSError) as e:
            self.report(f"cannot restore the recovery file: {e}")
            return False
        self.begin_edit("restore")
        self.scene = scene
        self.end_edit()
        self.offer_recovery = False
        self.unsaved = True
        self.request_draw(render=True)
        return True

    def _update_title(self) -> None:
        name = self.path.name if self.path else "untitled"
        title = f"{name}{' *' if self.unsaved else ''} - Copper"
        if title != getattr(self, "_title", None):
            self._title = title
            self.canvas.set_title(title)

    @property
    def title(self) -> str:
        return self._title

    # -- events ---------------------------------------------------------------------------------------
    def _on_resize(self, event) -> None:
        self.request_draw(render=True)

    def _on_pointer_down(self, event) -> None:
        x, y, button = event["x"], event["y"], event["button"]
        if self.ui_at(x, y) or self.errors or self.confirm or self.offer_recovery or self.exporting():
            self._drag = None
            return
        if button == 1 and (self.gizmo.hovered() != "none" or self.gizmo.is_using()):
            self._drag = {"gizmo": True}
        else:
            self._drag = {"button": button, "start": (x, y), "last": (x, y), "moved": False,
                          "shift": "Shift" in event.get("modifiers", ())}
        self.request_draw()

    def _on_pointer_move(self, event) -> None:
        d = self._drag
        x, y = event["x"], event["y"]
        if d and "button" in d:
            sx, sy = d["start"]
            if not d["moved"] and abs(x - sx) + abs(y - sy) > CLICK_SLOP:
                d["moved"] = True
            if d["moved"]:
                lx, ly = d["last"]
                cam = self.scene.camera
                try:
                    if d["button"] == 1:
                        orbit_camera.orbit(cam, x - lx, y - ly)
                    elif d["button"] in (2, 3):
                        orbit_camera.pan(cam, x - lx, y - ly, self.logical_size()[1])
                except SceneError:
                    pass
                d["last"] = (x, y)
                self._render_dirty = True
        self.request_draw()

    def _on_pointer_up(self, event) -> None:
        d, self._drag = self._drag, None
        if d and "button" in d and d["button"] == 1 and not d["moved"]:
            self.pick(event["x"], event["y"], d["shift"])
        self.request_draw()

    def _on_wheel(self, event) -> None:
        self._last_wheel = time.perf_counter()
        x, y = event["x"], event["y"]
        if self.gizmo.is_using() or self.ui_at(x, y) or self.exporting():
            return
        w, h = self.logical_size()
        depth = None
        if self.renderer.size[0]:
            px, py = self.render_pixel(x, y)
            if int(self.renderer.read_pixel("ids", px, py)) >= 0:
                depth = float(self.renderer.read_pixel("depth", px, py))
        try:
            orbit_camera.zoom(self.scene.camera, -event["dy"] / 100.0, x, y, w, h, depth)
        except SceneError:
            pass
        self.request_draw(render=True)

    def _on_key(self, event) -> None:
        key = event["key"]
        mods = set(event.get("modifiers", ()))
        ctrl, shift = "Control" in mods or "Meta" in mods, "Shift" in mods
        k = key.lower() if len(key) == 1 else key
        if self.exporting():  # the progress window is modal: Escape cancels, nothing else edits meanwhile
            if k == "Escape":
                self.cancel_export()
            self.request_draw()
            return
        if ctrl:
            actions = {
                "z": self.redo if shift else self.undo, "y": self.redo, "d": self.duplicate_selected,
                "s": self.save_as if shift else self.save_file, "o": self.ask_open, "n": self.new_scene,
                "q": self.quit,
            }
            if k in actions:
                actions[k]()
        elif k in ("Delete", "Backspace"):
            self.delete_selected()
        elif k in ("w", "e", "r"):
            self.gizmo.mode = {"w": "translate", "e": "rotate", "r": "scale"}[k]
        elif k == "f":
            self.frame_selection()
        elif k == "Home":
            self.reset_view()
        elif k == "Escape":
            self.select(None)
        elif k in ("1", "3", "7"):
            self.view_preset({"1": "front", "3": "right", "7": "top"}[k])
        self.request_draw()


def run_app(path: str | None = None) -> int:
    """Open the modeler window on ``path`` (or the demo scene) and run until it closes; the exit code."""
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    from rendercanvas.glfw import RenderCanvas, loop

    canvas = RenderCanvas(title="Copper", size=(1280, 800), update_mode="ondemand", max_fps=60)
    app = App(canvas, path)
    _ask_before_closing(canvas, app)
    loop.run()
    return 0


def _ask_before_closing(canvas, app: App) -> None:
    """The window's close button asks first while there are unsaved changes."""
    import glfw

    window = getattr(canvas, "_window", None)
    if window is None:
        return

    def on_close(win):
        if app.unsaved and not app.quit_requested:
            glfw.set_window_should_close(win, False)
            app.quit()

    glfw.set_window_close_callback(window, on_close)


def screenshot_run(out: str, size=(1280, 800), frames: int = 4) -> int:
    """Open the real window on the demo, select an object, show every panel and save the frame to ``out``."""
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    from rendercanvas.glfw import RenderCanvas, loop

    canvas = RenderCanvas(title="Copper", size=size, update_mode="continuous", max_fps=30)
    app = App(canvas, ini_file=False)
    app.offer_recovery = False
    for k in app.show:
        app.show[k] = True
    box = next(n for n in app.scene.nodes() if n.kind == "roundbox")
    app.select(box.id)
    count = {"n": 0}
    deadline = time.monotonic() + 60.0

    def after_draw(event=None):
        # closing from inside the draw would leave rendercanvas a draw with no function: close after it
        count["n"] += 1
        if time.monotonic() > deadline:  # never hang a test on a window that does not draw
            loop.call_soon(canvas.close)
        if count["n"] == frames:
            app.capture_to = Path(out)
        elif count["n"] > frames and app.capture_to is None:
            loop.call_soon(canvas.close)

    canvas.add_event_handler(after_draw, "before_draw")
    loop.run()
    return 0 if Path(out).is_file() else 1
