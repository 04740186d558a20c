"""The primitives' table: every kind in it is known alike to the GPU, the numpy twin, the bounds, the encoder,
the seed code and the scene files; a primitive added through the table alone is too. Also the template step
and the layouts declared once."""

import numpy as np
import pytest

import copper
from copper import sdf
from copper.bench.seed_code import sdf_source
from copper.gpu import layout, shaders
from copper.gpu.field import FieldEvaluator
from copper.gpu.program import CODE_PUSH, INST, SCENE_INFO, encode
from copper.gpu.renderer import PARAMS as RENDER_PARAMS
from copper.gpu.renderer import Renderer
from copper.scene import PRIMITIVES, Camera, Group, Primitive, Scene, load, save, transform
from copper.scene import fields as f
from copper.sdf.primitives import SPECS, PrimitiveSpec, local_bounds, register, unbounded, unregister


def _posed(kind: str, rng) -> Primitive:
    """A node of ``kind`` with its default sizes, turned and moved at random."""
    q = transform.axis_angle(tuple(rng.normal(size=3)), float(rng.uniform(0, 180)))
    return PRIMITIVES[kind](rotation=q, position=tuple(rng.uniform(-0.5, 0.5, 3)), scale=1.3)


def _box_distance(p, lo, hi):
    return np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0), axis=1)


def check_kind(kind: str, rng, evaluator: FieldEvaluator) -> None:
    """What every primitive must satisfy: the GPU equals the numpy twin, the inside point is inside, the
    field is at least the distance to the box outside it, the encoder's box is the reference's, and a
    scene file keeps the node."""
    node = _posed(kind, rng)
    box = sdf.shape_bounds(node)
    lo, hi = local_bounds(kind, node.sizes())
    if unbounded(lo, hi):  # a plane: the GPU and the box far beyond any point, never culled
        assert unbounded(*box)
        box = (np.asarray(node.position) - 2, np.asarray(node.position) + 2)
    p = rng.uniform(box[0] - 0.5, box[1] + 0.5, (4000, 3))
    d_ref = sdf.distance(node, p)
    d_gpu = evaluator.distances(node, p)
    assert np.max(np.abs(d_gpu - d_ref)) < 1e-4
    assert (d_ref < 0).sum() > 20  # the points reach inside it
    local = PRIMITIVES[kind](**node.sizes())  # in its own frame
    inside = SPECS[kind].inside(**{n: np.asarray(v, float) for n, v in node.sizes().items()})
    assert sdf.distance(local, np.reshape(inside, (1, 3)))[0] < 0
    program = encode(node)
    assert program.records["code"][0, 0] == SPECS[kind].code < CODE_PUSH
    rec = program.records[0]
    if unbounded(lo, hi):
        assert np.all(np.isinf(rec["misc"][1:])) and np.all(np.isfinite(rec["box_c"]))
        assert program.unbounded and program.bounds is None
        return
    assert not program.unbounded
    assert np.allclose(rec["box_c"][:3], (box[0] + box[1]) / 2, atol=1e-5)
    assert np.allclose(rec["misc"][1:], (box[1] - box[0]) / 2, atol=1e-5)

    p = rng.uniform(lo - 1, hi + 1, (4000, 3))
    outside = _box_distance(p, lo, hi)
    assert np.all(sdf.distance(local, p)[outside > 0] >= outside[outside > 0] - 1e-9)
    # and the box is tight: the surface touches each of its six faces (a looser box would draw the same but
    # cull less)
    for axis in range(3):
        for side in (lo, hi):
            u, v = (a for a in range(3) if a != axis)
            grid = np.empty((101 * 101, 3))
            grid[:, axis] = side[axis]
            grid[:, u], grid[:, v] = (g.ravel() for g in np.meshgrid(np.linspace(lo[u], hi[u], 101),
                                                                      np.linspace(lo[v], hi[v], 101)))
            assert np.abs(sdf.distance(local, grid)).min() < 2e-3 * (hi - lo).max(), (axis, side[axis])


