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

from app_driver import SIZE  # noqa: E402

from copper.app import gizmo as G  # noqa: E402
from copper.app.history import History, snapshot  # noqa: E402
from copper.app.orbit_camera import zoom  # noqa: E402
from copper.scene import Camera, Scene, Sphere  # noqa: E402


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
    assert user.app.doc.selected == {nid}
    return user.app.doc.scene.find(nid)


def test_click_selects_and_empty_space_deselects(user):
    nid = _biggest_node(user)
    user.click(*user.pixel_of(nid))
    assert user.app.doc.selected == {nid}
    here = np.array(user.pixel_of(nid))
    others = [int(v) for v in np.unique(user.ids()) if v > 0 and v != nid]
    other = max(others, key=lambda v: np.linalg.norm(np.array(user.pixel_of(v)) - here))  # away from the gizmo
    user.click(*user.pixel_of(other), modifiers=("Shift",))
    assert user.app.doc.selected == {nid, int(other)}
    # the selection shows in the viewport as an orange outline along the node's border, inside and out
    from scipy import ndimage

    mask = user.ids() == nid
    user.key("Escape")
    plain = user.image[..., :3].astype(int)
    user.click(*user.pixel_of(nid))
    changed = np.abs(user.image[..., :3].astype(int) - plain).max(axis=-1) > 40
    assert changed[ndimage.binary_dilation(mask) & ~ndimage.binary_erosion(mask)].mean() > 0.5
    inside = ndimage.binary_erosion(mask, iterations=4)
    assert changed[inside].mean() < 0.5  # an outline, not a tint (the gizmo is drawn over the middle)
    ids = user.ids()
    ys, xs = np.nonzero(ids == 0)  # the floor, away from the panels at the sides and the menu at the top
    at = np.argmin(np.hypot(xs - ids.shape[1] / 2, ys - 0.8 * ids.shape[0]))
    user.click(xs[at] + 0.5, ys[at] + 0.5)
    assert user.app.doc.selected == set()


def test_translate_arrow_follows_cursor_ray(user):
    node = _select_biggest(user)
    before = node.position
    origin = user.origin(node)
    p0, d = user.find_handle(node, (1, 0, 0), "move_x")
    p1 = p0 + d * 40
    cam = user.app.doc.scene.camera.copy() if hasattr(Camera, "copy") else user.app.doc.scene.camera
    expected = G.drag_axis(cam, p0, p1, origin, (1, 0, 0), user.app.logical_size())
    user.drag(p0, p1)
    after = user.app.doc.scene.find(node.id).position
    assert abs(after[0] - before[0] - expected) <= 0.01 * abs(expected)
    assert after[1:] == pytest.approx(before[1:], abs=1e-5)
    assert expected > 0.2
    # independently of the gizmo's math: the point of the axis first under the cursor ends under it again
    o, d = cam.ray(*p0, *user.app.logical_size())
    w = o - origin
    b = float(d[0])  # the axis is x: closest points of the ray o + t d and the line origin + s x
    s = (b * (d @ w) - w[0]) / (b * b - 1.0)
    grabbed = origin + np.array([s, 0.0, 0.0]) + (np.array(after) - np.array(before))
    assert np.allclose(cam.project(grabbed, *user.app.logical_size())[:2], p1, atol=0.5)
    assert len(user.app.doc.history.undo_stack) == 1  # the whole drag is one step
    # undo and redo restore the exact values
    user.key("z", ("Control",))
    assert user.app.doc.scene.find(node.id).position == before
    user.key("z", ("Control", "Shift"))
    assert user.app.doc.scene.find(node.id).position == after
    user.key("z", ("Control",))
    user.key("y", ("Control",))
    assert user.app.doc.scene.find(node.id).position == after


def test_plane_drag_stays_in_plane(user):
    node = _select_biggest(user)
    before = np.array(node.position)
    p0, d = user.find_handle(node, (1, 0, 1), "move_zx", radii=range(4, 60, 1))
    user.drag(p0, p0 + np.array([25.0, 12.0]))
    after = np.array(user.app.doc.scene.find(node.id).position)
    assert after[1] == pytest.approx(before[1], abs=1e-5)
    assert np.linalg.norm((after - before)[[0, 2]]) > 0.1


