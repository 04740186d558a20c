"""Modifiers in the model, the Python API, the numpy twin (its math, its bounds, that it never exceeds the
true distance) and the scene files. The GPU's agreement is in test_modifiers_gpu.py."""

import json
import math

import numpy as np
import pytest
from random_scenes import MODIFIER_KINDS, random_modifier

import copper
from copper import X, Y, Z, sdf
from copper.scene import Group, Scene, SceneError, files, modifiers
from copper.scene.modifiers import Bend, Mirror, Polar, Repeat, Round, Shell
from copper.sdf import modifiers as twin
from copper.sdf.bounds import all_shape_bounds


# -- the model and the API ----------------------------------------------------------------------------
def test_builders_return_new_nodes_in_order():
    s = copper.sphere(1)
    a = s.rounded(0.1)
    b = a.shell(0.05)
    assert s.modifiers == () and a.modifiers == (Round(0.1),)
    assert b.modifiers == (Round(0.1), Shell(0.05)) and b is not a
    chain = copper.box(1).elongated(0.5, 0, 0).mirrored(X, Z, k=0.2).repeated(count=(3, 1, 2), spacing=(3, 0, 4))
    chain = chain.repeated_polar(6, Y).twisted(0.25, Y).bent(0.3, Z, X)
    assert [m.kind for m in chain.modifiers] == ["elongate", "mirror", "repeat", "polar", "twist", "bend"]
    assert chain.modifiers[1] == Mirror("xz", 0.2) and chain.modifiers[2].count == (3, 1, 2)
    assert chain.modifiers[3] == Polar(6, "y") and chain.modifiers[5] == Bend(0.3, "z", "x")


def test_a_builder_on_a_placed_node_acts_where_it_stands():
    """A domain modifier on a moved node wraps it in a group, so it acts in the frame it was called in."""
    ring = copper.sphere(0.3).translated(1, 0, 0).repeated_polar(4)
    assert isinstance(ring, Group) and ring.modifiers == (Polar(4, "y"),)
    assert ring.children[0].position == (1.0, 0.0, 0.0) and ring.children[0].modifiers == ()
    d = sdf.distance(ring, [[1, 0, 0], [0, 0, 1], [-1, 0, 0], [0, 0, -1], [0, 0, 0]])
    assert np.allclose(d, [-0.3, -0.3, -0.3, -0.3, 0.7])
    # a distance modifier on a moved, unscaled node joins its own list; a scaled one is wrapped
    moved = copper.box(1).translated(2, 0, 0).rounded(0.1)
    assert not isinstance(moved, Group) and moved.modifiers == (Round(0.1),)
    scaled = copper.box(1).scaled(2).rounded(0.1)  # 0.1 in the frame it was called in: the world's
    assert np.allclose(sdf.distance(scaled, [[2.5, 0, 0]]), 0.4)
    # the wrapper folds into what comes next as the node did
    blob = copper.sphere(1) | copper.sphere(0.5).translated(1, 0, 0).smooth(0.3).mirrored(X)
    assert blob.children[1].k == 0.3 and blob.children[1].children[0].k == 0.0


def test_an_operator_group_with_modifiers_is_not_extended():
    hollow = (copper.sphere(1) | copper.box(0.5).translated(1, 0, 0)).shell(0.1)
    more = hollow | copper.sphere(0.2).translated(3, 0, 0)
    assert len(more.children) == 2 and more.children[0].modifiers == (Shell(0.1),)


