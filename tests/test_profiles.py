"""2D profiles and their solids (extrude, revolve): the numpy twin against the GPU on random profiles in
nested groups, exact answers, bounds, the profile buffer, files, the API's checks, the patcher and the
specialiser, export."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from random_scenes import random_primitive, random_profile, random_scene

import copper
from copper import sdf
from copper.gpu import profile_buffer, specialise
from copper.gpu.field import FieldEvaluator
from copper.gpu.program import P0, encode
from copper.scene import (
    Box,
    Circle,
    Extrude,
    Group,
    Polygon,
    Rectangle,
    Revolve,
    Scene,
    SceneError,
    Torus,
    load,
    save,
    transform,
)
from copper.scene.files import dumps, parse_json
from copper.sdf import profiles as sdf_profiles
from copper.sdf.primitives import SPECS, node_local_bounds

L_SHAPE = [(0.0, 0.0), (1.2, 0.0), (1.2, 0.3), (0.3, 0.3), (0.3, 1.0), (0.0, 1.0)]


@pytest.fixture(scope="module")
def evaluator():
    return FieldEvaluator()


def _near_surface(shape, rng, n=6000, band=0.3):
    """Points spread over the boxes of the shape's primitives, and the part of them within ``band`` of the
    shape's surface."""
    boxes = [b for b in sdf.all_shape_bounds(shape).values() if b is not None]
    each = -(-n // len(boxes))
    p = np.concatenate([rng.uniform(lo - 0.4, hi + 0.4, (each, 3)) for lo, hi in boxes])
    d = sdf.distance(shape, p)
    return p, np.abs(d) < band


# -- the numpy twin against the GPU ------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_random_profile_scenes_gpu_equals_numpy(seed, evaluator):
    """Random scenes mixing profile solids (random circles, rounded rectangles, polygons, their unions and
    subtractions; random transforms) with every other primitive, in nested groups, on every operator."""
    rng = np.random.default_rng(100 + seed)
    scene = random_scene(rng, n=8, depth=2, solids=True)
    for _ in range(3):  # at least three solids, one nested a level down
        scene.root.add(random_primitive(rng, str(rng.choice(["extrude", "revolve"]))))
    scene.root.add(Group(children=[random_primitive(rng, "extrude"), random_primitive(rng, "revolve")],
                         position=(0.3, -0.2, 0.1), rotation=transform.axis_angle((1, 2, 0), 40), scale=0.8))
    kinds = {n.kind for n in scene.nodes()}
    assert {"extrude", "revolve"} <= kinds and len(kinds) >= 5
    p, near = _near_surface(scene, rng, 10000)
    d_ref = sdf.distance(scene, p)
    d_gpu = evaluator.distances(scene, p)
    solid_ids = [n.id for n in scene.nodes() if n.kind in ("extrude", "revolve")]
    on_solids = near & np.isin(sdf.evaluate(scene, p)[2], solid_ids)
    assert near.sum() > 300 and on_solids.sum() > 50  # (the nearest surface there is a profile solid's)
    assert np.max(np.abs(d_gpu - d_ref)[near]) < 1e-4
    # and through the world grid (the renderer's and the mesher's field): the same near the surface
    d_grid, _, ids = copper.field(scene, p)
    assert np.max(np.abs(d_grid - d_ref)[near]) < 1e-4
    assert (ids[near] == sdf.evaluate(scene, p)[2][near]).mean() > 0.99


def test_each_solid_alone_posed_gpu_equals_numpy(evaluator):
    rng = np.random.default_rng(5)
    inside = 0
    for _ in range(12):
        node = random_primitive(rng, str(rng.choice(["extrude", "revolve"]))).copy(op="union", k=0.0)
        p, near = _near_surface(node, rng, 3000)
        d_ref = sdf.distance(node, p)
        inside += (d_ref < 0).sum()
        assert np.max(np.abs(evaluator.distances(node, p) - d_ref)) < 1e-4
    assert inside > 1000


# -- exact answers -----------------------------------------------------------------------------------------

def test_an_extruded_rectangle_is_a_box(evaluator):
    rng = np.random.default_rng(1)
    p = rng.uniform(-3, 3, (4000, 3))
    pose = dict(position=(0.3, -0.2, 0.5), rotation=transform.axis_angle((1, 1, 0), 35), scale=1.4)
    box = Box((0.8, 0.3, 0.25), **pose)
    for profile in (Rectangle(1.6, 0.6), Polygon([(-0.8, -0.3), (0.8, -0.3), (0.8, 0.3), (-0.8, 0.3)]),
                    Polygon([(-0.8, 0.3), (0.8, 0.3), (0.8, -0.3), (-0.8, -0.3)])):  # either winding
        solid = Extrude(profile, 0.5, **pose)
        want = sdf.distance(box, p)
        assert np.max(np.abs(sdf.distance(solid, p) - want)) < 1e-12
        assert np.max(np.abs(evaluator.distances(solid, p) - want)) < 2e-5


def test_a_revolved_circle_is_a_torus_and_a_rectangle_a_tube(evaluator):
    rng = np.random.default_rng(2)
    p = rng.uniform(-3, 3, (4000, 3))
    solid = Revolve(Circle(0.3), 1.1, position=(0.2, 0.1, 0))
    want = sdf.distance(Torus(1.1, 0.3, position=(0.2, 0.1, 0)), p)
    assert np.max(np.abs(sdf.distance(solid, p) - want)) < 1e-12
    assert np.max(np.abs(evaluator.distances(solid, p) - want)) < 2e-5
    # a rectangle from radius 0.5 to 1 and height -0.4 to 0.4: a thick tube, exact by hand
    tube = Revolve(Rectangle(0.5, 0.8, center=(0.25, 0)), 0.5)
    q = np.array([[0, 0, 0], [2, 0, 0], [0.75, 1.4, 0], [0, 0, 0.7], [2, 2, 0]])
    want = [0.5, 1.0, 1.0, -0.2, math.hypot(1, 1.6)]
    assert np.allclose(sdf.distance(tube, q), want, atol=1e-12)
    assert np.allclose(evaluator.distances(tube, q), want, atol=1e-5)


def _polygon_brute(points, p):
    """Distance to the edges and an even-odd ray cast, point by point: an independent polygon twin."""
    v = np.asarray(points)
    out = []
    for x, y in p:
        best, inside = np.inf, False
        for i in range(len(v)):
            a, b = v[i], v[(i + 1) % len(v)]
            e = b - a
            t = min(max(np.dot((x, y) - a, e) / np.dot(e, e), 0.0), 1.0)
            best = min(best, float(np.hypot(*((x, y) - (a + t * e)))))
            if (a[1] > y) != (b[1] > y) and x < a[0] + (y - a[1]) * e[0] / e[1]:
                inside = not inside
        out.append(-best if inside else best)
    return np.array(out)


def test_polygon_distance_is_exact_and_signed_by_winding(evaluator):
    rng = np.random.default_rng(3)
    p2 = rng.uniform(-0.5, 1.5, (600, 2))
    for points in (L_SHAPE, L_SHAPE[::-1]):
        want = _polygon_brute(points, p2)
        assert np.max(np.abs(sdf_profiles.distance(Polygon(points), p2) - want)) < 1e-12
        solid = Extrude(Polygon(points), 10.0)  # thick: at z = 0 the field is the profile's
        got = evaluator.distances(solid, np.c_[p2, np.zeros(len(p2))])
        assert np.max(np.abs(got - want)) < 2e-5
    assert (want < 0).sum() > 50 and (want > 0).sum() > 50


def test_union_and_subtraction_of_profiles():
    a, b = Rectangle(2, 1), Circle(0.3, (0.5, 0))
    p = np.array([[0.5, 0.0], [-0.5, 0.0], [0.5, 0.45], [3.0, 0.0]])
    da, db = sdf_profiles.distance(a, p), sdf_profiles.distance(b, p)
    assert np.allclose(sdf_profiles.distance(a | b, p), np.minimum(da, db))
    assert np.allclose(sdf_profiles.distance(a - b, p), np.maximum(da, -db))
    cut = sdf_profiles.distance(a - b, p)
    assert cut[0] > 0 and cut[1] < 0  # the hole is outside, the rest inside
    assert (a | b | Circle(1)).parts == (a, b, Circle(1))  # a chain of unions is one union
    assert (a - b - Circle(0.1)).parts[0] == a


# -- bounds, the inside point, the encoder ---------------------------------------------------------------------

def test_bounds_are_conservative_and_tight_where_the_profile_is_centred(evaluator):
    rng = np.random.default_rng(4)
    for _ in range(20):
        node = random_primitive(rng, str(rng.choice(["extrude", "revolve"])))
        local = node.copy(position=(0, 0, 0), rotation=transform.IDENTITY, scale=1.0)
        lo, hi = node_local_bounds(local)
        p = rng.uniform(lo - 1, hi + 1, (4000, 3))
        outside = np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0), axis=1)
        assert np.all(sdf.distance(local, p)[outside > 0] >= outside[outside > 0] - 1e-9)
        inside = SPECS[node.kind].node_inside([local])[0]
        if not np.isnan(inside[0]):
            assert sdf.distance(local, inside[None])[0] < 0
        # the encoder's box is the reference's
        box = sdf.shape_bounds(node)
        rec = encode(node).records[0]
        assert np.allclose(rec["box_c"][:3], (box[0] + box[1]) / 2, atol=1e-5)
        assert np.allclose(rec["misc"][1:], (box[1] - box[0]) / 2, atol=1e-5)
    # a profile around the origin gets the box it touches on every side
    vase = Revolve(Polygon([(0, 0), (0.6, 0), (0.4, 1.5), (0, 1.5)]), 0.2)
    lo, hi = node_local_bounds(vase)
    assert np.allclose(lo, (-0.8, 0, -0.8)) and np.allclose(hi, (0.8, 1.5, 0.8))
    bar = Extrude(Rectangle(2, 1, center=(0, 0.5)), 0.4)
    assert np.allclose(node_local_bounds(bar)[0], (-1, 0, -0.2)) and np.allclose(node_local_bounds(bar)[1], (1, 1, 0.2))