def test_rotate_and_scale_change_only_their_part(user):
    node = _select_biggest(user)
    pos, rot, scale = node.position, node.rotation, node.scale
    user.key("e")
    assert user.app.gizmo.mode == "rotate"
    cam, size = user.app.doc.scene.camera, user.app.logical_size()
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
    n = user.app.doc.scene.find(node.id)
    assert n.rotation != rot
    assert n.position == pytest.approx(pos, abs=1e-4) and n.scale == pytest.approx(scale)
    rot2 = n.rotation
    user.key("r")
    p0, d = user.find_handle(n, (1, 0, 0), "scale_x")
    user.drag(p0, p0 + d * 30)
    n = user.app.doc.scene.find(node.id)
    assert n.scale[0] > scale * 1.05  # the x handle scales along x alone
    assert n.scale[1:] == pytest.approx((scale, scale), rel=1e-6)
    assert n.rotation == pytest.approx(rot2, abs=1e-4) and n.position == pytest.approx(pos, abs=1e-4)


def test_orbit_drag_moves_camera_not_nodes(user):
    ids = user.ids()
    ys, xs = np.nonzero((ids <= 0) & (np.arange(ids.shape[0])[:, None] > 150))  # floor, well below the menu
    state = snapshot(user.app.doc.scene)
    yaw, pitch = user.app.doc.scene.camera.yaw, user.app.doc.scene.camera.pitch
    p0 = np.array([xs[0] + 0.5, ys[0] + 0.5])
    user.drag(p0, p0 + np.array([40.0, 20.0]))
    assert user.app.doc.scene.camera.yaw != yaw and user.app.doc.scene.camera.pitch != pitch
    assert snapshot(user.app.doc.scene) == state and user.app.doc.selected == set()
    target = user.app.doc.scene.camera.target
    user.drag(p0, p0 + np.array([30.0, 0.0]), button=2)  # pan
    assert user.app.doc.scene.camera.target != target
    assert not user.app.doc.history.can_undo()


def test_keys_delete_duplicate_undo(user):
    node = _select_biggest(user)
    count = sum(1 for _ in user.app.doc.scene.nodes())
    user.key("d", ("Control",))
    assert sum(1 for _ in user.app.doc.scene.nodes()) == count + 1
    user.key("Delete")
    assert sum(1 for _ in user.app.doc.scene.nodes()) == count
    user.key("z", ("Control",))
    user.key("z", ("Control",))
    assert sum(1 for _ in user.app.doc.scene.nodes()) == count and user.app.doc.scene.find(node.id) is not None


def test_save_open_and_bad_file(user, tmp_path):
    app = user.app
    app.doc.add_primitive("torus")
    assert app.doc.unsaved and "*" in app.title
    path = tmp_path / "mine.copper.json"
    app.doc.path = path
    user.key("s", ("Control",))
    assert path.is_file() and not app.doc.unsaved and "*" not in app.title and "mine" in app.title
    from copper import load

    assert snapshot(load(path)) == snapshot(app.doc.scene)
    bad = tmp_path / "bad.copper.json"
    bad.write_text('{"format": "copper-scene", "version": 1, "root": {"type": "sphere", "radius": -1}}')
    state = snapshot(app.doc.scene)
    app.show["outliner"] = app.show["inspector"] = True
    assert not app.doc.open_file(bad)
    user.frame()
    user.frame()
    assert app.messages.errors and "bad.copper.json" in app.messages.errors[-1]
    assert snapshot(app.doc.scene) == state and app.doc.path == path
    # the error is drawn: the Error dialog is open, and the middle of the window changes when it closes
    assert "Error" in [w.name.split("##")[0] for w in imgui_windows()]
    shown = user.image[100:140, 120:200, :3].astype(int)
    app.messages.errors.clear()
    user.frame()
    user.frame()
    assert "Error" not in [w.name.split("##")[0] for w in imgui_windows()]
    assert np.abs(user.image[100:140, 120:200, :3].astype(int) - shown).max(axis=-1).mean() > 20