@pytest.mark.parametrize("make, field, words", [
    (lambda: copper.sphere(1).shell(0), "modifiers", "shell thickness must be > 0"),
    (lambda: copper.sphere(1).shell(-0.1), "modifiers", "shell thickness must be > 0"),
    (lambda: copper.sphere(1).rounded(float("nan")), "modifiers", "round radius must be finite"),
    (lambda: copper.sphere(1).repeated(count=(0, 1, 1), spacing=(1, 1, 1)), "modifiers", "must be in [1,"),
    (lambda: copper.sphere(1).repeated(count=(2, 1, 1), spacing=(0, 0, 0)), "modifiers", "spacing[0] must be > 0"),
    (lambda: copper.sphere(1).repeated(count=(2.5, 1, 1), spacing=(1, 0, 0)), "modifiers", "must be an integer"),
    (lambda: copper.sphere(1).repeated_polar(0), "modifiers", "polar count must be in [1,"),
    (lambda: copper.sphere(1).twisted(float("inf")), "modifiers", "twist turns must be finite"),
    (lambda: copper.sphere(1).twisted(1, (1, 1, 0)), "modifiers", "twist axis must be an axis"),
    (lambda: copper.sphere(1).bent(1, Z, Z), "modifiers", "bend along must differ from its axis"),
    (lambda: copper.sphere(1).elongated(0, 0, 0), "modifiers", "elongate extent must be > 0"),
    (lambda: copper.sphere(1).elongated(-1, 0, 0), "modifiers", "elongate extent [0] must be >= 0"),
    (lambda: copper.sphere(1).mirrored("w"), "modifiers", "mirror axes must be an axis"),
    (lambda: copper.sphere(1).mirrored(X, k=-1), "modifiers", "mirror k must be >= 0"),
])
def test_bad_parameters_raise_scene_error_naming_node_and_field(make, field, words):
    with pytest.raises(SceneError, match="node 'Sphere") as e:
        make()
    assert e.value.field == field and words in str(e.value)


def test_assigned_modifiers_are_checked_and_limited():
    node = copper.sphere(1, name="ball")
    with pytest.raises(SceneError, match=r"node 'ball' \(id \d+\): modifiers \[1\] must be a modifier") as e:
        node.modifiers = [Round(0.1), {"type": "shell"}]
    assert e.value.field == "modifiers" and node.modifiers == ()
    with pytest.raises(SceneError, match="at most 8 modifiers"):
        node.modifiers = [Round(0.1)] * 9
    with pytest.raises(SceneError, match="at most 4 repetitions"):
        node.modifiers = [Polar(3)] * 5
    node.modifiers = [Round(0.1), Shell(0.02)]
    assert node.modifiers == (Round(0.1), Shell(0.02))
    with pytest.raises(AttributeError, match="cannot be changed"):
        node.modifiers[0].radius = 2
    assert node.modifiers[0].replace(radius=2) == Round(2)
    with pytest.raises(SceneError, match="round radius must be > 0"):
        node.modifiers[0].replace(radius=0)


def test_modified_nodes_count_in_the_nesting_limits():
    from copper.scene.model import MAX_DEPTH

    node = copper.sphere(1)
    for _ in range(MAX_DEPTH - 1):
        node = Group(children=[node])
    Scene(Group(children=[node.children[0]]))  # 16 levels: the deepest group is at 16, the sphere below it
    deep = copper.sphere(1).rounded(0.1)  # ... a modified primitive at 17 would push a 17th level
    for _ in range(MAX_DEPTH - 1):
        deep = Group(children=[deep])
    with pytest.raises(SceneError, match="modified node .* is nested 17 deep"):
        Scene(Group(children=[deep]))
    nested = copper.sphere(1)
    for _ in range(modifiers.MAX_NESTED + 1):
        nested = Group(children=[nested], modifiers=[Round(0.01)])
    with pytest.raises(SceneError, match="at most 8 may nest"):
        Scene(Group(children=[nested]))


def test_an_edit_of_the_modifiers_is_tracked():
    scene = Scene.of(copper.sphere(1))
    node = scene.root.children[0]
    before = scene.revision
    node.modifiers = (Round(0.2),)
    assert scene.revision == before + 1
    assert [(n is node, names) for n, names in scene.changes_since(before)] == [(True, {"modifiers"})]