def test_profile_buffer_words_and_shared_slots():
    poly = Polygon(L_SHAPE)
    shape = Group(children=[Extrude(poly, 0.2), Revolve(Circle(0.2), 1.0), Extrude(poly, 0.5),
                            Extrude(Rectangle(1, 1, 0.1) - Circle(0.2), 0.3)])
    program = encode(shape, flat=True)
    profiles = profile_buffer.assign(program)
    assert profiles == [poly, Circle(0.2), Rectangle(1, 1, 0.1) - Circle(0.2)]  # equal profiles share one
    slots = program.data[:, P0 + 1].tolist()
    words = profile_buffer.words(profiles)
    assert slots[0] == slots[2] == 0 and slots[1] == 1 + 2 + 2 * len(L_SHAPE)
    assert words[0] == 1 and words[1] == profile_buffer.CODES["polygon"] and words[2] == len(L_SHAPE)
    assert np.allclose(words[3:3 + 2 * len(L_SHAPE)].view(np.float32), np.ravel(L_SHAPE))
    at = int(slots[3])
    assert words[at] == 3  # rectangle, circle, subtract
    assert words[at + 1] == profile_buffer.CODES["rectangle"] and words[-1] == profile_buffer.CODES["subtract"]


# -- the API's checks ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("make, field, words", [
    (lambda: Polygon([(0, 0), (1, 0)]), "points", "3 to 1024 points, got 2"),
    (lambda: Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]), "points", "edges 0 ([0] to [1]) and 2 ([2] to [3]) cross"),
    (lambda: Polygon([(0, 0), (2, 0), (2, 2), (1, 0), (0, 2)]), "points", "cross"),  # a vertex on an edge
    (lambda: Polygon([(0, 0), (1, 0), (1, 0), (0, 1)]), "points", "are the same point"),
    (lambda: Polygon([(0, 0), (1, 0), (2, 0)]), "points", "fold back"),
    (lambda: Polygon([(0, 0), (2, 0), (1, 0), (1, 1)]), "points", "fold back"),
    (lambda: Polygon([(0, 0), (1, float("nan")), (0, 1)]), "points", "[1] [1] must be finite"),
    (lambda: Polygon("abc"), "points", "must be a list"),
    (lambda: Circle(0), "radius", "must be > 0"),
    (lambda: Rectangle(1, 0.5, 0.3), "radius", "half the smaller side 0.25"),
    (lambda: Rectangle(-1, 1), "width", "must be > 0"),
    (lambda: Circle(1) | 3, None, "cannot combine"),
])
def test_bad_profiles_raise_naming_the_field(make, field, words):
    with pytest.raises((SceneError, TypeError)) as e:
        make()
    assert words in str(e.value)
    if field is not None:
        assert e.type is SceneError and e.value.field == field


