"""Modifiers on the GPU: the interpreter against the numpy twin on random scenes, culling and the world
grid exact, incremental updates and the specialiser on their safe paths, renders of twisted and bent
shapes without holes, a twisted part exported watertight, and a million copies rendered and exported."""

from __future__ import annotations

import numpy as np
import pytest
from random_scenes import random_primitive, random_scene

import copper
from copper import X, Y, Z, sdf
from copper.gpu import grid as world_grid
from copper.gpu import modifier_records, specialise
from copper.gpu.device import device as default_device
from copper.gpu.field import FieldEvaluator
from copper.gpu.program import encode
from copper.gpu.renderer import Renderer
from copper.gpu.scene_buffers import SceneBuffers
from copper.scene import Camera, Scene
from copper.scene.modifiers import Round, Twist

TOL = 1e-4


def _points(rng, scene, n=3000):
    lo, hi = sdf.shape_bounds(scene)
    return rng.uniform(lo - 1, hi + 1, (n, 3))


@pytest.mark.parametrize("seed", range(24))
def test_gpu_field_matches_numpy_on_random_scenes_with_modifiers(seed):
    """Half the nodes carry one to three random modifiers, among nested groups, rotations and scales (a
    third of the scenes with non-uniform scales and the profile solids too)."""
    rng = np.random.default_rng(100 + seed)
    mixed = dict(stretch=True, solids=True) if seed % 3 == 1 else {}
    scene = random_scene(rng, n=int(rng.integers(3, 8)), depth=2, modified=0.5, **mixed)
    if sdf.shape_bounds(scene) is None:
        pytest.skip("this draw draws nothing")
    p = _points(rng, scene)
    d_gpu, rgb_gpu, id_gpu = copper.field(scene, p)
    d_ref, rgb_ref, id_ref = sdf.evaluate(scene, p)
    finite = d_ref < 1e9
    near = finite & (np.abs(d_ref) < 0.25)
    assert np.max(np.abs(d_gpu[near] - d_ref[near]), initial=0) < TOL
    # away from the surface a copy window may flip at a float32 rounding; the value is then still a bound
    assert np.mean(np.abs(d_gpu[finite] - d_ref[finite]) < TOL) > 0.999
    assert np.all(d_gpu[~finite] > 1e9)
    same = id_gpu == id_ref
    assert same.mean() > 0.995
    assert np.max(np.abs(rgb_gpu[same] - rgb_ref[same])) < 1e-3


def test_every_kind_reaches_the_gpu():
    """One scene with every kind, several on one node and nested, against the twin near its surface."""
    inner = (copper.sphere(0.4).rounded(0.05).translated(0.8, 0, 0) | copper.box(0.25)).repeated_polar(5, Y)
    part = inner.repeated(count=(2, 1, 2), spacing=(3.5, 0, 3.5)).twisted(0.1, Y).scaled(0.8)
    bar = copper.box((1.2, 0.15, 0.3)).bent(0.6, Z, X).shell(0.04).elongated(0, 0.2, 0).translated(0, 2, 0)
    half = copper.torus(0.5, 0.15).translated(0.7, 0, 0).mirrored(X, k=0.2).rotated(40, X).translated(0, -2, 0)
    scene = Scene.of(copper.group(part, bar, half))
    kinds = {m.kind for n in scene.nodes() for m in n.modifiers}
    assert kinds == {"round", "shell", "elongate", "mirror", "repeat", "polar", "twist", "bend"}
    p = _points(np.random.default_rng(5), scene, 20000)
    d_gpu = copper.distance(scene, p)
    d_ref = sdf.distance(scene, p)
    near = np.abs(d_ref) < 0.25
    assert near.sum() > 1000 and np.max(np.abs(d_gpu[near] - d_ref[near])) < TOL