# -- the numpy twin's math ------------------------------------------------------------------------------
def test_distance_modifiers_on_a_sphere():
    p = np.array([[0, 0, 0], [2, 0, 0], [0, 0.95, 0]])
    assert np.allclose(sdf.distance(copper.sphere(1).rounded(0.2), p), [-1.2, 0.8, -0.25])
    assert np.allclose(sdf.distance(copper.sphere(1).shell(0.1), p), [0.9, 0.9, -0.05])
    # in order: round then shell (a wall around the grown sphere) is not shell then round
    assert np.allclose(sdf.distance(copper.sphere(1).rounded(0.5).shell(0.1), [[1.5, 0, 0]]), -0.1)
    assert np.allclose(sdf.distance(copper.sphere(1).shell(0.1).rounded(0.5), [[1.5, 0, 0]]), -0.1)
    assert np.allclose(sdf.distance(copper.sphere(1).shell(0.1).rounded(0.5), [[0, 0, 0]]), 0.4)


def test_elongate_and_mirror_are_exact_outside():
    slab = copper.sphere(0.5).elongated(1, 0, 0)  # a capsule from x = -1 to 1
    p = np.array([[0, 2, 0], [3, 0, 0], [-1.5, 0, 0], [0.3, 0, 0]])
    assert np.allclose(sdf.distance(slab, p), [1.5, 1.5, 0.0, -0.5])
    two = copper.sphere(0.5).translated(1, 0, 0).mirrored(X)
    assert np.allclose(sdf.distance(two, [[-1, 0, 0], [-1, 2, 0], [0, 0, 0]]), [-0.5, 1.5, 0.5])
    assert np.allclose(sdf.distance(two, [[-3, 0, 0]]), 1.5)
    # smooth: exact where |x| >= k / 2, filled across the plane within it
    smooth = copper.sphere(0.5).translated(0.6, 0, 0).mirrored(X, k=0.4)
    assert np.allclose(sdf.distance(smooth, [[-1.6, 0, 0]]), 0.5)
    assert sdf.distance(smooth, [[0, 0.6, 0]])[0] < sdf.distance(two.copy(), [[0, 0.6, 0]])[0] + 1e-12


def test_grid_and_polar_copies():
    grid = copper.sphere(0.25).repeated(count=(3, 1, 2), spacing=(1, 0, 2))
    centres = [[x, 0, z] for x in (-1, 0, 1) for z in (-1, 1)]
    assert np.allclose(sdf.distance(grid, centres), -0.25)
    assert np.allclose(sdf.distance(grid, [[2, 0, -1], [0.5, 0, 1], [0, 0, 0]]), [0.75, 0.25, 0.75])
    ring = copper.group(copper.box(0.1).translated(2, 0, 0)).repeated_polar(8, Y)
    angles = np.arange(8) * 2 * math.pi / 8
    pts = np.stack([2 * np.cos(angles), np.zeros(8), 2 * np.sin(angles)], axis=1)
    assert np.allclose(sdf.distance(ring, pts), -0.1)


def test_twist_of_a_round_shape_about_its_axis_keeps_its_surface():
    """Twisting a cylinder about its own axis changes nothing but the value's scale (1 / L inside)."""
    cyl = copper.cylinder(0.5, 1)
    twisted = cyl.twisted(0.7, Y)
    p = np.random.default_rng(0).uniform(-1.5, 1.5, (4000, 3))
    a, b = sdf.distance(cyl, p), sdf.distance(twisted, p)
    assert np.array_equal(a > 0, b > 0)
    assert np.all(np.abs(b) <= np.abs(a) + 1e-12)


def test_twist_turns_a_bar():
    bar = copper.box((1, 2, 0.1))
    quarter = bar.twisted(0.25, Y)  # a quarter turn per unit of y: at y = 1 the bar lies along z
    assert sdf.distance(quarter, [[0, 1, 0.9]])[0] < 0 < sdf.distance(quarter, [[0.9, 1, 0]])[0]
    assert sdf.distance(quarter, [[0.9, 0, 0]])[0] < 0 < sdf.distance(quarter, [[0, 0, 0.9]])[0]