def test_a_bad_profile_on_a_node_names_the_node_and_field_and_leaves_it_as_it_was():
    node = copper.extrude(copper.rectangle(1, 1), 0.2, name="plate")
    with pytest.raises(SceneError) as e:
        node.profile = {"type": "polygon", "points": [[0, 0], [1, 1], [1, 0], [0, 1]]}
    assert e.value.field == "profile" and "node 'plate'" in str(e.value) and "cross" in str(e.value)
    with pytest.raises(SceneError, match="profile must be a profile"):
        node.profile = 3
    with pytest.raises(SceneError, match="height must be > 0"):
        node.height = 0
    assert node.profile == Rectangle(1, 1) and node.height == 0.2
    with pytest.raises(AttributeError):
        node.profile.width = 3  # profiles are values
    too_deep = Circle(1)
    for _ in range(7):
        too_deep = Circle(2) - too_deep
    with pytest.raises(SceneError, match="nest unions and subtractions too deeply"):
        Circle(3) | too_deep


# -- files -----------------------------------------------------------------------------------------------------

def _profiles_scene():
    bracket = copper.extrude(copper.polygon(L_SHAPE) - copper.circle(0.1, (0.7, 0.15)), 0.6, name="bracket")
    vase = copper.revolve(copper.rectangle(0.3, 1.2, 0.05, (0.15, 0.6)) | copper.circle(0.2, (0.1, 1.2)), 0.4,
                          position=(2, 0, 0), color=(0.2, 0.4, 0.8), roughness=0.2, metalness=1.0, name="vase")
    return Scene(Group(children=[bracket, vase.copy(op="subtract", k=0.1)]))


