"""The plane: a half-space with no end. Cut from a shape, the shape bounds it; in a union it draws to the
horizon while the view, the world grid, the floor, framing and export follow the bounded part."""

import math

import numpy as np
import pytest
from images import assert_same_image
from random_scenes import random_scene

import copper
from copper import sdf
from copper.cli import main
from copper.gpu import grid as world_grid
from copper.gpu.program import _Tree, encode
from copper.gpu.renderer import Renderer
from copper.scene import Camera, Group, Scene, SceneError, load, save
from copper.sdf.primitives import unbounded


def test_the_plane_is_the_half_space_it_names(rng):
    p = rng.uniform(-3, 3, (2000, 3))
    for normal, offset in [((0, 1, 0), 0.0), ((1, 2, 2), 0.5), ((0, -1, 0), 0.25), ((0, 0, -3), -1.0)]:
        plane = copper.plane(normal, offset)
        n = np.asarray(normal, float) / np.linalg.norm(normal)
        want = p @ n - offset  # exact and signed: below the plane is inside
        assert np.allclose(sdf.distance(plane, p), want, atol=1e-9)
        assert np.allclose(copper.distance(plane, p), want, atol=1e-5)
    assert copper.plane().rotation == (1.0, 0.0, 0.0, 0.0) and copper.plane().position == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="normal must not be zero"):
        copper.plane((0, 0, 0))
    with pytest.raises(ValueError, match="normal"):
        copper.plane((1, math.nan, 0))


def _box_of(shape):
    box = sdf.shape_bounds(shape)
    return None if box is None else (np.round(box[0], 9), np.round(box[1], 9))


@pytest.mark.parametrize("make", [
    lambda: copper.sphere(1) - copper.plane((1, 1, 0)),
    lambda: copper.sphere(1) & copper.plane((1, 1, 0), 0.3),
    lambda: copper.intersect(copper.plane((0, -1, 0), 0.3), copper.sphere(1)),  # the plane first
    lambda: copper.intersect(copper.plane((0, -1, 0), 0.3), copper.sphere(1), k=0.2),
    lambda: copper.group(copper.plane(), copper.plane((1, 0, 0))) & copper.sphere(1),  # a corner's wedge
])
def test_a_cut_is_bounded_by_the_shape_it_cuts(make, rng):
    shape = make()
    box = sdf.shape_bounds(shape)
    assert not unbounded(*box) and np.allclose(box[0], -1) and np.allclose(box[1], 1)
    program = encode(shape)
    assert not program.unbounded and np.allclose(program.bounds[0], box[0]) and np.allclose(program.bounds[1], box[1])
    assert sdf.unbounded_nodes(shape) == []
    # the box holds the field: nowhere outside it is the field below the distance to it
    p = rng.uniform(-4, 4, (4000, 3))
    outside = np.linalg.norm(np.maximum(np.abs(p) - 1, 0), axis=1)
    assert np.all(sdf.distance(shape, p)[outside > 0] >= outside[outside > 0] - 1e-9)
    assert np.max(np.abs(copper.distance(shape, p) - sdf.distance(shape, p))) < 1e-4


def test_half_a_sphere_exports_closed_with_half_its_volume():
    m = copper.mesh(copper.sphere(1) - copper.plane(), resolution=64)  # the half above y = 0
    assert m.is_watertight and m.is_winding_consistent
    assert abs(m.volume / (2 / 3 * math.pi) - 1) < 0.01
    assert m.vertices[:, 1].min() > -0.05 * 2 / 64 and m.vertices[:, 1].max() > 0.99  # (a twentieth of a voxel)


def _ground_scene():
    nodes = [copper.plane(id=2), copper.sphere(1, id=3, position=(0, 1, 0)),
             copper.box(0.5, id=4, position=(2, 0.5, 0))]
    return Scene(Group(children=nodes), floor=True, camera=Camera(yaw=30, pitch=20, distance=8, fov=45))