def test_culling_and_the_world_grid_keep_the_field():
    """The BVH's culling gives the brute-force field, and the grid's pruned field is it near the surface."""
    brute, pruned = FieldEvaluator(accelerate=False), FieldEvaluator(grid=True)
    for seed in range(4):
        rng = np.random.default_rng(200 + seed)
        scene = random_scene(rng, n=10, depth=2, modified=0.4)
        for _ in range(12):  # enough items for a grid of many cells
            scene.add(random_primitive(rng, modified=0.4).copy(op="union"))
        p = _points(rng, scene, 6000)
        exact = copper.distance(scene, p)
        assert np.max(np.abs(exact - brute.evaluate(scene, p)[0])) < 1e-5
        near = np.abs(exact) < 0.2
        grid_d = pruned.distances(scene, p)
        assert np.max(np.abs(grid_d[near] - exact[near])) < 1e-5
        assert np.all(grid_d <= exact + 1e-5)  # elsewhere a lower bound


def test_a_modified_group_is_listed_whole_in_the_grid():
    wide = copper.group(*[copper.sphere(0.3).translated(x, 0, 0) for x in range(-6, 7)]).twisted(0.05, X)
    scene = Scene.of(copper.group(wide, *[copper.box(0.2).translated(0, 2, z) for z in range(-6, 7)]))
    program = encode(scene, flat=True)
    plan = world_grid.plan(program)
    items = program.items
    g = int(np.flatnonzero(items.modified & items.group)[0])
    assert plan.leaf[g] and plan.listed[g]
    assert not plan.active[items.parent == g].any()  # its children are never listed on their own


def test_edits_in_or_of_modified_nodes_rebuild_and_others_patch_bit_for_bit():
    device = default_device()
    rng = np.random.default_rng(9)
    scene = random_scene(rng, n=10, depth=2)
    twisted = copper.group(copper.box((0.3, 1, 0.1)), copper.sphere(0.2).translated(0.5, 0, 0)).twisted(0.3)
    scene.add(twisted)
    buffers = SceneBuffers(device, grid=True)
    buffers.update(scene)
    plain = next(n for n in scene.root.children if not n.modifiers and isinstance(n, copper.Primitive))
    for node, change, how in [
        (plain, dict(position=(0.3, 0.2, 0.1)), "patched"),
        (twisted, dict(position=(0.0, 0.5, 0.0)), "built"),
        (twisted.children[0], dict(size=(0.3, 1.2, 0.1)), "built"),
        (twisted, dict(modifiers=(Twist(0.4), Round(0.05))), "built"),
        (plain, dict(color=(0.1, 0.9, 0.2)), "patched"),
    ]:
        for name, value in change.items():
            setattr(node, name, value)
        buffers.update(scene)
        assert buffers.last_update == how, (node.name, change)
        full = encode(scene, flat=True)
        assert buffers.program.data.tobytes() == full.data.tobytes()
        assert buffers.program.modifiers.tobytes() == full.modifiers.tobytes()
        assert world_grid.pack(buffers.cells).tobytes() == world_grid.build(
            full, frame=buffers.cells.frame).words.tobytes()
    buffers.update(scene, {twisted.children[0].id})  # selecting inside a modified node: rebuilt too
    assert buffers.last_update == "built"


def test_scenes_with_modifiers_keep_the_interpreter():
    assert specialise.structure(encode(Scene.of(copper.sphere(1)), flat=True)) is not None
    assert specialise.structure(encode(Scene.of(copper.sphere(1).rounded(0.1)), flat=True)) is None


def _reference_hits(shape, camera, size, step):
    """Depth of the first point each pixel's centre ray finds inside the shape, sampling every ``step``
    (world units) through the shape's box with the exact field: a march that cannot step over anything."""
    w, h = size
    lo, hi = sdf.shape_bounds(shape)
    rays = [camera.ray(x + 0.5, y + 0.5, w, h) for y in range(h) for x in range(w)]
    origin = rays[0][0]
    dirs = np.array([r[1] for r in rays])
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (lo - origin) / dirs, (hi - origin) / dirs
    t0 = np.maximum(np.max(np.minimum(a, b), axis=1), 0.0)
    t1 = np.min(np.maximum(a, b), axis=1)
    n = int(np.ceil(np.nanmax(t1 - t0) / step)) + 1
    ts = t0[:, None] + step * np.arange(n)[None, :]
    pts = origin + dirs[:, None, :] * ts[:, :, None]
    d = FieldEvaluator(accelerate=False).distances(shape, pts.reshape(-1, 3)).reshape(len(rays), n)
    inside = (d < 0) & (ts <= t1[:, None])
    first = np.argmax(inside, axis=1)
    depth = np.where(inside.any(axis=1), ts[np.arange(len(rays)), first], np.inf)
    return depth.reshape(h, w)