# The value must never exceed the true distance to the surface (or rays step through it): each kind, and
# chains with distance modifiers among them, against the distance to a dense sampling of the zero set.
LOWER_BOUND_SHAPES = {
    "round": lambda: copper.box((0.6, 0.3, 0.4)).rounded(0.15),
    "shell": lambda: copper.torus(0.6, 0.25).shell(0.05),
    "elongate": lambda: copper.torus(0.5, 0.2).elongated(0.3, 0.2, 0.0),
    "mirror": lambda: copper.group(copper.box(0.3).translated(0.4, 0.2, 0)).mirrored(X, k=0.3),
    "repeat": lambda: copper.group(copper.box((0.35, 0.2, 0.2)).translated(0.15, 0, 0)).repeated(
        count=(4, 1, 3), spacing=(0.8, 0, 0.6)),
    "repeat overlapping": lambda: copper.box((0.7, 0.2, 0.2)).repeated(count=(5, 2, 1), spacing=(0.5, 0.45, 0)),
    "polar": lambda: copper.group(copper.box((0.3, 0.2, 0.1)).translated(0.8, 0, 0)).repeated_polar(7, Y),
    "polar at the axis": lambda: copper.group(copper.box((0.5, 0.2, 0.08)).translated(0.4, 0, 0)).repeated_polar(5),
    "twist": lambda: copper.box((0.6, 1.0, 0.15)).twisted(0.35, Y),
    "bend": lambda: copper.box((1.0, 0.15, 0.3)).bent(0.8, Z, X),
    "chain": lambda: copper.box((0.3, 0.6, 0.1)).twisted(0.3, Y).rounded(0.05).repeated(
        count=(2, 1, 2), spacing=(1.2, 0, 1.0)).bent(0.3, Z, X),
}


def _surface_samples(shape, n=96):
    """Points of the zero set: midpoints of the grid edges where the field changes sign, in the box."""
    lo, hi = sdf.shape_bounds(shape)
    axes = [np.linspace(a, b, n) for a, b in zip(lo - 0.05, hi + 0.05)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    d = sdf.distance(shape, g.reshape(-1, 3)).reshape(n, n, n)
    pts = []
    for axis in range(3):
        a = [slice(None)] * 3
        b = [slice(None)] * 3
        a[axis], b[axis] = slice(0, -1), slice(1, None)
        cross = (d[tuple(a)] > 0) != (d[tuple(b)] > 0)
        pts.append(((g[tuple(a)] + g[tuple(b)]) / 2)[cross])
    return np.concatenate(pts), max(float(np.max((hi - lo + 0.1) / (n - 1))), 1e-9)


@pytest.mark.parametrize("name", sorted(LOWER_BOUND_SHAPES))
def test_the_value_never_exceeds_the_distance_to_the_surface(name):
    from scipy.spatial import cKDTree

    shape = LOWER_BOUND_SHAPES[name]()
    surface, step = _surface_samples(shape)
    assert len(surface) > 1000
    lo, hi = sdf.shape_bounds(shape)
    rng = np.random.default_rng(7)
    p = rng.uniform(lo - 1, hi + 1, (6000, 3))
    d = sdf.distance(shape, p)
    true = cKDTree(surface).query(p)[0]
    # a sample lies within half an edge of the surface along one axis
    assert np.all(np.abs(d) <= true + step)
    assert np.mean(np.abs(d) >= 0.25 * true) > 0.5  # and it is no useless bound either


@pytest.mark.parametrize("kind", MODIFIER_KINDS)
def test_boxes_hold_the_surface_and_bound_the_field(kind):
    """Outside a modified node's box its field is at least the distance to the box (what culling and the
    world grid need), and its surface lies inside."""
    rng = np.random.default_rng(11)
    for _ in range(4):
        node = copper.group(copper.box(tuple(rng.uniform(0.2, 0.6, 3))).translated(*rng.uniform(-0.5, 0.5, 3)),
                            copper.sphere(0.3).translated(*rng.uniform(-0.5, 0.5, 3)))
        node.modifiers = (random_modifier(rng, kind), random_modifier(rng))
        node = node.rotated(float(rng.uniform(0, 90)), tuple(rng.normal(size=3))).translated(0.3, -0.2, 0.1)
        lo, hi = all_shape_bounds(node)[node.id]
        p = rng.uniform(lo - 2, hi + 2, (5000, 3))
        d = sdf.distance(node, p)
        outside = np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0), axis=1)
        assert np.all(d[outside > 0] >= outside[outside > 0] - 1e-9)
        assert np.all(d[d < 0] <= 0) and np.all(outside[d < 0] == 0)