def test_in_a_union_the_view_follows_the_bounded_part():
    scene = _ground_scene()
    assert unbounded(*sdf.shape_bounds(scene))
    lo, hi = sdf.finite_bounds(scene)
    assert np.allclose(lo, (-1, 0, -1)) and np.allclose(hi, (2.5, 2, 1))
    assert [n.id for n in sdf.unbounded_nodes(scene)] == [2]
    program = encode(scene, flat=True)
    assert program.unbounded and np.allclose(program.bounds[0], lo) and np.allclose(program.bounds[1], hi)
    grid = world_grid.build(program)
    # the world grid covers the bounded part, with half a cell to spare on each side
    top = grid.origin + np.asarray(grid.dims) * grid.cell
    assert grid.cells > 1 and np.allclose(lo - grid.origin, top - hi)
    assert (0.3 * grid.cell < lo - grid.origin).all() and (lo - grid.origin < grid.cell).all()
    assert world_grid.typical_size(program) == pytest.approx(0.75)  # the median of 1 and 0.5: no plane in it
    # framing: the plane adds nothing to frame
    bounded = Scene.of(copper.group(*[c.copy() for c in scene.root.children[1:]]))
    cam = copper.frame_camera(scene, (320, 200), Camera(yaw=30, pitch=20))
    ref = copper.frame_camera(bounded, (320, 200), Camera(yaw=30, pitch=20))
    assert cam.target == ref.target and cam.distance == pytest.approx(ref.distance)
    assert copper.frame_camera(copper.plane(), (320, 200), Camera(distance=7)).distance == 7  # nothing to frame


def test_in_a_union_it_draws_to_the_horizon_with_exact_ids():
    """Ids against a ray cast of the plane and the spheres in numpy, out to the march's far end; the floor
    gives way to the plane, which is the ground."""
    nodes = [copper.plane(id=2), copper.sphere(1, id=3, position=(0, 1, 0)),
             copper.sphere(0.5, id=4, position=(2, 0.5, 1))]
    scene = Scene(Group(children=nodes), floor=True, camera=Camera(yaw=30, pitch=12, distance=8, fov=60))
    w, h = 96, 64
    renderer = Renderer()
    frame = renderer.render(scene, (w, h))
    far = renderer.view.far
    expected = np.full((h, w), -1)
    margin = np.full((h, w), np.inf)
    for y in range(h):
        for x in range(w):
            o, d = scene.camera.ray(x + 0.5, y + 0.5, w, h)
            best = far
            if d[1] < 0:
                t = -o[1] / d[1]
                # unsure: near the march's far end, and within a pixel of the horizon (steps run out there)
                margin[y, x] = min(abs(t - far) / far, abs(d[1]) - 0.01)
                if t < best:
                    best, expected[y, x] = t, 2
            for node in nodes[1:]:
                c, r = np.asarray(node.position), node.radius
                b = d @ (o - c)
                closest = math.sqrt(max((o - c) @ (o - c) - b * b, 0))
                margin[y, x] = min(margin[y, x], abs(closest - r))
                disc = b * b - ((o - c) @ (o - c) - r * r)
                if disc > 0 and 0 < -b - math.sqrt(disc) < best:
                    best, expected[y, x] = -b - math.sqrt(disc), node.id
    clear = margin > 2e-3
    assert clear.mean() > 0.95
    bad = np.argwhere((frame.ids != expected) & clear)
    assert not len(bad), [(tuple(b), frame.ids[tuple(b)], expected[tuple(b)], margin[tuple(b)]) for b in bad[:8]]
    assert {-1, 2, 3, 4} == set(np.unique(frame.ids))  # sky, plane, spheres: no floor (0)
    # the plane reaches far past the scene's box: the depth of its farthest pixels
    assert np.nanmax(np.where(frame.ids == 2, frame.depth, np.nan)) > 20 * 8
    # a floor placed by hand is drawn (under a wall: the plane x <= -2)
    wall = Scene(Group(children=[copper.plane((1, 0, 0), -2, id=2), copper.sphere(1, id=3)]), floor=True,
                 camera=Camera(yaw=30, pitch=20, distance=8))
    assert 0 not in renderer.render(wall, (48, 32)).ids
    wall.render.floor_height = -1.0
    assert 0 in renderer.render(wall, (48, 32)).ids


@pytest.mark.parametrize("seed", range(4))
def test_random_scenes_with_planes_gpu_equals_numpy(seed):
    rng = np.random.default_rng(100 + seed)
    scene = random_scene(rng, n=int(rng.integers(4, 10)), depth=2, planes=0.3)
    assert any(n.kind == "plane" for n in scene.nodes())
    box = sdf.finite_bounds(scene)
    lo, hi = (box[0] - 1, box[1] + 1) if box is not None else (-np.full(3, 3.0), np.full(3, 3.0))
    p = rng.uniform(lo, hi, (4000, 3))
    d_gpu, _, id_gpu = copper.field(scene, p)
    d_ref, _, id_ref = sdf.evaluate(scene, p)
    finite = d_ref < 1e9
    assert np.max(np.abs(d_gpu[finite] - d_ref[finite])) < 1e-4
    assert (id_gpu == id_ref).mean() > 0.99
    # the encoder's boxes are the reference's, node by node
    tree = _Tree(scene.root)
    ref = sdf.all_shape_bounds(scene)
    for i, node in enumerate(tree.nodes):
        if ref[node.id] is None:
            assert tree.is_empty[i]
        else:
            assert np.allclose(tree.lo[i], ref[node.id][0]) and np.allclose(tree.hi[i], ref[node.id][1])


