"""The modeler driven as a user would: synthetic pointer and key events on an offscreen canvas."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
pytest.importorskip("imgui_bundle")
pytest.importorskip("rendercanvas")

from copper.app import gizmo as G  # noqa: E402
from copper.app.history import History, snapshot  # noqa: E402
from copper.app.orbit_camera import zoom  # noqa: E402
from copper.scene import Camera, Scene, Sphere  # noqa: E402

SIZE = (320, 240)


class Driver:
    """An App on an offscreen canvas plus the user's hand: pointer and key events, one frame each."""

    def __init__(self, tmp: Path):
        from rendercanvas.offscreen import RenderCanvas

        from copper.app.app import App

        self.canvas = RenderCanvas(size=SIZE, update_mode="manual")
        self.app = App(self.canvas, native_dialogs=False, ini_file=False, recovery_path=tmp / "recovery.copper.json")
        self.image = self.frame()

    def frame(self) -> np.ndarray:
        self.canvas._process_events()  # the offscreen canvas does not dispatch events by itself
        self.image = self.canvas.draw()
        return self.image

    def pointer(self, kind: str, x: float, y: float, button: int = 1, modifiers=()) -> None:
        self.canvas.submit_event({"event_type": kind, "x": float(x), "y": float(y), "button": button,
                                  "buttons": () if kind == "pointer_up" else (button,), "modifiers": tuple(modifiers),
                                  "ntouches": 0, "touches": {}, "time_stamp": time.perf_counter()})
        self.frame()

    def click(self, x, y, modifiers=()) -> None:
        self.pointer("pointer_move", x, y)
        self.pointer("pointer_down", x, y, modifiers=modifiers)
        self.pointer("pointer_up", x, y, modifiers=modifiers)

    def drag(self, p0, p1, button: int = 1, steps: int = 3) -> None:
        self.pointer("pointer_move", *p0)
        self.pointer("pointer_down", *p0, button=button)
        for i in range(1, steps + 1):
            t = i / steps
            self.pointer("pointer_move", p0[0] + (p1[0] - p0[0]) * t, p0[1] + (p1[1] - p0[1]) * t, button=button)
        self.pointer("pointer_up", *p1, button=button)

    def key(self, key: str, modifiers=()) -> None:
        for kind in ("key_down", "key_up"):
            self.canvas.submit_event({"event_type": kind, "key": key, "modifiers": tuple(modifiers),
                                      "time_stamp": time.perf_counter()})
        self.frame()

    def ids(self) -> np.ndarray:
        return self.app.renderer.read().ids

    def pixel_of(self, node_id: int) -> tuple[float, float]:
        ys, xs = np.nonzero(self.ids() == node_id)
        i = np.argmin((xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2)  # a pixel near the middle of it
        return xs[i] + 0.5, ys[i] + 0.5

    def origin(self, node) -> np.ndarray:
        return G.node_matrix(node, G.world_matrices(self.app.scene)[node.id])[:3, 3]

    def find_handle(self, node, direction, name: str, radii=range(6, 90, 2)):
        """Hover outwards from the node's origin along the screen image of ``direction`` until ``name``."""
        cam, size = self.app.scene.camera, self.app.logical_size()
        o = self.origin(node)
        ox, oy, _ = cam.project(o, *size)
        ax, ay, _ = cam.project(o + np.asarray(direction, dtype=float), *size)
        d = np.array([ax - ox, ay - oy])
        d /= np.linalg.norm(d)
        for r in radii:
            p = (ox + d[0] * r, oy + d[1] * r)
            self.pointer("pointer_move", *p)
            if self.app.gizmo.hovered() == name:
                return np.array(p), d
        raise AssertionError(f"no {name} handle found")


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("app")
    os.environ["COPPER_CONFIG_DIR"] = str(tmp / "config")
    d = Driver(tmp)
    return d


@pytest.fixture
def user(driver):
    """The shared app, reset to the demo scene with no panels (the viewport fills the canvas)."""
    from copper import demo

    app = driver.app
    if app.export_job is not None:  # left running by a failed test
        app.cancel_export()
        app.wait_export(30)
        driver.frame()
    app.export_dialog = False
    app.scene, app.path, app.selected = demo(), None, set()
    app.history.clear()
    app.saved_state, app.unsaved, app.errors, app.confirm = snapshot(app.scene), False, [], None
    app.offer_recovery = False
    app.gizmo.mode, app.gizmo.world, app.gizmo.snap_on = "translate", True, False
    for k in app.show:
        app.show[k] = False
    app.request_draw(render=True)
    driver.frame()
    return driver


def imgui_windows():
    from imgui_bundle import imgui

    return [w for w in imgui.get_current_context().windows if w.active]


def _biggest_node(user) -> int:
    ids = user.ids()
    vals, counts = np.unique(ids[ids > 0], return_counts=True)
    return int(vals[np.argmax(counts)])


def _select_biggest(user):
    nid = _biggest_node(user)
    user.click(*user.pixel_of(nid))
    assert user.app.selected == {nid}
    return user.app.scene.find(nid)


def test_click_selects_and_empty_space_deselects(user):
    nid = _biggest_node(user)
    user.click(*user.pixel_of(nid))
    assert user.app.selected == {nid}
    here = np.array(user.pixel_of(nid))
    others = [int(v) for v in np.unique(user.ids()) if v > 0 and v != nid]
    other = max(others, key=lambda v: np.linalg.norm(np.array(user.pixel_of(v)) - here))  # away from the gizmo
    user.click(*user.pixel_of(other), modifiers=("Shift",))
    assert user.app.selected == {nid, int(other)}
    # the selection tint shows in the viewport: the node's pixels turn more orange
    ys, xs = np.nonzero(user.ids() == nid)
    user.key("Escape")
    plain = user.image[ys, xs, :3].astype(float).mean(axis=0)
    user.click(*user.pixel_of(nid))
    tinted = user.image[ys, xs, :3].astype(float).mean(axis=0)
    assert np.abs(tinted - plain).sum() > 10
    ys, xs = np.nonzero(user.ids() == 0)  # the floor
    user.click(xs[0] + 0.5, ys[0] + 0.5)
    assert user.app.selected == set()


def test_translate_arrow_follows_cursor_ray(user):
    node = _select_biggest(user)
    before = node.position
    origin = user.origin(node)
    p0, d = user.find_handle(node, (1, 0, 0), "move_x")
    p1 = p0 + d * 40
    cam = user.app.scene.camera.copy() if hasattr(Camera, "copy") else user.app.scene.camera
    expected = G.drag_axis(cam, p0, p1, origin, (1, 0, 0), user.app.logical_size())
    user.drag(p0, p1)
    after = user.app.scene.find(node.id).position
    assert abs(after[0] - before[0] - expected) <= 0.01 * abs(expected)
    assert after[1:] == pytest.approx(before[1:], abs=1e-5)
    assert expected > 0.2
    assert len(user.app.history.undo_stack) == 1  # the whole drag is one step
    # undo and redo restore the exact values
    user.key("z", ("Control",))
    assert user.app.scene.find(node.id).position == before
    user.key("z", ("Control", "Shift"))
    assert user.app.scene.find(node.id).position == after
    user.key("z", ("Control",))
    user.key("y", ("Control",))
    assert user.app.scene.find(node.id).position == after


def test_plane_drag_stays_in_plane(user):
    node = _select_biggest(user)
    before = np.array(node.position)
    p0, d = user.find_handle(node, (1, 0, 1), "move_zx", radii=range(4, 60, 1))
    user.drag(p0, p0 + np.array([25.0, 12.0]))
    after = np.array(user.app.scene.find(node.id).position)
    assert after[1] == pytest.approx(before[1], abs=1e-5)
    assert np.linalg.norm((after - before)[[0, 2]]) > 0.1


def test_rotate_and_scale_change_only_their_part(user):
    node = _select_biggest(user)
    pos, rot, scale = node.position, node.rotation, node.scale
    user.key("e")
    assert user.app.gizmo.mode == "rotate"
    cam, size = user.app.scene.camera, user.app.logical_size()
    ox, oy, _ = cam.project(user.origin(node), *size)
    hit = None
    for r in range(10, 90, 2):  # hover around the origin until a ring of the rotate gizmo lights up
        for a in np.linspace(0, 2 * math.pi, 24, endpoint=False):
            p = (ox + r * math.cos(a), oy + r * math.sin(a))
            user.pointer("pointer_move", *p)
            if user.app.gizmo.hovered().startswith("rotate_") and user.app.gizmo.hovered() != "rotate_screen":
                hit = np.array(p)
                break
        if hit is not None:
            break
    assert hit is not None
    user.drag(hit, hit + np.array([15.0, 15.0]))
    n = user.app.scene.find(node.id)
    assert n.rotation != rot
    assert n.position == pytest.approx(pos, abs=1e-4) and n.scale == pytest.approx(scale)
    rot2 = n.rotation
    user.key("r")
    p0, d = user.find_handle(n, (1, 0, 0), "scale_x")
    user.drag(p0, p0 + d * 30)
    n = user.app.scene.find(node.id)
    assert n.scale > scale * 1.05
    assert n.rotation == pytest.approx(rot2, abs=1e-4) and n.position == pytest.approx(pos, abs=1e-4)


def test_orbit_drag_moves_camera_not_nodes(user):
    ids = user.ids()
    ys, xs = np.nonzero((ids <= 0) & (np.arange(ids.shape[0])[:, None] > 150))  # floor, well below the menu
    state = snapshot(user.app.scene)
    yaw, pitch = user.app.scene.camera.yaw, user.app.scene.camera.pitch
    p0 = np.array([xs[0] + 0.5, ys[0] + 0.5])
    user.drag(p0, p0 + np.array([40.0, 20.0]))
    assert user.app.scene.camera.yaw != yaw and user.app.scene.camera.pitch != pitch
    assert snapshot(user.app.scene) == state and user.app.selected == set()
    target = user.app.scene.camera.target
    user.drag(p0, p0 + np.array([30.0, 0.0]), button=2)  # pan
    assert user.app.scene.camera.target != target
    assert not user.app.history.can_undo()


def test_keys_delete_duplicate_undo(user):
    node = _select_biggest(user)
    count = sum(1 for _ in user.app.scene.nodes())
    user.key("d", ("Control",))
    assert sum(1 for _ in user.app.scene.nodes()) == count + 1
    user.key("Delete")
    assert sum(1 for _ in user.app.scene.nodes()) == count
    user.key("z", ("Control",))
    user.key("z", ("Control",))
    assert sum(1 for _ in user.app.scene.nodes()) == count and user.app.scene.find(node.id) is not None


def test_save_open_and_bad_file(user, tmp_path):
    app = user.app
    app.add_primitive("torus")
    assert app.unsaved and "*" in app.title
    path = tmp_path / "mine.copper.json"
    app.path = path
    user.key("s", ("Control",))
    assert path.is_file() and not app.unsaved and "*" not in app.title and "mine" in app.title
    from copper import load

    assert snapshot(load(path)) == snapshot(app.scene)
    bad = tmp_path / "bad.copper.json"
    bad.write_text('{"format": "copper-scene", "version": 1, "root": {"type": "sphere", "radius": -1}}')
    state = snapshot(app.scene)
    app.show["outliner"] = app.show["inspector"] = True
    assert not app.open_file(bad)
    user.frame()
    user.frame()
    assert app.errors and "bad.copper.json" in app.errors[-1]
    assert snapshot(app.scene) == state and app.path == path
    # the error is drawn: a dialog appears in the middle of the window
    assert np.abs(user.image[110:130, 140:180, :3].astype(int) - 0).sum() > 0
    app.errors.clear()


def test_recovery_file_appears_and_restores(user, tmp_path):
    app = user.app
    app.autosave.interval = 0.0
    app.add_primitive("sphere")
    user.frame()
    assert app.autosave.exists()
    edited = snapshot(app.scene)
    from copper.app.autosave import Autosave

    # the next start finds it and offers it; restoring brings the edited scene back
    app.scene = Scene()
    app.offer_recovery = Autosave(app.autosave.path).exists()
    assert app.offer_recovery
    assert app.restore_recovery()
    assert snapshot(app.scene) == edited
    app.autosave.interval = 60.0
    app.autosave.discard()


def test_panels_edit_one_undo_step(user):
    node = _select_biggest(user)
    app = user.app
    before = node.position
    # a slider drag made of many changes records one step
    for x in (0.1, 0.2, 0.3):
        app.begin_edit("position")
        node.position = (before[0] + x, before[1], before[2])
    app.end_edit()
    assert len(app.history.undo_stack) == 1
    app.undo()
    assert app.scene.find(node.id).position == before


def _pump_export(user, timeout: float = 30.0) -> list[float]:
    """Draw frames (as the window's loop would) until the running export ends; the bar's fractions seen."""
    app, seen = user.app, []
    deadline = time.monotonic() + timeout
    while app.export_job is not None:
        assert time.monotonic() < deadline, "the export did not end in time"
        seen.append(app.export_job.fraction)
        user.frame()
        time.sleep(0.01)
    user.frame()
    return seen


def test_export_writes_mesh_in_background(user, tmp_path):
    import trimesh

    app = user.app
    app.ask_export()
    user.frame()
    assert app.export_dialog and app.export_path.endswith(".glb")
    out = tmp_path / "demo.glb"
    assert app.start_export(out, 32)  # what the dialog's Export button calls
    assert app.exporting()
    user.frame()
    # the progress window is drawn (modal) and the scene can be edited no more meanwhile
    assert app.export_job is None or "Exporting mesh" in [w.name for w in imgui_windows()]
    _pump_export(user)
    assert not app.errors, app.errors
    assert out.is_file() and str(out) in app.status and "triangles" in app.status
    m = trimesh.load(out, force="mesh")
    assert len(m.faces) > 100
    assert not app.export_dialog and not app.exporting()
    assert not list(tmp_path.glob("*.tmp*")) and [p.name for p in tmp_path.iterdir()] == ["demo.glb"]


def test_export_cancel_and_bad_path_leave_no_file(user, tmp_path):
    app = user.app
    out = tmp_path / "cancelled.stl"
    assert app.start_export(out, 256)
    app.cancel_export()
    _pump_export(user)
    assert not out.exists() and not list(tmp_path.iterdir())
    assert app.errors and "cancelled" in app.errors[-1] and "Traceback" not in "".join(app.errors)
    user.frame()  # the error dialog shows it; OK would clear it
    app.errors.clear()
    # a bad extension or folder is refused before any work
    assert not app.start_export(tmp_path / "mesh.xyz", 32)
    assert not app.start_export(tmp_path / "missing" / "mesh.glb", 32)
    assert not app.start_export(tmp_path / "mesh.glb", 8)
    assert len(app.errors) == 3 and not app.exporting() and not list(tmp_path.iterdir())
    app.errors.clear()
    user.frame()


# -- pure math ----------------------------------------------------------------------------------------
def test_drag_math_exact():
    cam = Camera(yaw=30, pitch=25, distance=8)
    size = (400, 300)
    origin = np.array([0.5, 0.0, -0.3])
    start = cam.project(origin, *size)[:2]
    target = origin + np.array([1.2, 0, 0])
    end = cam.project(target, *size)[:2]
    assert G.drag_axis(cam, start, end, origin, (1, 0, 0), size) == pytest.approx(1.2, rel=1e-6)
    target = origin + np.array([0.7, 0, -0.4])
    end = cam.project(target, *size)[:2]
    assert G.drag_plane(cam, start, end, origin, (0, 1, 0), size) == pytest.approx([0.7, 0, -0.4], abs=1e-6)
    q = G.quaternion_from_matrix(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]))
    assert q == pytest.approx((math.sqrt(0.5), 0, 0, math.sqrt(0.5)))


