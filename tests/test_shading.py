"""Shading: materials through the fold, accumulation that converges, rendering at any scale."""

import numpy as np
import pytest

import copper
from copper.gpu.field import FieldEvaluator
from copper.gpu.renderer import Renderer, sample_offset
from copper.scene import Camera, Group, Scene


def _blend_pair(k=1.0):
    a = copper.sphere(1, position=(-0.8, 0, 0), roughness=0.1, metalness=1.0, emission=0.0, color=(1, 0, 0))
    b = copper.sphere(1, position=(0.8, 0, 0), roughness=0.9, metalness=0.0, emission=2.0, color=(0, 0, 1))
    return Scene(Group(children=[a, b.smooth(k)]))


def test_materials_blend_across_a_smooth_join_as_the_colour_does():
    scene = _blend_pair()
    pts = np.array([[x, 0.0, 0.0] for x in np.linspace(-1.5, 1.5, 13)])
    ev = FieldEvaluator()
    _, rgb, _ = ev.evaluate(scene, pts)
    mat = ev.materials(None, pts)
    w = rgb[:, 2]  # the weight of b, as the colour blend shows it (red -> blue)
    assert w.min() < 0.01 and w.max() > 0.99 and ((w > 0.2) & (w < 0.8)).any()
    # packed 8 bits a channel in the stack for roughness and metalness, a half float for emission
    assert np.allclose(mat[:, 0], 0.1 + 0.8 * w, atol=4 / 255)
    assert np.allclose(mat[:, 1], 1.0 - w, atol=4 / 255)
    assert np.allclose(mat[:, 2], 2.0 * w, atol=2e-2)


def test_materials_are_saved_and_loaded(tmp_path):
    scene = _blend_pair()
    path = copper.save(scene, tmp_path / "m.copper.json")
    back = copper.load(path)
    a, b = back.root.children
    assert (a.roughness, a.metalness, a.emission) == (0.1, 1.0, 0.0)
    assert (b.roughness, b.metalness, b.emission) == (0.9, 0.0, 2.0)
    with pytest.raises(copper.SceneError, match="roughness"):
        a.roughness = 1.5


def test_materials_change_the_shading():
    cam = Camera(yaw=0, pitch=0, distance=6, fov=40)
    images = {}
    for name, kw in {"matte": {"roughness": 1.0}, "shiny": {"roughness": 0.15},
                     "metal": {"roughness": 0.3, "metalness": 1.0},
                     "glow": {"roughness": 1.0, "emission": 3.0}}.items():
        s = Scene(Group(children=[copper.sphere(1, color=(0.8, 0.3, 0.2), **kw)]), floor=False, camera=cam)
        s.light.position = (2.0, 3.0, 5.0)
        f = copper.render(s, (64, 64), frame=True)
        images[name] = f.color[..., :3].astype(int)
        mask = f.ids > 0
    # a polished surface has a bright, small highlight that a matte one lacks
    assert images["shiny"][mask].max() > images["matte"][mask].max() + 30
    # emission brightens everything it covers
    assert (images["glow"][mask].sum(axis=1) >= images["matte"][mask].sum(axis=1)).all()
    assert images["glow"][mask].mean() > images["matte"][mask].mean() + 30
    # a metal's colour tints its reflections, and it has no diffuse part: it differs everywhere
    assert np.abs(images["metal"][mask] - images["matte"][mask]).mean() > 10


def _demo_small():
    scene = copper.demo()
    return scene, (96, 54)


def test_accumulated_samples_converge_to_the_reference():
    """Issue 13's measure at a small size: 16 and 64 frames against 256 samples a pixel. What stays apart
    is silhouettes, whose share of the pixels grows as the image shrinks: at 96x54 they are 1.3 % of it,
    at 640x360 a sixth of that (benchmarks/convergence.py measures it there, docs/shading.md)."""
    scene, size = _demo_small()
    r = Renderer()
    r.resize(size)
    shots = {}
    first = None
    for frame in range(256):
        r.update(scene, camera=None, frame=frame)
        enc = r.device.create_command_encoder()
        r.encode(enc)
        r.device.queue.submit([enc.finish()])
        if frame + 1 in (1, 16, 64, 256):
            f = r.read()
            shots[frame + 1] = f.color[..., :3].astype(int)
            if first is None:
                first = f
            else:  # depth and ids stay those of the pixel centre
                assert np.array_equal(f.ids, first.ids) and np.array_equal(f.depth, first.depth)
    ref = shots[256]

    def within(n, tol):
        return (np.abs(shots[n] - ref).max(axis=-1) <= tol).mean()

    assert within(64, 2) >= 0.985 and within(64, 4) >= 0.995
    assert within(16, 4) >= 0.97
    assert within(1, 4) < 0.97  # one sample does alias: the test would see a renderer that never converges
    # a still scene's accumulation restarts from the centre sample
    assert sample_offset(0) == (0.5, 0.5)