@pytest.mark.parametrize("seed", range(3))
def test_random_scenes_with_planes_render_as_brute_force(seed):
    rng = np.random.default_rng(200 + seed)
    scene = random_scene(rng, n=8, depth=2, floor=True, planes=0.25)
    scene.camera = Camera(yaw=35, pitch=25, distance=9)
    fast = Renderer().render(scene, (96, 64))
    slow = Renderer(accelerate=False).render(scene, (96, 64))
    assert_same_image(fast, slow)


def test_export_refuses_an_endless_surface_and_meshes_the_box_given(tmp_path, capsys):
    shape = copper.plane(name="ground") | copper.sphere(0.5).translated(0, 1, 0)
    with pytest.raises(SceneError, match=r"plane 'ground' \(id \d+\) reaches to infinity in a union; give the box"):
        copper.mesh(shape, resolution=32)
    m = copper.mesh(shape, resolution=64, bounds=(-1, -1, -1, 1, 2, 1))  # the ground's slab and the ball
    assert m.is_watertight and m.is_winding_consistent
    assert abs(m.volume / (4 + 4 / 3 * math.pi * 0.125) - 1) < 0.01
    path = save(Scene.of(shape), tmp_path / "g.copper.json")
    assert main(["export", str(path), "-o", str(tmp_path / "g.stl"), "--resolution", "16"]) != 0
    assert "'ground'" in capsys.readouterr().err and not (tmp_path / "g.stl").exists()
    assert main(["export", str(path), "-o", str(tmp_path / "g.stl"), "--resolution", "16",
                 "--bounds", "-1,-1,-1,1,2,1"]) == 0
    assert (tmp_path / "g.stl").stat().st_size > 1000


def test_files_the_cli_and_the_modeler_know_it(tmp_path, capsys):
    from copper.app.document import Document
    from copper.app.messages import Messages

    scene = _ground_scene()
    scene.root.children[0].rotation = copper.scene.transform.axis_angle((1, 0, 0), 10)
    path = save(scene, tmp_path / "p.copper.json")
    assert '"type": "plane"' in path.read_text() and load(path).root == scene.root
    with pytest.raises(SceneError, match="not a plane; save as .copper.json"):
        save(Scene.of(copper.group(copper.plane())), tmp_path / "x.copper")
    assert main(["info", str(path)]) == 0
    assert "Plane 2 [plane, id 2] union at (0, 0, 0)\n" in capsys.readouterr().out
    doc = Document(Messages())
    node = doc.add_primitive("plane", position=(0, -1, 0))
    assert node.kind == "plane" and node.sizes() == {} and doc.selected == {node.id}


def test_the_floor_by_a_wall_keeps_its_occlusion():
    """The floor's occlusion is skipped far from the scene's box, where nothing can occlude it; a plane
    reaches out of the box, so beside a wall the floor takes its taps there too."""
    from test_shading import _occlusion_renderer

    wall = copper.plane((1, 0, 0), -2.0)  # the solid x <= -2
    scene = Scene(Group(children=[wall, copper.sphere(0.5, position=(0, -0.5, 0))]), floor=True,
                  camera=Camera(target=(-1, -1, 0), yaw=60, pitch=35, distance=9))
    scene.render.floor_height, scene.render.shadows, scene.render.ambient_occlusion = -1.0, False, 1.0
    size = (96, 64)
    culled, plain = (_occlusion_renderer(c).render(scene, size) for c in (True, False))
    assert (culled.ids == plain.ids).all() and 0 in plain.ids and wall.id in plain.ids
    assert np.abs(culled.color.astype(int) - plain.color.astype(int)).max() <= 1
    scene.render.ambient_occlusion = 0.0
    bare = _occlusion_renderer(False).render(scene, size)
    darker = (plain.ids == 0) & (np.abs(plain.color.astype(int) - bare.color.astype(int)).max(axis=-1) > 2)
    assert darker.sum() > 20  # the wall darkens the floor along its foot