@pytest.fixture(scope="module")
def evaluator():
    return FieldEvaluator()


# (mesh: test_mesh_import.py; the profile solids, whose box comes from their profile: test_profiles.py)
@pytest.mark.parametrize("kind", sorted(k for k in SPECS if k in PRIMITIVES and SPECS[k].node_bounds is None))
def test_every_kind_of_the_table(kind, rng, evaluator, tmp_path):
    check_kind(kind, rng, evaluator)
    node = _posed(kind, rng)
    back = load(save(Scene(Group(children=[node])), tmp_path / "one.copper.json"))
    assert back.root.children[0] == node
    assert f"{SPECS[kind].function}(" in sdf_source(Scene(Group(children=[node])))


# -- a primitive added through the table alone -------------------------------------------------------------

class NutPrism(Primitive):
    """A hexagonal prism (the table's, under another name): axis along y, ``radius`` from the axis to the
    middle of a side, ``height`` above and below."""

    kind = "nutprism"
    SIZES = ("radius", "height")
    DEFAULTS = {"radius": 0.6, "height": 0.8}
    FIELDS = {**Primitive.FIELDS, "radius": f.positive, "height": f.positive}


def nutprism(p, radius, height):
    """Inigo Quilez's hexagonal prism, turned so that its axis is y."""
    k = np.array([-0.8660254037844386, 0.5, 0.5773502691896258])
    q = np.abs(p[:, [0, 2, 1]])
    t = 2.0 * np.minimum(q[:, :2] @ k[:2], 0.0)[:, None] * k[:2]
    xy = q[:, :2] - t
    edge = np.stack([xy[:, 0] - np.clip(xy[:, 0], -k[2] * radius, k[2] * radius), xy[:, 1] - radius], axis=1)
    d = np.stack([np.linalg.norm(edge, axis=1) * np.sign(xy[:, 1] - radius), q[:, 2] - height], axis=1)
    return np.minimum(d.max(axis=1), 0.0) + np.linalg.norm(np.maximum(d, 0.0), axis=1)


NUTPRISM_WGSL = """
fn sd_nutprism(p: vec3f, r: f32, h: f32) -> f32 {
    let k = vec3f(-0.8660254, 0.5, 0.57735027);
    let a = abs(p.xzy);
    let xy = a.xy - 2.0 * min(dot(k.xy, a.xy), 0.0) * k.xy;
    let edge = xy - vec2f(clamp(xy.x, -k.z * r, k.z * r), r);
    let d = vec2f(length(edge) * sign(xy.y - r), a.z - h);
    return min(max(d.x, d.y), 0.0) + length(max(d, vec2f(0.0)));
}
"""


@pytest.fixture
def with_nutprism(monkeypatch):
    monkeypatch.setitem(PRIMITIVES, "nutprism", NutPrism)
    corner = 2 / np.sqrt(3)  # the circumradius of a hexagon of inradius 1: corners on x, sides facing z
    register(PrimitiveSpec("nutprism", 63, nutprism, wgsl_source=NUTPRISM_WGSL,
                           bounds=lambda radius, height: (0.0, np.stack(np.broadcast_arrays(
                               radius * corner, height, radius), axis=-1))))
    yield
    unregister("nutprism")


