"""Mesh nodes: a triangle mesh's distance grid against exact answers (whole and damaged meshes), the GPU
against the numpy twin, export of an imported mesh, scene files with relative paths, hashes and embedded
grids, and every kind of bad mesh file refused with the scene left as it was."""

import json
import math
import threading
import warnings

import numpy as np
import pytest
import trimesh

import copper
from copper.gpu.field import FieldEvaluator
from copper.scene import MeshShape, SceneError, mesh_grid
from copper.sdf import mesh_field as mf

RES = 24


def exact_distance(tri: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Unsigned distance of points to a triangle soup, by brute force (every point against every triangle)."""
    out = np.empty(len(p))
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ba, cb, ac = b - a, c - b, a - c
    nor = np.cross(ba, ac)
    k = dict(ba=ba, cb=cb, ac=ac, nor=nor, sba=np.cross(ba, nor), scb=np.cross(cb, nor), sac=np.cross(ac, nor),
             iba=1 / mf._dot(ba, ba), icb=1 / mf._dot(cb, cb), iac=1 / mf._dot(ac, ac), inor=1 / mf._dot(nor, nor))
    step = max(1, 400_000 // len(tri))
    for s in range(0, len(p), step):
        q = p[s:s + step]
        rep = {n: np.tile(v, (len(q), 1)) if v.ndim == 2 else np.tile(v, len(q)) for n, v in k.items()}
        d2 = mf.point_triangle_d2(np.repeat(q, len(tri), 0), np.tile(a, (len(q), 1)), np.tile(b, (len(q), 1)),
                                  np.tile(c, (len(q), 1)), rep)
        out[s:s + step] = np.sqrt(d2.reshape(len(q), -1).min(axis=1))
    return out


MESHES = {
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=2, radius=1.0),
    "box": lambda: trimesh.creation.box((2.0, 1.4, 1.0)).subdivide().subdivide(),
    "torus": lambda: trimesh.creation.torus(1.0, 0.35, 32, 16),
}


def check_grid(grid, centre, reference: trimesh.Trimesh, rng, faces=None) -> tuple[float, int]:
    """(largest error within a cell of the surface, in cells; samples of wrong sign farther than a cell) of
    the grid's field against the exact signed distance at random points around its box: the distance to
    the triangles ``faces`` of the reference's vertices (all its faces by default), inside the reference."""
    half = np.asarray(grid.half)
    q = rng.uniform(-1.2 * half, 1.2 * half, (1500, 3))
    tri = reference.vertices[reference.faces] - centre
    d_ref = exact_distance(tri, q)
    d = d_ref if faces is None else exact_distance(reference.vertices[faces] - centre, q)
    sd = np.where(np.abs(mf.winding_numbers(tri, q)) > 0.5, -d, d)
    v = mf.sample(grid, q)
    near = d < grid.cell
    assert near.sum() > 100
    wrong = (np.sign(v) != np.sign(sd)) & (d_ref > grid.cell)  # the band is the reference surface's
    return float(np.abs(np.abs(v) - d)[near].max() / grid.cell), int(np.sum(wrong))


@pytest.mark.parametrize("name", sorted(MESHES))
def test_known_meshes_within_half_a_cell(name, rng):
    m = MESHES[name]()
    grid, centre = mf.build_grid(m.vertices, m.faces, RES)
    error, wrong = check_grid(grid, centre, m, rng)
    assert error < 0.5 and wrong == 0


@pytest.mark.parametrize("name", sorted(MESHES))
def test_damaged_meshes_keep_their_sign(name, rng):
    """5 % of the faces removed, 5 % of the rest flipped, some duplicated: still right outside a cell."""
    m = MESHES[name]()
    f = m.faces[np.sort(rng.permutation(len(m.faces))[: int(0.95 * len(m.faces))])].copy()
    flip = rng.random(len(f)) < 0.05
    f[flip] = f[flip][:, ::-1]
    f = np.concatenate([f, f[:10]])
    grid, centre = mf.build_grid(m.vertices, f, RES)
    _, wrong = check_grid(grid, centre, m, rng, faces=f)
    assert wrong == 0


def test_several_shells_and_a_shell_inside_out(rng):
    a = trimesh.creation.icosphere(2, radius=0.8)
    b = trimesh.creation.icosphere(2, radius=0.8)
    b.apply_translation((1.0, 0, 0))  # overlapping: the overlap is inside both (winding number 2)
    c = trimesh.creation.box((0.5, 0.5, 0.5))
    c.apply_translation((3.0, 0, 0))
    c.invert()  # a separate shell, inside out
    soup = trimesh.util.concatenate([a, b, c])
    grid, centre = mf.build_grid(soup.vertices, soup.faces, 32)
    probe = np.array([[0.5, 0, 0], [0, 0, 0], [1.2, 0, 0], [3.0, 0, 0], [2.2, 0, 0], [0.5, 1.5, 0]]) - centre
    d = mf.sample(grid, probe)
    assert np.all(d[:4] < 0) and np.all(d[4:] > 0)


def test_far_field_is_a_lower_bound_and_outside_the_box_too(rng):
    m = MESHES["torus"]()
    grid, centre = mf.build_grid(m.vertices, m.faces, RES)
    q = rng.uniform(-4, 4, (3000, 3))
    d = exact_distance(m.vertices[m.faces] - centre, q)
    v = mf.sample(grid, q)
    far = d > 2 * grid.cell
    assert np.all(v[far] <= d[far] + 1e-6)  # sphere tracing never steps past the surface
    box = np.linalg.norm(np.maximum(np.abs(q) - np.asarray(grid.half), 0), axis=1)
    assert np.all(v[box > 0] >= box[box > 0] - 1e-9)  # and the box culling stays exact
    out = box > 0  # outside the box: at least the box's distance plus the margin of PAD cells
    assert np.all(v[out] >= box[out] + mesh_grid.PAD * grid.cell - 1e-9)
    assert np.any(v[out] > box[out] + mesh_grid.PAD * grid.cell + 0.1 * grid.cell)  # near it, more


@pytest.fixture
def torus_file(tmp_path):
    path = tmp_path / "parts" / "ring.stl"
    path.parent.mkdir()
    MESHES["torus"]().apply_translation((0.5, 0.25, 0)).export(path)
    return path


def test_gpu_equals_the_numpy_twin_in_a_blended_scene(torus_file, rng):
    ring = copper.mesh_shape(torus_file, RES, rotation=(0.9, 0.3, 0.1, 0.2), scale=1.3)
    assert np.allclose(ring.position, (0.5, 0.25, 0), atol=1e-6)  # where the file puts it
    scene = copper.union(ring, copper.sphere(0.5).translated(1.5, 0, 0).smooth(0.3)) - copper.box(0.4)
    p = rng.uniform(-2.5, 2.5, (20000, 3))
    ref = copper.sdf.distance(scene, p)
    assert np.abs(FieldEvaluator().distances(scene, p) - ref).max() < 1e-4
    assert np.abs(copper.distance(scene, p) - ref).max() < 1e-4  # the culled, BVH path too
    # a copy shares its grid in the atlas, and the renderer's image shows the ring's id
    two = copper.union(ring, ring.translated(0, 2.5, 0))
    frame = copper.render(copper.Scene.of(two), (64, 48), frame=True)
    assert {n.id for n in copper.Scene.of(two).root.children} <= set(np.unique(frame.ids).tolist())


def test_the_atlas_packs_grids_apart_within_the_limit():
    from copper.gpu.mesh_atlas import pack

    assert pack([(22, 69, 69)], 2048) == ([(0, 0, 0)], (22, 69, 69))  # one grid: its own atlas
    rng = np.random.default_rng(5)
    extents = [tuple(int(v) for v in rng.integers(2, 60, 3)) for _ in range(30)]
    for limit in (128, 256, 2048):
        corners, size = pack(extents, limit)
        assert max(size) <= limit and len(corners) == len(extents)
        boxes = [(np.array(c), np.array(c) + e) for c, e in zip(corners, extents)]
        assert all((lo >= 0).all() and (hi <= size).all() for lo, hi in boxes)
        for j, (lo, hi) in enumerate(boxes):  # no two overlap
            assert not any((np.maximum(lo, lo2) < np.minimum(hi, hi2)).all() for lo2, hi2 in boxes[j + 1:])
    assert 0.3 < sum(np.prod(e) for e in extents) / np.prod(pack(extents, 2048)[1])  # not mostly empty
    with pytest.raises(ValueError, match="do not fit"):
        pack(extents, 64)  # more texels than 64³
    with pytest.raises(ValueError, match="exceeds the device's 3D texture limit of 40"):
        pack([(41, 2, 2)], 40)


@pytest.mark.parametrize("diagonal", [False, True])
def test_two_grids_of_different_sizes_each_render_as_their_twin(torus_file, tmp_path, rng, monkeypatch, diagonal):
    """Two mesh grids of different sizes share the atlas: each is sampled from its own place (as packed, and
    placed apart along every axis of the texture) as the numpy twin samples it, and the renderer shows both."""
    from copper.gpu import mesh_atlas

    if diagonal:  # corners offset along all three texel axes, so each axis of a grid's corner is read
        def diagonal_pack(extents, limit):
            ends = np.cumsum(np.array([(0, 0, 0), *extents]), axis=0)
            return [tuple(int(v) for v in c) for c in ends[:-1]], tuple(int(v) for v in ends[-1])
        monkeypatch.setattr(mesh_atlas, "pack", diagonal_pack)
    ball_file = tmp_path / "ball.stl"
    MESHES["box"]().export(ball_file)
    ring = copper.mesh_shape(torus_file, RES, position=(-0.8, 0, 0))
    block = copper.mesh_shape(ball_file, 12, position=(1.3, 0.2, 0))
    assert ring.grid.dims != block.grid.dims
    scene = copper.union(ring, block)
    p = np.concatenate([rng.uniform(-1.2, 1.2, (4000, 3)) * np.asarray(n.grid.half) * 1.1 + n.position
                        for n in (ring, block)])
    ref = copper.sdf.distance(scene, p)
    assert np.abs(FieldEvaluator().distances(scene, p) - ref).max() < 1e-4
    frame = copper.render(copper.Scene.of(scene), (64, 48), frame=True)
    assert {n.id for n in copper.Scene.of(scene).root.children} <= set(np.unique(frame.ids).tolist())


def test_an_edit_that_adds_or_removes_a_grid_rewrites_the_atlas(torus_file, tmp_path):
    """Adding a mesh node of another grid to a drawn scene (a patch) packs both grids; the renderer binds the
    new atlas and draws the node; removing the first leaves only the second."""
    from copper.gpu.renderer import Renderer

    box_file = tmp_path / "block.stl"
    MESHES["box"]().export(box_file)
    scene = copper.Scene.of(copper.union(copper.mesh_shape(torus_file, RES, position=(-0.8, 0, 0)),
                                         copper.sphere(0.3, position=(0, 1.5, 0))))
    ring = scene.root.children[0]
    r = Renderer()
    r.render(scene, (48, 32))
    assert r.scene.atlas.grids == [ring.grid]
    block = scene.add(copper.mesh_shape(box_file, 12, position=(1.3, 0.2, 0)))
    frame = r.render(scene, (48, 32))
    assert r.scene.atlas.grids == [ring.grid, block.grid] and r.scene.last_update == "patched"
    assert {ring.id, block.id} <= set(np.unique(frame.ids).tolist())
    scene.remove(ring)
    frame = r.render(scene, (48, 32))
    assert r.scene.atlas.grids == [block.grid] and ring.id not in np.unique(frame.ids)
    assert block.id in np.unique(frame.ids)


def test_export_of_an_imported_mesh_is_watertight_and_close(torus_file):
    from scipy.spatial import cKDTree

    ring = copper.mesh_shape(torus_file, 32)
    out = copper.mesh(ring, resolution=64)
    assert out.is_watertight and out.is_winding_consistent and out.volume > 0
    original = trimesh.load(torus_file)
    a, b = original.sample(20000, seed=1), out.sample(20000, seed=1)
    hausdorff = max(cKDTree(a).query(b)[0].max(), cKDTree(b).query(a)[0].max())
    assert hausdorff < ring.grid.cell, (hausdorff, ring.grid.cell)


def test_scene_file_refers_by_relative_path_and_hash(torus_file, tmp_path):
    ring = copper.mesh_shape(torus_file, RES)
    scene_path = tmp_path / "scene.copper.json"
    copper.save(copper.Scene.of(copper.union(ring, copper.sphere(0.3))), scene_path)
    entry = json.loads(scene_path.read_text())["root"]["children"][0]
    assert entry["type"] == "mesh" and entry["path"] == "parts/ring.stl" and "grid" not in entry
    assert entry["digest"] == mf.file_digest(torus_file.read_bytes())
    # the folder moves as a whole: the path still resolves
    moved = tmp_path.parent / (tmp_path.name + "-moved")
    tmp_path.rename(moved)
    back = copper.load(moved / "scene.copper.json").root.children[0]
    assert back.path == str(moved / "parts" / "ring.stl") and back.digest == ring.digest
    # missing or changed without a saved grid: an error naming the mesh file, no scene
    (moved / "parts" / "ring.stl").write_bytes(b"solid x\nendsolid x\n")
    with pytest.raises(SceneError, match=r"ring\.stl: the file changed"):
        copper.load(moved / "scene.copper.json")
    (moved / "parts" / "ring.stl").unlink()
    with pytest.raises(SceneError, match=r"ring\.stl: no such file"):
        copper.load(moved / "scene.copper.json")


def test_embedded_grid_opens_without_the_mesh(torus_file, tmp_path):
    ring = copper.mesh_shape(torus_file, RES, embed=True)
    path = copper.save(copper.Scene.of(copper.union(ring)), tmp_path / "s.copper.json")
    torus_file.unlink()
    mesh_grid.GRIDS.clear()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        back = copper.load(path).root.children[0]
    assert any("ring.stl: no such file; using the grid saved" in str(w.message) for w in caught)
    assert np.array_equal(back.grid.values, ring.grid.values) and back.grid.cell == ring.grid.cell
    # a damaged grid entry is an error naming the field
    text = path.read_text()
    data = json.loads(text)
    data["root"]["children"][0]["grid"]["dims"][0] += 1
    path.write_text(json.dumps(data))
    with pytest.raises(SceneError, match=r"root\.children\[0\]\.grid"):
        copper.load(path)


def _bad_files(tmp_path):
    nan = trimesh.creation.box()
    v = np.array(nan.vertices)
    v[3, 1] = np.nan
    (tmp_path / "nan.obj").write_text("\n".join([*(f"v {a} {b} {c}" for a, b, c in v),
                                                 *(f"f {a + 1} {b + 1} {c + 1}" for a, b, c in nan.faces)]))
    (tmp_path / "empty.stl").write_bytes(b"")
    (tmp_path / "text.stl").write_text("this is not a mesh at all\n" * 20)  # read as an empty ASCII STL
    (tmp_path / "nofaces.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    (tmp_path / "image.glb").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(200))
    (tmp_path / "wrong.ply").write_bytes(trimesh.creation.box().export(file_type="stl"))
    (tmp_path / "flat.obj").write_text("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n")
    (tmp_path / "part.step").write_text("ISO-10303-21;")
    return {"nan.obj": "NaN", "empty.stl": "empty", "text.stl": "no triangles", "nofaces.obj": "no triangles",
            "image.glb": "GLB", "wrong.ply": "PLY", "flat.obj": "one point", "part.step": "not a mesh file",
            "missing.stl": "no such file"}


def test_bad_meshes_are_refused_and_the_scene_stays(tmp_path):
    scene = copper.Scene.of(copper.union(copper.sphere(1)))
    before = copper.scene.files.dumps(scene)
    for name, reason in _bad_files(tmp_path).items():
        with pytest.raises(SceneError, match=reason) as e:
            scene.root.add(copper.mesh_shape(tmp_path / name, RES))
        assert name in str(e.value)
    assert copper.scene.files.dumps(scene) == before
    with pytest.raises(ValueError, match="resolution"):
        copper.mesh_shape(tmp_path / "x.stl", 4)


def test_progress_and_cancel(torus_file):
    seen = []
    copper.mesh_shape(torus_file, 16, progress=lambda f, stage: seen.append((f, stage)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0 and {"distance", "sign"} <= {s for _, s in seen}
    stop = threading.Event()
    stop.set()
    with pytest.raises(mf.MeshCancelled):
        copper.mesh_shape(torus_file, 16, cancel=stop)
    with pytest.raises(mf.MeshCancelled):
        copper.mesh_shape(torus_file, 16, progress=lambda f, s: f < 0.3)


def test_resolution_sets_the_cell(torus_file):
    ring = copper.mesh_shape(torus_file, 20)
    assert math.isclose(ring.grid.cell, 2.7 / 20, rel_tol=1e-6)  # the torus spans 2 * (1 + 0.35)
    assert max(ring.grid.dims) == 20 + 1 + 2 * mesh_grid.PAD
    assert isinstance(ring, MeshShape) and ring.resolution == 20


def test_modeler_imports_a_mesh_and_refuses_a_bad_one(torus_file, tmp_path, monkeypatch):
    monkeypatch.setenv("COPPER_CONFIG_DIR", str(tmp_path / "config"))
    from app_driver import Driver, reset

    app = reset(Driver(tmp_path)).app
    doc = app.doc
    before = len(list(doc.scene.root.walk()))
    node = doc.import_mesh(torus_file, 16)
    assert isinstance(node, MeshShape) and doc.selected == {node.id} and doc.unsaved
    assert len(list(doc.scene.root.walk())) == before + 1
    doc.undo()
    assert len(list(doc.scene.root.walk())) == before
    (tmp_path / "bad.stl").write_bytes(b"")
    state = copper.scene.files.dumps(doc.scene)
    assert doc.import_mesh(tmp_path / "bad.stl") is None
    assert "bad.stl: the file is empty" in app.messages.errors[-1]
    assert copper.scene.files.dumps(doc.scene) == state


def test_an_endless_stream_is_not_read_without_limit(tmp_path, monkeypatch):
    import os

    from copper.sdf import mesh_field

    fifo = tmp_path / "endless.stl"  # a size of 0 on disk, and twice the limit behind it
    os.mkfifo(fifo)

    def write_forever():
        try:
            with open(fifo, "wb") as w:
                for _ in range(16 * 16):
                    w.write(b"solid    " * 7282)  # 64 KiB
        except (BrokenPipeError, OSError):
            pass  # the reader stopped

    writer = threading.Thread(target=write_forever, daemon=True)
    writer.start()
    monkeypatch.setattr(mesh_field, "MAX_MESH_BYTES", 8 << 20)
    with pytest.raises(SceneError, match="mesh files are at most 8 MiB"):
        copper.mesh_shape(fifo)
    writer.join(5)
    assert not writer.is_alive()


def _damaged(m, rng):
    f = m.faces[np.sort(rng.permutation(len(m.faces))[: int(0.95 * len(m.faces))])].copy()
    flip = rng.random(len(f)) < 0.05
    f[flip] = f[flip][:, ::-1]
    return np.concatenate([f, f[:10]])


def _triangle_set(vertices, faces) -> set:
    return {tuple(sorted(map(tuple, t))) for t in np.asarray(vertices)[faces].round(12).tolist()}


def test_clean_merges_a_triangle_soup_and_drops_bad_faces():
    """An STL-like soup (3 vertices a face, some at -0.0) with duplicate faces in other corner orders, a
    face with a repeated corner and a zero-area one cleans to the indexed mesh it came from."""
    m = MESHES["box"]()  # corners at 0: -0.0 and 0.0 must merge
    soup = m.vertices[m.faces].reshape(-1, 3)
    soup = np.where(soup == 0, np.where(np.arange(len(soup))[:, None] % 2, -0.0, 0.0), soup)
    assert np.signbit(soup).sum() > np.signbit(m.vertices[m.faces]).sum()
    f = np.arange(len(soup)).reshape(-1, 3)
    a, b, c = m.faces[0]
    extra = np.array([f[3][[1, 2, 0]], f[5][[2, 1, 0]], [f[0, 0], f[0, 0], f[0, 1]]])
    mid = len(soup)  # a zero-area face: the midpoint of an edge
    soup = np.concatenate([soup, [(m.vertices[a] + m.vertices[b]) / 2]])
    extra = np.concatenate([extra, [[f[0, 0], f[0, 1], mid]]])
    v, faces = mf.clean(soup, np.concatenate([f, extra]))
    assert len(v) == len(m.vertices) and len(faces) == len(m.faces)
    assert _triangle_set(v, faces) == _triangle_set(m.vertices, m.faces)
    assert trimesh.Trimesh(v, faces, process=False).is_winding_consistent


def test_first_equal_survives_a_hash_collision_and_large_indices():
    """Two points crafted to share the merge's 64-bit hash stay apart; faces naming vertices past the
    single-key limit are deduplicated as below it."""
    x1, y1, x2, z = 3, 5, 11, 7
    a, b = -7046029254386353131, -4658895280553007687
    wrap = lambda n: (n + (1 << 63)) % (1 << 64) - (1 << 63)  # noqa: E731
    y2 = wrap(((x1 * a) ^ (y1 * b) ^ (x2 * a)) % (1 << 64) * pow(b % (1 << 64), -1, 1 << 64))
    bits = np.array([[x1, y1, z], [x2, y2, z], [x1, y1, z], [x2, y2, z]], np.int64)
    h = [wrap(wrap(r[0] * a) ^ wrap(r[1] * b)) for r in bits.tolist()]
    assert h[0] == h[1]  # the collision is real
    assert mf._first_equal(bits.view(np.float64)).tolist() == [0, 1, 0, 1]
    f = MESHES["torus"]().faces
    f = np.concatenate([f, f[:5][:, ::-1], f[7:9][:, [1, 2, 0]]])
    keep = mf._first_of_each(f)
    assert keep.sum() == len(f) - 7 and keep[: len(f) - 7].all()
    assert np.array_equal(mf._first_of_each(f + 3_000_000), keep)


@pytest.mark.parametrize("name", sorted(MESHES))
def test_gpu_builder_gives_the_cpu_grid(name, rng):
    from copper.gpu import mesh_build

    m = MESHES[name]()
    for faces in (m.faces, _damaged(m, rng)):
        cpu, c_cpu = mf.build_grid(m.vertices, faces, RES)
        gpu, c_gpu = mesh_build.build_grid(m.vertices, faces, RES)
        assert np.array_equal(c_cpu, c_gpu) and gpu.dims == cpu.dims and gpu.origin == cpu.origin
        assert np.abs(gpu.values - cpu.values).max() < 1e-5 * cpu.cell  # signs too: a flip would be 2|d|


def test_gpu_builder_reports_progress_and_cancels():
    from copper.gpu import mesh_build

    m = MESHES["torus"]()
    seen = []
    mesh_build.build_grid(m.vertices, _damaged(m, np.random.default_rng(3)), 16,
                          progress=lambda f, stage: seen.append((f, stage)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert {"distance", "sign", "winding"} <= {s for _, s in seen}
    stop = threading.Event()
    stop.set()
    with pytest.raises(mf.MeshCancelled):
        mesh_build.build_grid(m.vertices, m.faces, 16, cancel=stop)
    with pytest.raises(mf.MeshCancelled):
        mesh_build.build_grid(m.vertices, m.faces, 16, progress=lambda f, s: s != "sign")


def test_builder_choice(monkeypatch):
    from copper.gpu import mesh_build

    monkeypatch.setenv("COPPER_MESH_GRID", "cpu")
    assert mesh_build.choose() is mf.build_grid
    monkeypatch.setenv("COPPER_MESH_GRID", "gpu")
    assert mesh_build.choose() is not mf.build_grid
    monkeypatch.setenv("COPPER_MESH_GRID", "auto")
    assert (mesh_build.choose() is mf.build_grid) == mesh_build.software()


def test_modeler_imports_in_the_background_and_cancel_leaves_the_scene(torus_file, tmp_path, monkeypatch):
    monkeypatch.setenv("COPPER_CONFIG_DIR", str(tmp_path / "config"))
    from app_driver import Driver, reset

    from copper.app import import_job

    d = reset(Driver(tmp_path))
    app = d.app
    state = copper.scene.files.dumps(app.doc.scene)
    gate = threading.Event()  # holds the job at its first progress report, so the frames see it running
    real = import_job.ImportJob._progress
    monkeypatch.setattr(import_job.ImportJob, "_progress", lambda job, f, s: (gate.wait(30), real(job, f, s)))
    assert app.importer.start(torus_file, 16)
    d.frame()
    assert app.importer.running() and app._modal()
    d.key("Escape")  # the progress window's Cancel
    gate.set()
    assert app.importer.wait(30)
    d.frame()
    assert not app.importer.running() and copper.scene.files.dumps(app.doc.scene) == state
    assert "cancelled" in app.messages.status
    # a bad file: reported, the scene unchanged
    (tmp_path / "bad.stl").write_bytes(b"")
    app.importer.start(tmp_path / "bad.stl", 16)
    app.importer.wait(30)
    d.frame()
    assert "bad.stl: the file is empty" in app.messages.errors[-1]
    assert copper.scene.files.dumps(app.doc.scene) == state
    app.messages.errors.clear()
    # and a good one: the node added, selected, one undo step
    before = len(list(app.doc.scene.root.walk()))
    app.importer.start(torus_file, 16)
    app.importer.wait(60)
    d.frame()
    node = app.doc.scene.find(next(iter(app.doc.selected)))
    assert isinstance(node, MeshShape) and len(list(app.doc.scene.root.walk())) == before + 1
    app.doc.undo()
    assert copper.scene.files.dumps(app.doc.scene) == state