@pytest.mark.parametrize("scale", [0.001, 10000.0])
def test_a_scene_renders_the_same_at_any_scale(scale):
    """Everything in world units (shape, camera, light, floor) scaled: the image stays."""
    def scene(s):
        shape = copper.box((1.0, 0.5, 0.8), position=(0, 0.5, 0)) - copper.cylinder(0.3, 1.0).smooth(0.1)
        shape = shape | copper.sphere(0.4, position=(0.9, 1.0, 0.0)).smooth(0.2)
        root = Group(children=[shape], scale=s)
        sc = Scene(root)
        sc.camera = Camera(yaw=30, pitch=25, fov=45)
        copper.frame_camera(sc, (96, 64))
        return sc

    unit = copper.render(scene(1.0), (96, 64), frame=True)
    other = copper.render(scene(scale), (96, 64), frame=True)
    assert 0 in unit.ids and (unit.ids > 0).mean() > 0.08  # the shape and the floor under it
    assert (unit.ids == other.ids).mean() > 0.995
    close = np.abs(unit.color.astype(int) - other.color.astype(int)).max(axis=-1) <= 3
    assert close.mean() > 0.99
    assert np.allclose(other.depth[unit.ids > 0], unit.depth[unit.ids > 0] * scale, rtol=2e-3)


def test_a_millimetre_part_renders_framed():
    part = copper.rounded_box((30, 10, 20), 2, position=(0, 10, 0)) - copper.cylinder(6, 12, position=(10, 10, 0))
    scene = Scene.of(part)
    before = copper.render(scene, (96, 64), frame=True)
    assert (before.ids > 0).mean() == 0.0 or (before.ids > 0).mean() > 0.9  # the default camera: inside it
    copper.frame_camera(scene, (96, 64))
    f = copper.render(scene, (96, 64), frame=True)
    part_px = (f.ids > 0).mean()
    assert 0.15 < part_px < 0.8  # framed: the part fills much of the view and all of it is in view
    edge = np.concatenate([f.ids[0], f.ids[-1], f.ids[:, 0], f.ids[:, -1]])
    assert not (edge > 0).any()
    assert (f.ids == 0).mean() > 0.05  # the floor lies under it, in view
    from copper.gpu.renderer import shared_renderer
    view = shared_renderer().view
    assert view.floor == pytest.approx(0.0, abs=1e-4) and view.grid == 10.0
    assert view.light[1] > 40  # the default light sits above the part, from its bounds


def test_the_material_binding_is_taken_by_no_shader_of_its_own():
    import copper.gpu.field  # noqa: F401  (each module declares its bindings)
    import copper.gpu.renderer  # noqa: F401
    import copper.meshing.dual_contour  # noqa: F401
    from copper.gpu import layout

    number = layout.MATERIAL_BINDINGS.numbers["materials"]
    others = {n: b.numbers for n, b in layout.BINDINGS.items() if b is not layout.MATERIAL_BINDINGS}
    assert len(others) >= 4
    assert all(number not in numbers.values() for numbers in others.values())


def _compiled_with(r: Renderer, **constants) -> Renderer:
    """Renderer r (its specialiser dropped) with its render and plain pipelines built with these of
    render.wgsl's override constants (besides COUNT_EVALUATIONS and SHADE, which follow r)."""
    from copper.gpu import shaders
    r.specialiser = None
    module = shaders.module(r.device, "render.wgsl")
    constants = {"COUNT_EVALUATIONS": float(r.counting), "SHADE": 1.0, **{k: float(v) for k, v in constants.items()}}
    r.pipeline = r.device.create_compute_pipeline(layout="auto", compute={
        "module": module, "entry_point": "render", "constants": {**r.scene.constants, **constants}})
    r.plains = {floor: r.device.create_compute_pipeline(layout="auto", compute={
        "module": module, "entry_point": "plain", "constants": {**constants, "FLOOR": float(floor)}})
        for floor in (False, True)}
    return r