def test_grid_window_evaluates_only_near_copies():
    """A million copies cost what a few do: at a point the grid evaluates the copies whose box, grown by a
    quarter spacing (or by half the clearance between neighbours, where that is at least an eighth),
    holds it along each axis (and the nearest), at most 4 an axis."""
    m = Repeat((1000, 1000, 1), (1.0, 1.0, 0.0))
    q = np.random.default_rng(3).uniform(-500, 500, (4000, 3))
    zero = np.zeros(len(q), np.int64)

    def copies(half):
        return twin.forward(m, (np.full(3, -half), np.full(3, half)), q, zero)[2]

    assert copies(0.2).max() == 1  # a quarter spacing clear of its neighbours: the nearest alone
    assert copies(0.3).max() == 1  # a fifth: still the nearest alone, its neighbours' boxes at least that away
    assert copies(0.36).max() == 1 and copies(0.38).max() == 4  # an eighth clear is the least for one copy
    near = copies(0.45)  # nearly touching: the neighbour too, within a quarter spacing of its box
    assert near.max() == 4 and 1.5 < near.mean() < 2.5
    assert copies(1.2).max() == 9  # overlapping its neighbours on both sides: 3 along x and y
    assert copies(3.0).max() == 16  # more would be lost (the limit: GRID_WINDOW)


# -- files ----------------------------------------------------------------------------------------------
def test_copies_clear_of_each_other_are_evaluated_one_at_a_time_within_a_tight_bound():
    """Spheres a fifth of a spacing clear of their neighbours (the benchmark's grid): the nearest copy
    alone, and the bound of the others (their boxes' distance along one axis, the nearest boxes' along the
    others) keeps the value within a factor 2 of the union of the copies placed by hand, never above it."""
    ball = copper.sphere(0.3)
    rep = ball.repeated(count=(6, 1, 6), spacing=(1.0, 0, 1.0))
    brute = copper.group(*[ball.translated(i - 2.5, 0, j - 2.5) for i in range(6) for j in range(6)])
    p = np.random.default_rng(5).uniform((-3.5, -0.6, -3.5), (3.5, 0.6, 3.5), (20000, 3))
    box = (np.full(3, -0.3), np.full(3, 0.3))
    assert twin.forward(rep.modifiers[0], box, p, np.zeros(len(p), np.int64))[2].max() == 1
    d_rep, d_brute = sdf.distance(rep, p), sdf.distance(brute, p)
    assert np.all(d_rep <= d_brute + 1e-9)
    apart = d_brute > 0.01
    assert np.min(d_rep[apart] / d_brute[apart]) > 0.5 and np.mean(d_rep[apart] / d_brute[apart]) > 0.93


def test_modifiers_round_trip_through_files(tmp_path, rng):
    root = copper.group(copper.sphere(1).shell(0.1), copper.box(0.5).repeated(count=(3, 1, 2), spacing=(1, 0, 2)))
    root.modifiers = tuple(random_modifier(rng, kind) for kind in MODIFIER_KINDS)
    scene = Scene(root)
    path = files.save(scene, tmp_path / "m.copper.json")
    data = json.loads(path.read_text())
    assert data["version"] == files.VERSION == 3
    assert [m["type"] for m in data["root"]["modifiers"]] == MODIFIER_KINDS
    assert "modifiers" not in data["root"]["children"][0] or data["root"]["children"][0]["modifiers"] == [
        {"type": "shell", "thickness": 0.1}]
    back = files.load(path)
    assert back == scene and back.root.modifiers == root.modifiers
    assert files.dumps(back) == files.dumps(scene)