def test_files_round_trip_profiles_readably(tmp_path):
    scene = _profiles_scene()
    path = save(scene, tmp_path / "p.copper.json")
    data = json.loads(path.read_text())
    assert data["version"] == 2
    bracket, vase = data["root"]["children"]
    assert bracket["type"] == "extrude" and bracket["height"] == 0.6
    assert bracket["profile"]["type"] == "subtract"
    assert bracket["profile"]["parts"][0] == {"type": "polygon", "points": [list(p) for p in L_SHAPE]}
    assert bracket["profile"]["parts"][1] == {"type": "circle", "radius": 0.1, "center": [0.7, 0.15]}
    assert vase["offset"] == 0.4 and vase["profile"]["type"] == "union" and "slot" not in vase
    back = load(path)
    assert back.root == scene.root
    assert dumps(back) == path.read_text()
    # version 1 files load unchanged
    old = '{"format": "copper-scene", "version": 1, "root": {"type": "group", "children": [{"type": "sphere"}]}}'
    assert parse_json(old).root.children[0].kind == "sphere"
    assert json.loads(dumps(parse_json(old)))["version"] == 1  # what needs no profile stays readable by older Coppers


@pytest.mark.parametrize("profile, words", [
    ({"type": "polygon", "points": [[0, 0], [1, 0]]}, "root.children[0].profile: polygon: points must have 3"),
    ({"type": "subtract", "parts": [{"type": "circle", "radius": 1},
                                    {"type": "polygon", "points": [[0, 0], [1, 1], [1, 0], [0, 1]]}]},
     "root.children[0].profile: parts[1]: polygon: points edges 0"),
    ({"type": "star"}, "unknown profile type 'star'"),
    ({"type": "circle", "radius": 1, "centre": [0, 0]}, "centre: unknown field of a circle"),
    ({"type": "polygon"}, "points: missing"),
    ({"type": "union", "parts": {}}, "parts: expected a list"),
    ([1, 2], "must be a profile (circle, rectangle, polygon"),
    ({"type": "circle", "radius": -1}, "circle: radius must be > 0"),
])
def test_bad_profiles_in_files_name_the_field(profile, words):
    text = json.dumps({"format": "copper-scene", "version": 2, "root": {"type": "group", "children": [
        {"type": "extrude", "height": 0.5, "profile": profile}]}})
    with pytest.raises(SceneError) as e:
        parse_json(text, "bad.copper.json")
    assert str(e.value).startswith("bad.copper.json: root.children[0].profile") and words in str(e.value)


def test_the_original_format_refuses_profile_solids(tmp_path):
    with pytest.raises(SceneError, match="not a extrude|not an extrude"):
        save(_profiles_scene(), tmp_path / "p.copper")


# -- the patcher and the specialiser ------------------------------------------------------------------------