def test_recovery_file_appears_and_restores(user, tmp_path):
    """The recovery file names its process and document; restoring it puts the work back into that document."""
    import json

    from copper.app.autosave import Recovery

    app = user.app
    mine = tmp_path / "a.copper.json"
    assert app.doc.save_file(mine)
    app.doc.autosave.interval = 0.0
    app.doc.add_primitive("sphere")
    user.frame()
    own = app.doc.autosave.path
    assert own.is_file() and str(os.getpid()) in own.name
    record = json.loads(own.read_text())
    assert record["document"] == str(mine.resolve()) and record["pid"] == os.getpid()
    edited = snapshot(app.doc.scene)
    # the file as the next start finds it once this process is gone
    left = tmp_path / "left.json"
    shutil.copy(own, left)
    app.doc.autosave.interval = 60.0
    app.doc.new()  # New removes this window's own recovery file
    assert not own.exists()
    app.restore_recovery(Recovery(left, record["pid"], Path(record["document"]), record["written"]))
    assert snapshot(app.doc.scene) == edited
    assert app.doc.path == mine.resolve() and app.doc.unsaved and app.title == "a.copper.json * - Copper"
    assert "a.copper.json" in app.messages.status
    assert own.is_file() and not left.exists()  # this window's file took the work over
    app.doc.close()
    assert not own.exists()


def test_panels_edit_one_undo_step(user):
    node = _select_biggest(user)
    app = user.app
    before = node.position
    # a slider drag made of many changes records one step
    for x in (0.1, 0.2, 0.3):
        app.doc.begin_edit("position")
        node.position = (before[0] + x, before[1], before[2])
    app.doc.end_edit()
    assert len(app.doc.history.undo_stack) == 1
    app.doc.undo()
    assert app.doc.scene.find(node.id).position == before


def _pump_export(user, timeout: float = 30.0) -> list[float]:
    """Draw frames (as the window's loop would) until the running export ends; the bar's fractions seen."""
    app, seen = user.app, []
    deadline = time.monotonic() + timeout
    while app.export.job is not None:
        assert time.monotonic() < deadline, "the export did not end in time"
        seen.append(app.export.job.fraction)
        user.frame()
        time.sleep(0.01)
    user.frame()
    return seen


def test_export_writes_mesh_in_background(user, tmp_path, monkeypatch):
    import threading

    import trimesh

    from copper import meshing

    app = user.app
    app.export.ask(app.doc.path)
    user.frame()
    assert app.export.dialog and app.export.path.endswith(".glb")
    out = tmp_path / "demo.glb"
    # the job's meshing waits for the test, so the frames below surely fall while it runs
    go, real = threading.Event(), meshing.mesh
    monkeypatch.setattr(meshing, "mesh", lambda *a, **k: go.wait(30) and real(*a, **k))
    assert app.export.start(app.doc.scene, out, 32)  # what the dialog's Export button calls
    assert app.export.running()
    user.frame()
    user.frame()
    # the progress window is drawn (modal) while the job runs
    assert app.export.job is not None and "Exporting mesh" in [w.name for w in imgui_windows()]
    # and the scene can be edited no more meanwhile: Delete and Ctrl+D on a selected node do nothing
    state = snapshot(app.doc.scene)
    app.doc.select(max(n.id for n in app.doc.scene.nodes()))
    user.key("Delete")
    user.key("d", ("Control",))
    assert snapshot(app.doc.scene) == state and not app.doc.history.can_undo()
    go.set()
    _pump_export(user)
    assert not app.messages.errors, app.messages.errors
    assert out.is_file() and str(out) in app.messages.status and "triangles" in app.messages.status
    m = trimesh.load(out, force="mesh")
    assert len(m.faces) > 100
    assert not app.export.dialog and not app.export.running()
    assert not list(tmp_path.glob("*.tmp*")) and [p.name for p in tmp_path.iterdir()] == ["demo.glb"]
    user.key("Delete")  # once it ended, the same key edits again
    assert snapshot(app.doc.scene) != state


def test_export_cancel_and_bad_path_leave_no_file(user, tmp_path):
    app = user.app
    out = tmp_path / "cancelled.stl"
    assert app.export.start(app.doc.scene, out, 256)
    app.export.cancel()
    _pump_export(user)
    assert not out.exists() and not list(tmp_path.iterdir())
    errors = app.messages.errors
    assert errors and "cancelled" in errors[-1] and "Traceback" not in "".join(errors)
    user.frame()  # the error dialog shows it; OK would clear it
    app.messages.errors.clear()
    # a bad extension or folder is refused before any work
    assert not app.export.start(app.doc.scene, tmp_path / "mesh.xyz", 32)
    assert not app.export.start(app.doc.scene, tmp_path / "missing" / "mesh.glb", 32)
    assert not app.export.start(app.doc.scene, tmp_path / "mesh.glb", 8)
    assert len(app.messages.errors) == 3 and not app.export.running() and not list(tmp_path.iterdir())
    app.messages.errors.clear()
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
def test_window_under_xvfb(tmp_path, xvfb_display):
    display = xvfb_display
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