def test_a_version_1_file_loads_unchanged(tmp_path):
    v1 = {"format": "copper-scene", "version": 1, "root": {"type": "group", "id": 1, "children": [
        {"type": "sphere", "id": 2, "radius": 0.5, "position": [1, 0, 0]},
        {"type": "box", "id": 3, "size": [1, 2, 3], "op": "subtract", "k": 0.1}]}}
    path = tmp_path / "old.copper.json"
    path.write_text(json.dumps(v1))
    scene = files.load(path)
    assert [n.modifiers for n in scene.nodes()] == [(), ()]
    assert scene.root.children[0].radius == 0.5 and scene.root.children[1].op == "subtract"
    again = json.loads(files.dumps(scene))
    assert again["version"] == 1 and "modifiers" not in again["root"]["children"][0]  # (it needs no more)
    scene.root.children[0].modifiers = (Round(0.1),)
    assert json.loads(files.dumps(scene))["version"] == 3
    # what the demo and the shipped examples hold stays as it was
    assert files.parse_json(files.dumps(copper.demo())) == copper.demo()


@pytest.mark.parametrize("entry, where, words", [
    ('[{"type": "shell", "thickness": 0}]', "modifiers[0].thickness", "must be > 0"),
    ('[{"type": "round", "radius": 0.1}, {"type": "spin"}]', "modifiers[1].type", "unknown modifier type 'spin'"),
    ('[{"type": "repeat", "count": [0, 1, 1], "spacing": [1, 1, 1]}]', "modifiers[0].count", "[0] must be in"),
    ('[{"type": "round", "radius": 0.1, "depth": 2}]', "modifiers[0].depth", "unknown field of a round"),
    ('[{"type": "round"}]', "modifiers[0].radius", "is missing"),
    ('[{"type": "twist", "turns": 1e400}]', "modifiers[0].turns", "must be finite"),
    ('{"type": "round", "radius": 1}', "modifiers", "expected a list"),
    ('[7]', "modifiers[0]", "must be an object"),
])
def test_bad_modifiers_in_files_name_the_node_and_field(entry, where, words):
    text = ('{"format": "copper-scene", "version": 3, "root": {"type": "group", "children": [{"type": "sphere", '
            '"radius": 1}, {"type": "sphere", "modifiers": %s}]}}' % entry)
    with pytest.raises(SceneError, match="bad.copper.json: root.children\\[1\\]." + where.replace("[", "\\[")
                       .replace("]", "\\]") + ": " + words.replace("[", "\\[")):
        files.parse_json(text, "bad.copper.json")


def test_newer_versions_are_refused_and_the_original_format_refuses_modifiers():
    with pytest.raises(SceneError, match="reads versions 1, 2, 3, the file has 4"):
        files.parse_json('{"format": "copper-scene", "version": 4, "root": {"type": "group"}}')
    older = ('{"format": "copper-scene", "version": 2, "root": {"type": "group", "children": [{"type": "sphere", '
             '"modifiers": [{"type": "round", "radius": 0.1}]}]}}')
    with pytest.raises(SceneError, match=r"f.json: root.children\[0\].modifiers: modifiers came with version 3 "
                                         r"of the format; this file says version 2"):
        files.parse_json(older, "f.json")
    with pytest.raises(SceneError, match=r"node 'Sphere \d+' \(id \d+\): the .copper format has no modifiers "
                                         r"\(round, shell\); save as .copper.json"):
        files.format_original(Scene.of(copper.sphere(1).rounded(0.1).shell(0.05)), "x.copper")