@pytest.mark.parametrize("name", ["twist", "bend", "twist and bend"])
def test_renders_of_twisted_and_bent_shapes_have_no_holes(name):
    shape = {
        "twist": lambda: copper.box((0.7, 1.5, 0.12)).twisted(0.45, Y),
        "bend": lambda: copper.box((1.6, 0.12, 0.4)).bent(0.9, Z, X),
        "twist and bend": lambda: copper.box((0.15, 1.6, 0.5)).twisted(0.3, Y).bent(0.5, Z, Y),
    }[name]()
    scene = Scene.of(shape, floor=False)
    scene.render.shadows = False
    size = (72, 54)
    # framed on the solid itself (its box, a cylinder's about the axis of the turn, is much larger)
    lo, hi = sdf.shape_bounds(shape)
    g = np.random.default_rng(0).uniform(lo, hi, (200000, 3))
    solid = g[sdf.distance(shape, g) < 0]
    scene.camera = Camera(yaw=35, pitch=20).fit((solid.min(axis=0), solid.max(axis=0)), size[0] / size[1])
    frame = Renderer().render(scene, size)
    brute = Renderer(accelerate=False).render(scene, size)
    step = 0.004
    ref = _reference_hits(scene, scene.camera, size, step)
    hit, ref_hit = frame.ids > 0, np.isfinite(ref)
    assert 0.08 < ref_hit.mean() < 0.9
    # away from the silhouette (where a pixel's centre grazes the surface) every pixel agrees
    pad = np.pad(ref_hit, 1, mode="edge")
    ring = np.zeros_like(ref_hit)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            ring |= pad[1 + dy:1 + dy + ref_hit.shape[0], 1 + dx:1 + dx + ref_hit.shape[1]] != ref_hit
    assert not np.any((hit != ref_hit) & ~ring), "holes (or false hits) inside the shape's image"
    both = hit & ref_hit & ~ring
    err = np.abs(frame.depth[both] - ref[both])  # (grazing rays: a small miss along the normal is long)
    assert np.mean(err < 2 * step) > 0.98 and err.max() < 10 * step
    assert (frame.ids == brute.ids).mean() >= 0.999


def test_a_twisted_part_exports_watertight_within_a_voxel(tmp_path):
    from scipy.spatial import cKDTree

    from copper.meshing import export

    part = (copper.box((0.5, 1.2, 0.2)) - copper.cylinder(0.12, 2).rotated(90, X)).twisted(0.3, Y)
    stats = {}
    m = export(part, tmp_path / "twisted.stl", 48, stats=stats)
    voxel = stats["voxel"]
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert (tmp_path / "twisted.stl").stat().st_size > 10000
    # each vertex lies within a voxel of the surface: the field changes sign across it along its normal
    v, nrm = m.vertices, m.vertex_normals
    inner, outer = sdf.distance(part, v - voxel * nrm), sdf.distance(part, v + voxel * nrm)
    assert np.mean((inner < 0) & (outer > 0)) > 0.99
    assert np.max(np.abs(sdf.distance(part, v))) < voxel
    # and the surface within a voxel of the mesh: points near the zero set against its vertices
    lo, hi = sdf.shape_bounds(part)
    g = np.random.default_rng(1).uniform(lo, hi, (60000, 3))
    near = g[np.abs(sdf.distance(part, g)) < 0.1 * voxel]
    assert len(near) > 100 and np.max(cKDTree(v).query(near)[0]) < 1.5 * voxel