def test_a_primitive_added_through_the_table_alone(with_nutprism, rng, tmp_path):
    # its numpy twin is right on known points: a side's middle, a corner, the cap, the centre
    node = NutPrism()
    d = sdf.distance(node, [(0, 0, 0.6), (0.6 * 2 / np.sqrt(3), 0, 0), (0, 0.8, 0), (0, 0, 0), (0, 0, 1.6)])
    assert np.allclose(d, [0, 0, 0, -0.6, 1.0], atol=1e-9)
    # the GPU (a fresh evaluator compiles the generated switch), bounds and encoder know it
    evaluator = FieldEvaluator()
    check_kind("nutprism", rng, evaluator)
    # in a scene with the others, hard and smooth: the GPU fold equals the reference
    shapes = [NutPrism(position=(0.5, 0, 0)), copper.sphere(0.7).smooth(0.3),
              NutPrism(0.3, 1.2, op="subtract", k=0.1)]
    scene = Scene(Group(children=shapes), floor=False, camera=Camera(distance=5, yaw=30, pitch=20))
    p = rng.uniform(-2, 2, (5000, 3))
    assert np.max(np.abs(evaluator.evaluate(scene, p)[0] - sdf.distance(scene, p))) < 1e-4
    # the renderer draws it: its id covers the middle of the image
    frame = Renderer().render(scene, (48, 36))
    assert shapes[0].id in set(np.unique(frame.ids[12:24, 16:32]))
    # the file round trip and the original's shader generation
    back = load(save(scene, tmp_path / "hex.copper.json"))
    assert back.root.children[0] == shapes[0] and back.root.children[2] == shapes[2]
    assert "sd_nutprism(" in sdf_source(scene)


# -- the template step and the layouts -------------------------------------------------------------------

def test_template_lines_and_values():
    text = "a\n$$ if X\nb {{ Y }}\n$$ else\nc\n$$ endif\nd\n"
    assert shaders.render(text, {"X": "true", "Y": "1"}) == "a\nb 1\nd\n"
    assert shaders.render(text, {"X": "false", "Y": "1"}) == "a\nc\nd\n"
    with pytest.raises(KeyError, match="Z"):
        shaders.render("{{ Z }}", {})


def test_one_interpreter_template_gives_both_variants():
    src = shaders.source("field.wgsl")
    assert src.count("fn scene_sample(") == 1 and src.count("fn scene_distance(") == 1
    assert "stack_slots" not in src[src.index("fn scene_distance("):]  # the distance keeps a float stack
    for spec in SPECS.values():
        assert f"const PRIM_{spec.kind.upper()}: i32 = {spec.code};" in src


def test_layouts_follow_wgsl_alignment():
    assert INST.nbytes == 128 and SCENE_INFO.nbytes == 64 and RENDER_PARAMS.nbytes == 272
    assert SCENE_INFO.dtype.fields["dims"][1] == 16  # a vec4 after three u32 is aligned to 16
    s = layout.Struct("Probe", [("a", "vec3f", ""), ("b", "f32", ""), ("c", "vec2u", ""), ("d", "vec3i", "")])
    assert [s.dtype.fields[n][1] for n in "abcd"] == [0, 12, 16, 32] and s.nbytes == 48
    # every struct and binding list reaches the shaders that use it
    src = shaders.source("render.wgsl")
    assert INST.wgsl() in src and RENDER_PARAMS.wgsl() in src and SCENE_INFO.wgsl() in src


# -- exactness: the new kinds against brute force ---------------------------------------------------------

def _members(kind: str, s: dict, p: np.ndarray) -> np.ndarray:
    """Whether points ``p`` (N, 3) lie in the solid of ``kind`` with sizes ``s``, from its geometry alone."""
    x, y, z = p.T
    if kind == "cappedcone":
        h, r1, r2 = s["height"], s["bottom"], s["top"]
        return (np.abs(y) <= h) & (np.hypot(x, z) <= r1 + (r2 - r1) * (y + h) / (2 * h))
    if kind == "hexprism":  # three slabs of half width radius, their normals 60 degrees apart
        r = s["radius"]
        return (np.abs(y) <= s["height"]) & (np.abs(z) <= r) & (np.abs(z) / 2 + np.abs(x) * np.sqrt(3) / 2 <= r)
    if kind == "triprism":  # three half planes at the inradius, one facing down
        r = s["radius"]
        return (np.abs(z) <= s["length"]) & (y >= -r) & (np.sqrt(3) / 2 * np.abs(x) + y / 2 <= r)
    if kind == "octahedron":
        return np.abs(p).sum(axis=1) <= s["radius"]
    if kind == "pyramid":
        b, h = s["base"], s["height"]
        return (np.abs(y) <= h / 2) & (np.maximum(np.abs(x), np.abs(z)) <= b / 2 * (0.5 - y / h))
    if kind == "link":  # within minor of the stadium curve
        return np.hypot(np.hypot(x, np.maximum(np.abs(y) - s["length"], 0)) - s["major"], z) <= s["minor"]
    if kind == "boxframe":  # in the box, and within the bars' width of at least two pairs of faces
        b, w = np.array(s["size"]), s["thickness"]
        a = np.abs(p)
        return np.all(a <= b, axis=1) & ((a >= b - w).sum(axis=1) >= 2)
    raise KeyError(kind)