def test_copies_and_turns_of_an_unbounded_shape_are_refused():
    plane = copper.plane()
    for make in (lambda g: g.twisted(0.2), lambda g: g.repeated(count=(2, 1, 1), spacing=(3, 0, 0)),
                 lambda g: g.repeated_polar(4), lambda g: g.bent(0.2)):
        with pytest.raises(SceneError, match=r"modifiers\[0\] \w+ needs a bounded shape; this one reaches to "
                                             r"infinity") as e:
            Scene.of(make(copper.group(plane, copper.sphere(1))))
        assert e.value.field == "modifiers"
    Scene.of(copper.group(copper.box(1), plane.copy(op="intersect")).twisted(0.2))  # cut: bounded
    rounded = Scene.of(copper.group(plane, copper.sphere(1)).rounded(0.2))  # keeps what it is given
    assert np.allclose(sdf.distance(rounded, [[0, 5, 0], [0, -5, 0]]), [3.8, -5.2])


def test_info_lists_the_modifiers_in_order(tmp_path, capsys):
    from copper.cli import main

    shape = copper.group(copper.sphere(1).rounded(0.1).shell(0.02), copper.box(0.5).repeated_polar(12).twisted(0.25))
    files.save(Scene.of(shape), tmp_path / "m.copper.json")
    assert main(["info", str(tmp_path / "m.copper.json")]) == 0
    out = capsys.readouterr().out
    assert "radius=1 at (0, 0, 0); round 0.1, then shell 0.02" in out
    assert "; polar 12 about y, then twist 0.25 turns about y" in out


@pytest.mark.parametrize("name", ["apart", "touching", "overlapping", "polar", "polar overlapping",
                                  "polar at the axis"])
def test_repetition_is_the_union_of_its_copies_near_the_surface(name):
    """Against every copy placed by hand: equal where either is near the surface, never above it, and no
    surface where the copies have none (a copy left out where it reaches the point would show one)."""
    shape, copies = {
        "apart": (copper.box((0.2, 0.3, 0.25)).translated(0.1, 0, 0), ("grid", (4, 2, 3), (1.0, 1.2, 0.9))),
        "touching": (copper.box((0.5, 0.3, 0.45)), ("grid", (4, 1, 3), (1.0, 0, 0.9))),
        "overlapping": (copper.box((0.9, 0.2, 0.3)).rotated(20, Y), ("grid", (5, 2, 2), (0.6, 0.5, 0.7))),
        "polar": (copper.box((0.3, 0.2, 0.1)).translated(1.0, 0, 0), ("polar", 9, None)),
        "polar overlapping": (copper.box((0.6, 0.2, 0.3)).translated(1.0, 0, 0), ("polar", 9, None)),
        "polar at the axis": (copper.box((0.7, 0.2, 0.1)).translated(0.5, 0, 0), ("polar", 5, None)),
    }[name]
    kind, count, spacing = copies
    if kind == "grid":
        rep = copper.group(shape).repeated(count=count, spacing=spacing)
        offsets = [np.array([(i - (c - 1) / 2) * s for i, c, s in zip(ix, count, spacing)])
                   for ix in np.ndindex(*count)]
        brute = copper.group(*[shape.translated(*o) for o in offsets])
    else:
        rep = copper.group(shape).repeated_polar(count, Y)
        brute = copper.group(*[shape.rotated(360.0 * j / count, Y) for j in range(count)])
    lo, hi = sdf.shape_bounds(brute)
    p = np.random.default_rng(3).uniform(lo - 0.5, hi + 0.5, (20000, 3))
    d_rep, d_brute = sdf.distance(rep, p), sdf.distance(brute, p)
    assert np.all(d_rep <= d_brute + 1e-9)
    near = np.abs(d_brute) < 0.05
    assert near.sum() > 300 and np.max(np.abs(d_rep[near] - d_brute[near])) < 1e-9
    assert np.all(d_rep[d_brute > 0.01] > 0)  # no false surfaces