def test_zoom_keeps_point_under_cursor():
    cam = Camera(yaw=10, pitch=20, distance=10)
    eye, d = cam.ray(100, 80, 400, 300)
    point = eye + d * 7.0
    zoom(cam, 2, 100, 80, 400, 300, depth=7.0)
    x, y, _ = cam.project(point, 400, 300)
    assert (x, y) == pytest.approx((100, 80), abs=1e-6)
    assert cam.distance == pytest.approx(10 * 0.85**2)


def test_history_bounded():
    h = History(max_steps=3)
    s = Scene()
    sphere = Sphere()
    s.add(sphere)
    for i in range(5):
        h.begin(s, "r")
        sphere.radius = 1 + i
        h.end(s)
    assert len(h.undo_stack) == 3


# -- the real window ----------------------------------------------------------------------------------
def test_window_under_xvfb(tmp_path):
    if not shutil.which("Xvfb"):
        pytest.skip("Xvfb is not installed")
    display = ":99"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x800x24"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        out = tmp_path / "shot.png"
        env = {**os.environ, "DISPLAY": display, "COPPER_CONFIG_DIR": str(tmp_path / "cfg"),
               "COPPER_RECOVERY_DIR": str(tmp_path / "rec"),
               "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
        code = ("import sys; from copper.app.app import screenshot_run; "
                f"sys.exit(screenshot_run({str(out)!r}, (960, 600)))")
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=90)
        assert r.returncode == 0, r.stderr[-2000:]
        from PIL import Image

        img = np.asarray(Image.open(out).convert("RGB")).astype(int)
        assert img.shape == (600, 960, 3)
        viewport = img[250:450, 350:650]
        panel = img[60:200, 15:200]  # the outliner
        assert viewport.std() > 10 and panel.std() > 10
        assert np.abs(viewport.mean(axis=(0, 1)) - panel.mean(axis=(0, 1))).sum() > 20
        docs = Path(__file__).resolve().parents[1] / "docs"
        if os.environ.get("COPPER_WRITE_SCREENSHOT"):
            docs.mkdir(exist_ok=True)
            shutil.copy(out, docs / "screenshot.png")
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)


def test_slow_frames_drop_resolution_while_dragging_and_come_back_sharp(user):
    """Where a full frame is over budget, a drag renders at a fraction of the size and the release restores it."""
    app = user.app
    full = app.renderer.size
    ids = user.ids()
    ys, xs = np.nonzero((ids <= 0) & (np.arange(ids.shape[0])[:, None] > 150))
    p0 = (xs[0] + 0.5, ys[0] + 0.5)
    app._full_render_ms = 16 * app.FRAME_BUDGET_MS  # as slow as 1280x720 on software Vulkan
    user.pointer("pointer_move", *p0)
    user.pointer("pointer_down", *p0)
    user.pointer("pointer_move", p0[0] + 30, p0[1] + 10)
    assert app.renderer.size == (-(-full[0] // 4), -(-full[1] // 4))
    # picking still reads the right texel of the small image
    assert app.render_pixel(SIZE[0] - 0.5, SIZE[1] - 0.5) == (app.renderer.size[0] - 1, app.renderer.size[1] - 1)
    user.pointer("pointer_up", p0[0] + 30, p0[1] + 10)
    user.frame()
    assert app.renderer.size == full