def _sampled_surface(kind: str, s: dict, lo, hi, h: float) -> np.ndarray:
    """Points of the surface where the edges of a grid of spacing ``h`` cross it, found by bisection on
    the membership test (so from the geometry, not from the distance function)."""
    axes = [np.arange(lo[i] - 2 * h, hi[i] + 2 * h, h) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    inside = _members(kind, s, g.reshape(-1, 3)).reshape(g.shape[:3])
    out = []
    for axis in range(3):
        n = inside.shape[axis] - 1
        cross = np.take(inside, range(n), axis=axis) != np.take(inside, range(1, n + 1), axis=axis)
        a = g[tuple(np.argwhere(cross).T)]
        b = a.copy()
        b[:, axis] += h
        sa = _members(kind, s, a)
        for _ in range(24):
            m = (a + b) / 2
            same = (_members(kind, s, m) == sa)[:, None]
            a, b = np.where(same, m, a), np.where(same, b, m)
        out.append((a + b) / 2)
    return np.concatenate(out)


EXACT_NEW = ("cappedcone", "hexprism", "triprism", "octahedron", "pyramid", "link", "boxframe")


@pytest.mark.parametrize("kind", EXACT_NEW)
def test_new_kinds_are_exact(kind, rng):
    """The distance is the distance: within the sampling's error of the brute-force distance to a dense
    sampling of the surface (which only overestimates), and where it says the surface is, it is: the point
    d back along the gradient lies on the surface by the membership test."""
    from scipy.spatial import cKDTree

    node = PRIMITIVES[kind]()
    s = node.sizes()
    lo, hi = local_bounds(kind, s)
    h = 0.01
    tree = cKDTree(_sampled_surface(kind, s, lo, hi, h))
    p = np.concatenate([rng.uniform(lo, hi, (2000, 3)), rng.uniform(lo - 0.6, hi + 0.6, (2000, 3))])
    d = sdf.distance(node, p)
    inside = _members(kind, s, p)
    assert np.array_equal(d < 0, inside) and inside.sum() > 100
    brute = tree.query(p)[0]
    gap = brute - np.abs(d)
    assert gap.min() > -1e-6 and gap.max() < 2 * h  # a bound everywhere, and never a loose one
    assert np.median(gap) < h / 4
    # the foot of each point, |d| along the (numerical) gradient towards the surface, is on the surface: just
    # short of it the point is still on its side, and within 1e-4 of it lies the other side
    e = 1e-6
    grad = np.stack([sdf.distance(node, p + e * u) - sdf.distance(node, p - e * u) for u in np.eye(3)], 1) / (2 * e)
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    foot = p - d[:, None] * grad
    short = _members(kind, s, foot + 1e-4 * np.sign(d)[:, None] * grad)
    ball = np.array([u for u in np.ndindex(3, 3, 3) if u != (1, 1, 1)], float) - 1
    ball *= 1e-4 / np.linalg.norm(ball, axis=1, keepdims=True)
    across = np.stack([_members(kind, s, foot + u) != inside for u in ball], axis=1).any(axis=1)
    assert np.all(short == inside)
    assert np.all(across), p[~across][:5]