def test_slow_frames_drop_resolution_while_dragging_and_come_back_sharp(user):
    """Where a full frame is over budget, a drag renders at a fraction of the size and the release restores it."""
    app = user.app
    full = app.viewport.renderer.size
    ids = user.ids()
    ys, xs = np.nonzero((ids <= 0) & (np.arange(ids.shape[0])[:, None] > 150))
    p0 = (xs[0] + 0.5, ys[0] + 0.5)
    app.viewport.full_render_ms = 16 * app.viewport.FRAME_BUDGET_MS  # as slow as 1280x720 on software Vulkan
    user.pointer("pointer_move", *p0)
    user.pointer("pointer_down", *p0)
    user.pointer("pointer_move", p0[0] + 30, p0[1] + 10)
    assert app.viewport.renderer.size == (-(-full[0] // 4), -(-full[1] // 4))
    # picking still reads the right texel of the small image
    w, h = app.viewport.renderer.size
    assert app.viewport.render_pixel(SIZE[0] - 0.5, SIZE[1] - 0.5) == (w - 1, h - 1)
    user.pointer("pointer_up", p0[0] + 30, p0[1] + 10)
    user.frame()
    assert app.viewport.renderer.size == full


def test_an_edit_with_the_view_still_stays_sharp_while_its_partial_frames_are_in_budget(user):
    """A gizmo or slider drag moves the scene, not the view: its frames are partial (Renderer.partial), so
    the drag keeps full resolution where they are in budget, however slow a whole frame is."""
    app = user.app
    vp = app.viewport
    full = vp.renderer.size
    vp.FRAME_BUDGET_MS = 1e5  # (a software driver's partial frames, here of a scene of a few cells, are in it)
    vp.full_render_ms = 16 * vp.FRAME_BUDGET_MS
    node = next(c for c in app.doc.scene.root.children if c.name == "Smooth union")  # (inside the scene's box)
    user.frame()
    for i in range(3):
        node.position = (node.position[0] + 0.05, *node.position[1:])
        app.hurry = True  # (as a drag: interacting)
        user.frame()
        assert vp.renderer.partial and vp.renderer.size == full, i
    assert 0 < vp.partial_ms  # measured
    vp.partial_ms = 2 * vp.FRAME_BUDGET_MS  # partial frames over budget too: the drag goes coarse
    assert vp.render_scale(True, True) == 4 and vp.render_scale(True, False) == 4 and vp.render_scale(False) == 1


def test_outliner_draws_only_the_rows_in_view_of_a_large_scene(user, monkeypatch):
    from copper.app.panels import outliner
    from copper.scene import Group, Scene, Sphere

    app = user.app
    scene = Scene(Group(children=[Sphere(0.1, position=(i * 0.3, 0, 0)) for i in range(3000)]
                        + [Group(children=[Sphere(0.1), Sphere(0.2)])]))
    app.doc.start(scene)
    app.show["outliner"] = True
    drawn = []
    real_node = outliner._node
    monkeypatch.setattr(outliner, "_node",
                        lambda doc, rows, node, *a: drawn.append(node.id) or real_node(doc, rows, node, *a))
    user.frame()
    rows = app._outliner_rows
    assert len(rows.rows) == 3003  # every node has its row (the group open) ...
    assert 3 <= len(drawn) < 60 and drawn[0] == scene.root.children[0].id  # ... only those in view are drawn
    listed = rows.rows
    scene.root.children[5].position = (1.0, 2.0, 3.0)  # a field edit keeps the rows
    user.frame()
    assert rows.rows is listed
    rows.toggle(scene.root.children[-1].id)  # folding the group hides its two rows
    scene.root.children.pop(0)
    user.frame()
    assert len(rows.rows) == 3000


def test_a_scene_of_100000_nodes_in_the_modeler(user, monkeypatch):
    """Selection, the inspector, a move, an add and their undo in a scene of 100100 nodes: only the
    outliner's rows in view are drawn, and no frame after the first walks the tree or builds the scene's
    buffers whole (each is patched)."""
    from copper.app import panels
    from copper.app.panels import inspector, outliner
    from copper.gpu import program as gpu_program
    from copper.scene import Group, Scene, Sphere, model

    app = user.app
    scene = Scene(Group(children=[Group(children=[Sphere(0.05, position=(i * 0.2, j * 0.2, i % 2 * 2.0 - 1.0))
                                                  for i in range(1000)])
                                  for j in range(100)]))
    # looking away from it, the floor off: each ray leaves at once, so a frame is the CPU's work (lavapipe
    # draws this scene in view in seconds; what its frame costs is in docs/performance.md)
    scene.floor, scene.camera = False, Camera(target=(0.0, 0.0, 500.0), yaw=180.0, pitch=0.0)
    app.doc.start(scene)
    app.show["outliner"] = app.show["inspector"] = app.show["stats"] = True
    drawn, shown = [], []
    real_node = outliner._node
    monkeypatch.setattr(outliner, "_node",
                        lambda doc, rows, node, *a: drawn.append(node.id) or real_node(doc, rows, node, *a))
    monkeypatch.setattr(panels, "PANELS", tuple((n, (lambda a: shown.append(a.doc.primary()) or inspector.draw(a))
                                                 if n == "inspector" else d) for n, d in panels.PANELS))
    user.frame()  # the first frame builds the rows, the lookups and the buffers
    assert len(app._outliner_rows.rows) == 100100 and 3 <= len(drawn) < 60
    walks, builds = [], []
    real_levels, real_tree = model.levels, gpu_program._Tree
    monkeypatch.setattr(model, "levels", lambda root: walks.append(1) or real_levels(root))
    monkeypatch.setattr(gpu_program, "_Tree", lambda root: builds.append(1) or real_tree(root))
    target = scene.root.children[70].children[500]
    before = target.position
    renderer = app.viewport.renderer
    times, updates = {}, []
    real_update = renderer.update
    monkeypatch.setattr(renderer, "update", lambda *a, **k: (updates.append(time.perf_counter()), real_update(*a, **k),
                                                             updates.append(time.perf_counter()))[1])

    def frame(what, checks=0):
        drawn.clear()
        walks.clear()
        updates.clear()
        t0 = time.perf_counter()
        user.frame()
        times[what] = (time.perf_counter() - t0, updates[1] - updates[0] if updates else 0.0)
        assert len(drawn) < 60 and len(walks) <= checks and not builds, what
        assert renderer.scene.last_update in ("patched", "cached"), what

    app.doc.select(target.id)
    frame("select")
    assert shown[-1] is target and renderer.scene.last_update == "patched"  # the selection flag
    inspector._apply(app.doc, target, "position", [before[0], before[1] + 1.0, before[2]])  # a slider drag
    frame("move")
    app.doc.end_edit()
    frame("still")
    app.doc.undo()
    frame("undo")
    assert target.position == before
    app.doc.redo()
    frame("redo")
    assert target.position == (before[0], before[1] + 1.0, before[2])
    app.doc.select(None)
    # a change of children checks the tree and makes its lookups again (a level at a time, in C passes)
    added = app.doc.add_primitive("sphere", (3.0, 3.0, 0.0))  # at the top level: spliced in
    frame("add")
    assert scene.root.children[-1] is added and renderer.scene.last_grid == "patched"
    app.doc.undo()
    frame("undo add", checks=1)  # (the renderer's Scene.validate)
    assert len(scene.root.children) == 100 and app.doc.scene.find(added.id) is None
    print("frame, of it renderer.update, ms:", {k: (round(a * 1e3), round(b * 1e3)) for k, (a, b) in times.items()})


def test_viewport_accumulates_while_still_and_restarts_on_any_change(user):
    vp = user.app.viewport
    vp.SAMPLES = 4
    try:
        user.app.request_draw(render=True)
        user.frame()
        first, ids = user.image.copy(), user.ids().copy()
        assert vp.samples == 1
        for n in (2, 3, 4, 4):  # still: a sample a frame, then it rests
            user.frame()
            assert vp.samples == n
        assert np.array_equal(user.ids(), ids)  # picking reads the centre sample's ids
        assert np.abs(user.image[..., :3].astype(int) - first[..., :3]).max() > 20  # the edges smoothed
        user.app.doc.scene.camera.yaw += 1.0  # view state: starts again
        user.frame()
        assert vp.samples == 1
        user.frame()
        node = next(n for n in user.app.doc.scene.nodes() if hasattr(n, "roughness"))
        node.roughness = 0.9  # an edit of the scene: starts again
        user.frame()
        assert vp.samples == 1
    finally:
        vp.SAMPLES = 1