def _occlusion_renderer(cull: bool, count: bool = False) -> Renderer:
    """The brute-force renderer, with the floor's occlusion culled or not (the pixels plain stores take no
    taps: plain's cull is CULL_AO's too)."""
    return _compiled_with(Renderer(accelerate=False, count=count), CULL_AO=cull)


def test_the_floor_far_from_the_scene_takes_no_occlusion_taps_and_looks_the_same():
    # a cube standing on the floor, seen from above: its walls darken the floor beside them, outside its box
    scene = Scene(Group(children=[copper.box((1, 1, 1), position=(0, 1, 0))]), floor=True,
                  camera=Camera(target=(0, 0, 0), yaw=20, pitch=50, distance=9))
    scene.render.floor_height, scene.render.shadows, scene.render.ambient_occlusion = 0.0, False, 1.0
    size = (96, 64)
    culled, plain = (_occlusion_renderer(c).render(scene, size) for c in (True, False))
    assert (culled.ids == plain.ids).all()
    assert np.abs(culled.color.astype(int) - plain.color.astype(int)).max() <= 1
    counted = {c: _occlusion_renderer(c, count=True).render(scene, size).depth for c in (True, False)}
    floor = plain.ids == 0
    # without the cull every floor pixel evaluates the cube at its two taps (and its march steps); with it
    # most spare the taps, and those near the cube, whose occlusion shows, still take them
    assert (counted[False][floor] >= 2).all()
    spared = counted[False] - counted[True]
    assert set(np.unique(spared[floor]).tolist()) == {0.0, 2.0} and (spared[~floor] == 0).all()
    assert 0.5 < (spared[floor] == 2).mean() < 0.99
    # the occlusion darkens the floor near the walls, and only where the taps are kept
    scene.render.ambient_occlusion = 0.0
    bare = _occlusion_renderer(False).render(scene, size)
    darker = floor & (np.abs(plain.color.astype(int) - bare.color.astype(int)).max(axis=-1) > 2)
    assert darker.sum() > 20 and (spared[darker] == 0).all()


def test_the_soft_shadow_on_a_cut_face_has_no_bands():
    # the demo's carved cube close up: the rim of the spherical cut shadows the cut face, and a penumbra
    # taken from the shadow steps' samples alone banded with where the steps fell (p95 of 11.9 before)
    scene = copper.demo()
    scene.camera = Camera(target=(-2.0, 0.1, 0.5), yaw=20.0, pitch=24.0, distance=3.0, fov=50.0)
    scoop = next(node for node in scene.nodes() if node.name == "Scoop")
    frame = Renderer().render(scene, (160, 120))
    face = frame.ids == scoop.id
    assert face.sum() > 2000
    lum = frame.color[..., :3].astype(float) @ [0.3, 0.59, 0.11]
    inner = face[:, :-2] & face[:, 1:-1] & face[:, 2:]
    curvature = np.abs(lum[:, :-2] - 2 * lum[:, 1:-1] + lum[:, 2:])[inner]  # across the bands (along rows)
    assert np.percentile(curvature, 95) < 8.0  # 5.6 with the valley between samples


def test_the_shadow_march_ends_where_the_key_light_can_no_longer_move_the_pixel():
    # mixed 100 on its floor: most pixels are floor, lit at a slant and fading into the sky far off, where
    # the march ends at a lighter penumbra; against shadow rays marched to their end, the image moves by a
    # few levels at a few pixels, and the evaluations fall by a fifth (0.81 of the full march's)
    from copper.bench import scenes
    size = (120, 68)
    scene = scenes.build("mixed", 100, True, size)
    ended, full = (_compiled_with(Renderer(), SHADOW_DARK_LIGHT=x).render(scene, size) for x in (7.25e-3, 0.0))
    assert (ended.ids == 0).mean() > 0.6 and (ended.ids == full.ids).all()
    moved = np.abs(ended.color.astype(int) - full.color.astype(int))[..., :3].max(axis=-1)
    assert moved.max() <= 6 and (moved > 2).mean() < 0.002  # measured: max 3/255, one pixel over 2
    counts = {x: _compiled_with(Renderer(count=True), SHADOW_DARK_LIGHT=x).render(scene, size).depth.mean()
              for x in (7.25e-3, 0.0)}
    assert counts[7.25e-3] < 0.86 * counts[0.0]
