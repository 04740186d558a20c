"""The renderer: pixels, depth and ids against analytic answers; reference images; acceleration."""

import math

import numpy as np
import pytest
from images import assert_same_image
from PIL import Image
from random_scenes import random_scene

import copper
from copper.examples import load_example
from copper.gpu import specialise
from copper.gpu.renderer import Renderer
from copper.scene import Camera, Group, Scene
from copper.sdf import shape_bounds

REFS = __import__("pathlib").Path(__file__).parent / "references"


def _analytic_scene(floor=False):
    cam = Camera(target=(0, 0, 0), yaw=0, pitch=0, distance=5, fov=40)
    s = Scene(Group(children=[copper.sphere(1, id=7)]), floor=floor, camera=cam)
    s.render.shadows = False
    return s


def test_sphere_silhouette_matches_the_analytic_projection():
    w = h = 161
    frame = copper.render(_analytic_scene(), (w, h), frame=True)
    mask = frame.ids == 7
    assert set(np.unique(frame.ids)) == {-1, 7}
    # a sphere of radius 1 seen from 5 away: half-angle asin(1/5); its outline is a circle in the image
    expected = math.tan(math.asin(1 / 5)) / math.tan(math.radians(20)) * h / 2
    measured_area = math.sqrt(mask.sum() / math.pi)
    row = np.nonzero(mask[h // 2])[0]
    measured_row = (row[-1] - row[0] + 1) / 2
    assert abs(measured_area - expected) < 1.0
    assert abs(measured_row - expected) < 1.0


def test_centre_depth_equals_the_distance_to_the_surface():
    frame = copper.render(_analytic_scene(), (161, 161), frame=True)
    assert abs(frame.depth[80, 80] - 4.0) < 1e-3
    assert np.isinf(frame.depth[0, 0]) and frame.ids[0, 0] == -1


def _analytic_ids(scene, w, h):
    """Expected ids by ray casting spheres and the floor plane in numpy, with each ray's margin. The floor
    lies under the lowest sphere, and reaches 100 times the eye's distance from the scene's box."""
    cam = scene.camera
    floor_y = min(n.position[1] - n.radius for n in scene.root.children)
    lo, hi = shape_bounds(scene)
    far = 100 * np.linalg.norm(cam.eye() - (lo + hi) / 2)
    ids = np.full((h, w), -1)
    margin = np.full((h, w), np.inf)
    for y in range(h):
        for x in range(w):
            o, d = cam.ray(x + 0.5, y + 0.5, w, h)
            best = np.inf
            for node in scene.root.children:
                c = np.asarray(node.position)
                b = d @ (o - c)
                disc = b * b - ((o - c) @ (o - c) - node.radius**2)
                closest = math.sqrt(max((o - c) @ (o - c) - b * b, 0))
                margin[y, x] = min(margin[y, x], abs(closest - node.radius))
                if disc > 0:
                    t = -b - math.sqrt(disc)
                    if 0 < t < best:
                        best, ids[y, x] = t, node.id
            if scene.floor and d[1] < 0:
                t = (floor_y - o[1]) / d[1]
                if t < best and t < far:
                    ids[y, x] = 0
    return ids, margin


def test_id_image_is_exact_on_an_analytic_scene():
    scene = Scene(Group(children=[copper.sphere(0.8, id=11, position=(-1.2, 0, 0)),
                                  copper.sphere(0.6, id=12, position=(1.0, 0.2, 0.5)),
                                  copper.sphere(0.5, id=13, position=(0, 0.3, -1.5))]),
                  floor=True, camera=Camera(yaw=20, pitch=25, distance=6, fov=50))
    w, h = 96, 64
    frame = copper.render(scene, (w, h), frame=True)
    expected, margin = _analytic_ids(scene, w, h)
    clear = margin > 1e-3
    assert clear.mean() > 0.99
    assert np.array_equal(frame.ids[clear], expected[clear])
    assert {0, 11, 12, 13} <= set(np.unique(frame.ids))


def test_render_is_deterministic_and_settings_apply():
    scene = _analytic_scene(floor=True)
    scene.camera.pitch = 30
    a = copper.render(scene, (80, 60), frame=True)
    b = copper.render(scene, (80, 60), frame=True)
    assert np.array_equal(a.color, b.color) and np.array_equal(a.ids, b.ids)
    assert (a.ids == 0).sum() > 500  # the floor is there
    scene.floor = False
    assert (copper.render(scene, (80, 60), frame=True).ids == 0).sum() == 0
    # shadows darken the floor under the sphere
    scene.floor = True
    scene.render.shadows = True
    lit = copper.render(scene, (80, 60), frame=True)
    under = (a.ids == 0) & (lit.ids == 0)
    assert lit.color[under, :3].astype(int).sum() < a.color[under, :3].astype(int).sum() * 0.97


def test_selection_is_an_outline_drawn_from_the_id_image():
    from scipy import ndimage

    scene = Scene(Group(children=[copper.sphere(0.8, id=21, position=(-1, 0, 0)),
                                  copper.sphere(0.8, id=22, position=(1, 0, 0))]), floor=False)
    plain = copper.render(scene, (192, 128), frame=True)
    sel = copper.render(scene, (192, 128), frame=True, selected={22})
    assert np.array_equal(plain.ids, sel.ids) and np.array_equal(plain.depth, sel.depth)
    changed = np.any(plain.color != sel.color, axis=-1)
    mask = plain.ids == 22
    # pixels from the border of the selected node's region: the outline is 2 px on either side of it
    border = np.where(mask, ndimage.distance_transform_edt(mask), ndimage.distance_transform_edt(~mask))
    assert changed[border <= 1].all()
    assert not changed[border > 3].any()
    assert (mask & (border > 3)).sum() > 200  # an outline, not a tint: the inside keeps its shading
    r, g, b = (sel.color[changed, c].astype(int) for c in range(3))
    assert (r > g + 60).all() and (g > b).all()  # orange


@pytest.mark.parametrize("seed", range(3))
def test_accelerated_image_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, n=10, depth=2, floor=True)
    scene.camera = Camera(yaw=35, pitch=25, distance=9)
    fast = Renderer().render(scene, (96, 64))
    slow = Renderer(accelerate=False).render(scene, (96, 64))
    assert_same_image(fast, slow)


@pytest.mark.parametrize("kind", ["mixed", "clustered"])
def test_benchmark_scenes_render_the_same_with_and_without_acceleration(kind):
    from copper.bench import scenes

    scene = scenes.build(kind, 120, floor=True, size=(128, 72))
    fast = Renderer().render(scene, (128, 72))
    slow = Renderer(accelerate=False).render(scene, (128, 72))
    assert (fast.ids > 0).mean() > 0.1  # the objects fill much of the view
    assert_same_image(fast, slow)


def _compare_reference(name, image, regen, output_dir, tolerance=2, max_bad=0.001):
    """At most ``max_bad`` of the pixels may differ by more than ``tolerance``/255 in any channel."""
    ref_path = REFS / f"{name}.png"
    if regen or not ref_path.exists():
        if not regen:
            pytest.fail(f"no reference {ref_path}; run pytest --regen-references")
        Image.fromarray(image).save(ref_path)
        return
    ref = np.asarray(Image.open(ref_path).convert("RGBA"))
    diff = np.abs(ref.astype(int) - image.astype(int)).max(axis=-1)
    bad = (diff > tolerance).mean()
    if bad > max_bad:
        Image.fromarray(image).save(output_dir / f"{name}.actual.png")
        Image.fromarray(np.clip(diff * 16, 0, 255).astype(np.uint8)).save(output_dir / f"{name}.diff.png")
        pytest.fail(f"{name}: {bad:.2%} of pixels differ by more than {tolerance}/255 "
                    f"(see {output_dir}/{name}.diff.png)")


@pytest.mark.parametrize("example", ["demo.copper.json", "original.copper"])
def test_shipped_examples_match_their_reference_images(example, regen, output_dir):
    image = copper.render(load_example(example), (160, 90), samples=4)
    assert image.shape == (90, 160, 4)
    _compare_reference(example.split(".")[0], image, regen, output_dir)


def test_bad_sizes_are_refused():
    for size in [(0, 10), (10, -1), (100000, 10), "big"]:
        with pytest.raises(ValueError, match="size"):
            copper.render(copper.sphere(1), size)


@pytest.mark.parametrize("empty", ["scene", "group", "hidden"])
def test_an_empty_scene_renders_floor_and_sky(empty):
    shape = {"scene": Scene(), "group": copper.group(), "hidden": copper.sphere(1).hidden()}[empty]
    scene = Scene.of(shape)
    scene.camera = Camera(pitch=5.0, distance=6.0)  # the horizon near the middle of the image
    f = Renderer().render(scene, (64, 48))
    # the horizon: sky above, floor below, nothing else
    assert set(np.unique(f.ids)) == {-1, 0}
    assert (f.ids[:8] == -1).all() and (f.ids[-8:] == 0).all()
    assert np.isinf(f.depth[:8]).all() and np.isfinite(f.depth[-8:]).all()
    assert f.color[-8:, :, :3].std() > 0.5  # the floor's grid is drawn
    assert np.isclose(copper.distance(scene, [[0.0, 0.0, 0.0]])[0], 1e10, rtol=1e-3)  # far from everything


def _every_tile_renderer() -> Renderer:
    """A renderer whose plain pass stores no pixel and lists every tile: the scene's pipeline draws them all
    (the reference for the pixels the plain pass stores without the scene)."""
    from copper.gpu import shaders
    r = Renderer(accelerate=False)
    head = "fn plain_pixel(gid: vec2u) -> bool {\n"
    code = shaders.source("render.wgsl")
    assert head in code
    module = r.device.create_shader_module(code=code.replace(head, head + "    if (params.size.x > 0u) {\n"
                                                                      "        return false;\n    }\n"))
    r.plains = {floor: r.device.create_compute_pipeline(layout="auto", compute={
        "module": module, "entry_point": "plain", "constants": {"FLOOR": float(floor)}}) for floor in (False, True)}
    return r


def _listed_tiles(r: Renderer) -> int:
    words = np.frombuffer(r.device.queue.read_buffer(r.tiles), np.uint32)
    n = (len(words) - 4) // 2  # (flags, count, x, y, z, list)
    assert words[:n].sum() == words[n]  # each listed tile once
    return int(words[n])


def _sphere_and_box(floor: bool) -> Scene:
    """A small sphere and a box on the floor (or without it), shadows and occlusion on."""
    s = Scene(Group(children=[copper.sphere(0.5, position=(-1, 0, 0), id=3),
                              copper.box((0.4, 0.4, 0.4), position=(1.2, -0.6, 0), id=4)]),
              floor=floor, camera=Camera(target=(0, 0, 0), yaw=30, pitch=25, distance=9, fov=50))
    s.render.floor_height, s.render.shadows, s.render.ambient_occlusion = -1.0, True, 1.0
    return s


@pytest.fixture(scope="module")
def plain_and_every():
    return Renderer(accelerate=False), _every_tile_renderer()


@pytest.mark.parametrize("floor", [False, True])
def test_the_pixels_away_from_the_scene_are_drawn_without_it_and_alike(floor, plain_and_every):
    # a small sphere and a box on the floor, shadows and occlusion on, two samples a pixel, one selected
    s = _sphere_and_box(floor)
    size, tiles = (96, 64), 12 * 8
    plain, every = plain_and_every
    for selected in (frozenset(), frozenset({3})):
        a, b = (r.render(s, size, selected=selected, samples=2) for r in (plain, every))
        assert (a.ids == b.ids).all() and set(np.unique(a.ids)) == ({-1, 0, 3, 4} if floor else {-1, 3, 4})
        assert np.abs(a.color.astype(int) - b.color.astype(int)).max() <= 1
        assert np.allclose(a.depth, b.depth, rtol=1e-6)
        assert _listed_tiles(every) == tiles
        # the scene's pipeline drew only the tiles near the scene (with the floor: and near its shadow)
        assert 4 < _listed_tiles(plain) < (0.4 if floor else 0.2) * tiles
    if floor:  # and the floor is there, lit, where no tile is listed
        assert (a.ids == 0).mean() > 0.3


@pytest.mark.parametrize("floor", [False, True])
def test_a_fused_frame_is_the_split_frame_in_one_pass(floor, plain_and_every):
    # the scene of the test above, drawn by one fused pass: every pixel runs plain's code and, where it
    # needs the scene, the scene's; no tile is listed (its buffer is never cleared nor written)
    s = _sphere_and_box(floor)
    size = (96, 64)
    split, fused = plain_and_every[0], Renderer(accelerate=False, fused=True)
    for selected in (frozenset(), frozenset({3})):
        a, b = (r.render(s, size, selected=selected, samples=3) for r in (split, fused))
        assert fused.drawn_by() == "interp fused" and split.drawn_by() == "interp"
        assert _listed_tiles(split) > 4 and _listed_tiles(fused) == 0
        assert (a.ids == b.ids).all() and set(np.unique(a.ids)) == ({-1, 0, 3, 4} if floor else {-1, 3, 4})
        assert np.abs(a.color.astype(int) - b.color.astype(int)).max() <= 1
        assert np.array_equal(a.depth, b.depth)


def test_the_fused_pass_draws_where_it_wins_the_race_of_short_frames(monkeypatch):
    scene = Scene(Group(children=[copper.sphere(1, id=7)]), camera=Camera(distance=6))
    raced = []
    monkeypatch.setattr(Renderer, "_race_frames", lambda self, split, fused: raced.append(fused) or True)
    monkeypatch.setattr(specialise, "STRAIGHT_INSTRUCTIONS", 0)  # (no straight pipeline: the unrolled one races alone)
    monkeypatch.setattr(Renderer, "FUSE_SECONDS", 0.0)  # no frame is short enough: never raced, never built
    r = Renderer()
    r.render(scene, (64, 48))
    assert r.settle() and r.drawn_by() == "unrolled" and not raced
    assert all(e.twin is None for e in r.specialiser.entries.values())
    monkeypatch.setattr(Renderer, "FUSE_SECONDS", 10.0)  # every frame is: its twin built and raced, once
    r.render(scene, (48, 32))  # (a size of its own)
    assert r.settle() and r.drawn_by() == "unrolled fused" and len(raced) == 1
    assert r.specialiser.is_fused(raced[0]) and r.specialiser.variant(raced[0]) == "unrolled"
    frame = r.render(scene, (48, 32))
    assert len(raced) == 1 and (frame.ids == 7).mean() > 0.05