def test_edits_of_profiles_and_sizes_are_patched_as_a_full_build():
    from copper.gpu import grid as world_grid
    from copper.gpu.device import device as default_device
    from copper.gpu.scene_buffers import SceneBuffers

    device = default_device()
    scene = _profiles_scene()
    scene.add(copper.sphere(4.0))  # around the rest: edits inside it keep the scene's bounds (and grid)
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    bracket, vase = scene.root.children[:2]
    rng = np.random.default_rng(7)
    for edit in [lambda: setattr(bracket, "height", 0.4), lambda: setattr(vase, "offset", 0.5),
                 lambda: setattr(bracket, "profile", copper.polygon(L_SHAPE[::-1])),
                 lambda: setattr(vase, "profile", random_profile(rng)),
                 lambda: setattr(bracket, "position", (0.1, 0, 0))]:
        edit()
        program = buffers.update(scene)
        assert buffers.last_update == "patched"
        full = encode(scene, flat=True)
        profiles = profile_buffer.assign(full)
        assert program.data.tobytes() == full.data.tobytes()
        assert buffers.cells.words.tobytes() == world_grid.build(full, frame=buffers.cells.frame).words.tobytes()
        words = profile_buffer.words(profiles)
        assert bytes(device.queue.read_buffer(buffers.profiles, 0, words.nbytes)) == words.tobytes()
        assert bytes(device.queue.read_buffer(buffers.insts, 0, full.data.nbytes)) == full.data.tobytes()


def test_the_specialiser_leaves_profile_solids_to_the_interpreter():
    with_profile = encode(_profiles_scene(), flat=True)
    plain = encode(Scene(Group(children=[copper.sphere(), copper.box()])), flat=True)
    assert specialise.structure(with_profile) is None and specialise.structure(plain) is not None


# -- export --------------------------------------------------------------------------------------------------

def test_exports_of_an_extruded_polygon_and_a_revolved_profile_are_watertight():
    bracket = copper.extrude(copper.polygon(L_SHAPE) - copper.circle(0.1, (0.75, 0.15)), 0.6)
    m = copper.mesh(bracket, 64)
    assert m.is_watertight and m.is_winding_consistent
    hole = math.pi * 0.1 ** 2
    want = (1.2 * 0.3 + 0.3 * 0.7 - hole) * 0.6  # the L's area, less the hole, times the height
    assert abs(m.volume - want) / want < 0.02
    vase = copper.revolve(copper.polygon([(0, 0), (0.6, 0), (0.3, 1.0), (0.45, 1.5), (0, 1.5)]), 0.0)
    m = copper.mesh(vase, 64)
    assert m.is_watertight and m.is_winding_consistent
    # Pappus: the area of the profile times the path of its centroid
    pts = np.array([(0, 0), (0.6, 0), (0.3, 1.0), (0.45, 1.5), (0, 1.5)])
    x, y = pts[:, 0], pts[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    want = 2 * math.pi * cx * area
    assert abs(m.volume - want) / want < 0.02


def test_cli_info_shows_profiles(tmp_path, capsys):
    from copper.cli import main

    path = save(_profiles_scene(), tmp_path / "p.copper.json")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert ("bracket [extrude, id 2] union height=0.6, profile (polygon of 6 points - circle r=0.1 at "
            "(0.7, 0.15))") in out
    assert ("vase [revolve, id 3] subtract k=0.1 offset=0.4, profile (rectangle 0.3x1.2 r=0.05 at (0.15, 0.6) | "
            "circle r=0.2 at (0.1, 1.2)) at (2, 0, 0)") in out
    assert "slot" not in out


# -- the examples -------------------------------------------------------------------------------------------

def test_the_vase_and_bracket_examples_render_as_their_profiles_say():
    import runpy
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "examples"
    size = (96, 128)
    vase = runpy.run_path(str(root / "vase.py"))["shape"]
    camera = copper.Camera(yaw=0, pitch=0, distance=6.0, target=(0.0, 1.0, 0.0))
    ids = copper.render(Scene(Group(children=[vase]), floor=False), size, camera=camera, frame=True).ids
    widths = (ids == vase.id).sum(axis=1)
    rows = np.flatnonzero(widths)
    view = 2 * 6.0 * math.tan(math.radians(camera.fov) / 2)  # world units across the image's height
    assert abs(len(rows) - 2.0 / view * size[1]) <= 3  # the vase is 2 tall
    belly = widths[rows[0] + len(rows) // 2:rows[-1]].max()  # image rows run down: the lower half
    neck = widths[rows[0] + len(rows) // 5]
    assert belly > 2 * neck
    assert copper.distance(vase, [[0.0, 1.5, 0.0]])[0] > 0  # hollow: the axis above the floor is outside
    bracket = runpy.run_path(str(root / "bracket.py"))["shape"]
    kinds = {n.kind for n in bracket.walk()}
    assert "extrude" in kinds
    d = copper.distance(bracket, [[0.1, 0.075, 0.0], [0.5, 0.075, 0.0], [-1.2 + 0.075, 0.5, 0.0], [0.0, 0.5, 0.0]])
    assert d[0] > 0 and d[1] < 0 and d[2] < 0 and d[3] > 0  # a hole, the plate, the wall, the air above