def test_a_million_copies_render_and_export(tmp_path):
    """One node with a 100 x 100 x 100 grid: rendered (each step evaluates a copy or a few) and exported."""
    grid = copper.sphere(0.3).repeated(count=(100, 100, 100), spacing=(1, 1, 1))
    assert grid.modifiers[0].copies == 1_000_000
    scene = Scene.of(grid, floor=False)
    size = (80, 60)
    scene.camera = copper.frame_camera(scene, size, Camera(yaw=30, pitch=25))
    scene.camera.distance *= 0.35  # in among the first copies, so that single spheres show
    frame = Renderer().render(scene, size)
    nid = scene.root.children[0].id
    hit = frame.ids == nid
    assert hit.mean() > 0.5 and set(np.unique(frame.ids)) <= {nid, -1}
    # the centre pixel's depth is the first sphere its ray meets (a march of the twin in tiny steps)
    cam = scene.camera
    o, dirn = cam.ray(size[0] / 2 + 0.5, size[1] / 2 + 0.5, *size)
    ts = np.arange(0, 200, 0.002)
    d = sdf.distance(grid, o + dirn * ts[:, None])
    assert abs(frame.depth[size[1] // 2, size[0] // 2] - ts[np.argmax(d < 0)]) < 0.005
    # the whole grid exports (its copies far below a voxel), and a corner of it resolved: 6 x 6 x 6 closed
    # spheres, those on the cut closed by it
    lo, hi = sdf.shape_bounds(grid)
    whole = copper.export_mesh(grid, tmp_path / "million.glb", 48)
    assert len(whole.faces) > 1000 and (tmp_path / "million.glb").stat().st_size > 10000
    assert np.all(whole.bounds[0] >= lo - 3) and np.all(whole.bounds[1] <= hi + 3)
    corner = copper.mesh(grid, 64, bounds=(*lo, *(lo + 5.5)))
    assert corner.is_watertight and len(corner.split(only_watertight=True)) == 216


def test_the_kinds_pipeline_keys_on_the_modifier_kinds_it_compiles_in():
    def program(*nodes):
        return encode(Scene(copper.Group(children=list(nodes))), flat=True)

    def key(*nodes):
        return specialise.kinds_key(program(*nodes))
    ball = copper.sphere(0.3)
    both = program(ball.repeated(count=(3, 1, 3), spacing=(1, 0, 1)).rounded(0.1), ball.twisted(0.2))
    codes = {name: sdf.modifiers.SPECS[name].code for name in ("repeat", "round", "twist")}
    assert modifier_records.kinds_mask(both.modifiers) == sum(1 << c for c in codes.values())
    assert modifier_records.kinds_mask(program(ball).modifiers) == 0
    assert key(ball.rounded(0.1), ball.rounded(0.2).translated(1, 0, 0)) == key(ball.rounded(0.3))
    assert key(ball.rounded(0.1)) != key(ball.twisted(0.1)) != key(ball)


@pytest.mark.parametrize("turned", [True, False])
def test_the_kinds_pipeline_draws_modified_scenes_as_the_interpreter(turned):
    box = copper.box((0.3, 1, 0.1)).twisted(0.3)
    if turned:
        box.rotation = copper.scene.transform.axis_angle((0, 0, 1), 20.0)
    scene = Scene.of(copper.group(box, copper.sphere(0.3).translated(1, 0, 0).repeated_polar(6)), floor=True)
    size = (64, 48)
    scene.camera = copper.frame_camera(scene, size, Camera(yaw=20, pitch=30))
    fast = Renderer()
    fast.render(scene, size)
    fast.settle(120)
    # moved only, the primitives are drawn by the kinds pipeline narrowed to translations (TRANSLATED)
    assert fast.specialiser.variant(fast.active_pipeline()) == (specialise.KINDS if turned else specialise.NARROW)
    drawn = fast.render(scene, size)
    brute = Renderer(accelerate=False).render(scene, size)
    assert (drawn.ids == brute.ids).mean() >= 0.999 and (drawn.ids > 0).mean() > 0.03

