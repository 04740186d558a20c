"""The renderer specialised to a scene's structure: its images are the interpreter's, its key is the structure."""

import numpy as np
import pytest
from images import assert_same_image
from random_scenes import random_scene

import copper
from copper.gpu import specialise
from copper.gpu.program import CODE, encode
from copper.gpu.renderer import Renderer
from copper.scene import Camera, Group, Scene, transform
from copper.sdf.primitives import SPECS

SIZE = (96, 64)


def _same_image(a, b):
    assert_same_image(a, b, depth=True)


@pytest.fixture(scope="module")
def renderers():
    """An interpreter, and a renderer that draws with the specialised pipeline whatever the race says."""
    special = Renderer()
    special.specialiser.race = lambda special, base: True
    return Renderer(accelerate=True), special


def _scene(seed, floor=True, stretch=False):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, n=10, depth=2, floor=floor, stretch=stretch)
    scene.camera = Camera(yaw=35, pitch=25, distance=9)
    return scene


def _variant(renderer):
    return renderer.specialiser.variant(renderer.active_pipeline())


def _specialised(renderer, scene, selected=frozenset(), variant=specialise.UNROLLED):
    renderer.render(scene, SIZE, selected)  # the first frame: the interpreter
    assert renderer.settle()
    frame = renderer.render(scene, SIZE, selected)
    assert _variant(renderer) == variant
    return frame


@pytest.mark.parametrize("seed", range(6))
def test_specialised_image_equals_the_interpreters(renderers, seed):
    plain, special = renderers
    scene = _scene(seed, floor=seed % 2 == 0, stretch=seed >= 4)  # (4, 5: non-uniform scales too)
    ids = sorted({n.id for n in scene.nodes()})
    selected = frozenset(ids[:2])
    _same_image(_specialised(special, scene, selected), plain.render(scene, SIZE, selected))


def test_a_move_resize_recolour_or_new_k_keeps_the_pipeline_and_draws_the_edit(renderers):
    plain, special = renderers
    scene = _scene(7)
    _specialised(special, scene)
    pipeline = special.active_pipeline()
    built = len(special.specialiser.entries)
    prims = [n for n in scene.nodes() if n.kind != "group"]
    prims[0].position = (0.3, 0.2, -0.4)
    prims[1].color = (0.1, 0.9, 0.2)
    prims[2].scale *= 1.3
    smooth = [n for n in scene.nodes() if n.k > 0]
    if smooth:
        smooth[0].k *= 0.5
    frame = special.render(scene, SIZE)
    assert special.active_pipeline() is pipeline and len(special.specialiser.entries) == built
    _same_image(frame, plain.render(scene, SIZE))


def _unknown_code():
    """A primitive code that no kind has (yet)."""
    return next(c for c in range(1, specialise.CODE_PUSH) if c not in {s.code for s in SPECS.values()})


def _key(node):
    return specialise.structure(encode(Scene(node) if isinstance(node, Group) else node, flat=True))


def test_the_key_is_the_structure():
    a, b = copper.sphere(1), copper.box((1, 1, 1), position=(2, 0, 0))
    key = _key(Group(children=[a, b]))
    moved = Group(children=[a.copy(position=(5, 1, 0), color=(0, 0, 1)), b.copy(size=(2, 1, 3))])
    assert _key(moved) == key
    assert _key(Group(children=[a.copy(), b.copy(op="subtract")])) != key  # an op
    assert _key(Group(children=[a.copy(), b.copy(k=0.2)])) != key  # hard to smooth
    assert _key(Group(children=[b.copy(), a.copy()])) != key  # the order of kinds
    assert _key(Group(children=[a.copy(), Group(children=[b.copy()])])) != key  # nesting
    assert _key(Group(children=[a.copy(), b.copy(), copper.sphere(1)])) != key  # one more
    assert _key(Group(children=[a.copy(), b.copy(visible=False)])) != key  # hidden nodes are left out


def test_kinds_it_does_not_know_keep_the_interpreter():
    program = encode(Scene(Group(children=[copper.sphere(1), copper.sphere(2)])), flat=True)
    assert specialise.structure(program) is not None
    program.data.view(np.int32)[1, CODE] = _unknown_code()  # a code outside the primitives' table
    assert specialise.structure(program) is None
    program.data.view(np.int32)[1, CODE] = SPECS["mesh"].code  # a kind whose field is a buffer of its own
    assert specialise.structure(program) is None


def test_undo_finds_its_pipeline_and_large_scenes_get_the_kinds_one():
    r = Renderer()
    r.specialiser.race = lambda special, base: True
    scene = Scene(Group(children=[copper.sphere(1)]), camera=Camera(distance=6))
    _specialised(r, scene, variant=specialise.STRAIGHT)  # (every race won: the last, the straight one's, too)
    first = r.active_pipeline()
    extra = scene.root.add(copper.box((0.5, 0.5, 0.5), position=(1.5, 0, 0)))
    r.render(scene, SIZE)
    assert r.active_pipeline() is r.pipeline  # a new structure: the interpreter until it is built
    scene.root.children.remove(extra)  # undo
    r.render(scene, SIZE)
    assert r.active_pipeline() is first and len(r.specialiser.entries) == 4  # its kinds, narrow, unrolled, straight
    narrow = next(e.future.result() for (v, _), e in r.specialiser.entries.items() if v == specialise.NARROW)
    big = Scene(Group(children=[copper.sphere(0.1, position=(i * 0.3, 0, 0))
                                for i in range(specialise.MAX_INSTRUCTIONS + 1)]))
    r.render(big, SIZE)
    # spheres only, moved only and in a union, as before: the narrowed kinds pipeline draws at once, and
    # none is unrolled
    assert r.active_pipeline() is narrow
    assert r.settle() is True and r.active_pipeline() is narrow and len(r.specialiser.entries) == 4


def test_nothing_is_built_until_the_structure_is_still(monkeypatch):
    r = Renderer()
    r.specialiser.race = lambda special, base: True
    scene = Scene(Group(children=[copper.sphere(1)]), camera=Camera(distance=6))
    r.render(scene, SIZE)
    assert r.active_pipeline() is r.pipeline and not r.specialiser.entries
    monkeypatch.setattr(specialise, "STABLE_S", 0.0)
    r.active_pipeline()  # the clock has run out: the builds start on the worker thread
    assert sorted(v for v, _ in r.specialiser.entries) == [specialise.KINDS, specialise.NARROW, specialise.STRAIGHT,
                                                          specialise.UNROLLED]
    assert r.settle()


def test_the_race_keeps_the_kinds_pipeline_where_it_is_faster():
    r = Renderer()
    raced = []
    r.specialiser.race = lambda special, base: raced.append((special, base)) and False
    scene = Scene(Group(children=[copper.sphere(1)]), camera=Camera(distance=6))
    r.render(scene, SIZE)
    assert r.settle() and _variant(r) == specialise.NARROW
    assert [(r.specialiser.variant(a), r.specialiser.variant(b)) for a, b in raced] == [
        (specialise.UNROLLED, specialise.NARROW),  # raced once, against the (narrowed) kinds pipeline ...
        (specialise.STRAIGHT, specialise.NARROW)]  # ... and the straight one against the winner


@pytest.mark.parametrize("floor", [True, False])
def test_the_straight_pipeline_draws_the_unrolled_ones_image_to_the_bit(floor):
    # each part of a sample in a loop of its own: the same operations in the same order as the phases' loop
    scene = Scene(Group(children=[
        copper.sphere(1, id=3), copper.box((0.7, 0.5, 0.6), position=(0.9, 0.4, 0.2), op="subtract", k=0.15, id=4),
        copper.torus(0.8, 0.2, position=(-0.6, -0.5, 0.3), op="union", k=0.3, id=5)]),
        floor=floor, camera=Camera(yaw=35, pitch=25, distance=6))
    assert encode(scene, flat=True).count <= specialise.STRAIGHT_INSTRUCTIONS
    frames = {}
    for variant in specialise.UNROLLED_KINDS:
        r = Renderer()
        r.specialiser.race = lambda special, base, r=r, v=variant: r.specialiser.variant(special) in (
            v, specialise.UNROLLED)
        r.render(scene, SIZE)
        assert r.settle() and _variant(r) == variant
        frames[variant] = [r.render(scene, SIZE, frozenset({4}), samples=2), r.render(scene, SIZE)]
    for a, b in zip(*frames.values()):
        assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth) and np.array_equal(a.ids, b.ids)
    assert {3, 4, 5} <= set(np.unique(a.ids)) and (0 in a.ids) == floor


def test_the_generated_fold_has_no_loop_and_a_statement_per_instruction():
    scene = Scene(Group(children=[copper.sphere(1), Group(children=[copper.box((1, 1, 1)), copper.torus(1, 0.2)],
                                                         op="subtract", k=0.1)]))
    program = encode(scene, flat=True)
    body = specialise.scene_code(program)["distance_body"]
    assert "loop" not in body and "for (" not in body
    assert body.count("fold_distance(") == 1 and body.count("min(") == 3  # the smooth cut; three hard unions
    assert body.count("sd_box(translated_point(2u, p), insts[2u].p0.xyz)") == 1  # neither rotated nor scaled


def _unrotated(seed, floor=True):
    """A random scene in which most nodes (the root and every group among them) are neither rotated nor
    scaled, so that many primitives' maps are translations alone and some are not."""
    scene = _scene(seed, floor)
    for i, node in enumerate([scene.root, *scene.nodes()]):
        if node.kind == "group" or i % 3:
            node.rotation, node.scale = (1.0, 0.0, 0.0, 0.0), 1.0
    return scene


def _translated(program):
    return specialise._columns(program)[3]


@pytest.mark.parametrize("seed", range(3))
def test_translations_are_a_structural_fact_and_draw_the_interpreters_image(renderers, seed):
    plain, special = renderers
    scene = _unrotated(seed, floor=seed != 1)
    program = encode(scene, flat=True)
    translated = _translated(program)
    prims = program.data.view(np.int32)[:, CODE] < specialise.CODE_PUSH
    assert translated.any() and (prims & ~translated).any()
    body = specialise.scene_code(program)["distance_body"]
    assert body.count("translated_point(") == translated.sum()
    assert body.count("local_point(") == (prims & ~translated).sum()
    _same_image(_specialised(special, scene), plain.render(scene, SIZE))


def test_a_rotation_or_scale_of_a_translated_node_is_another_structure_a_move_is_not(renderers):
    plain, special = renderers
    scene = _unrotated(5)
    _specialised(special, scene)
    pipeline = special.active_pipeline()
    key = specialise.structure(special.scene.program)
    node = next(n for n in scene.nodes() if n.kind != "group" and n.rotation == (1.0, 0.0, 0.0, 0.0))
    node.position = (0.4, -0.3, 0.2)
    special.render(scene, SIZE)
    assert special.active_pipeline() is pipeline and specialise.structure(special.scene.program) == key
    node.rotation = transform.axis_angle((0, 1, 0), 30.0)
    frame = special.render(scene, SIZE)
    rotated = specialise.structure(special.scene.program)
    assert rotated != key
    assert _variant(special) == specialise.KINDS  # the same kinds: that pipeline draws until it is built
    _same_image(frame, plain.render(scene, SIZE))
    assert special.settle()
    turned = special.active_pipeline()
    assert turned is not pipeline
    _same_image(special.render(scene, SIZE), plain.render(scene, SIZE))
    node.rotation = (1.0, 0.0, 0.0, 0.0)
    special.render(scene, SIZE)
    assert special.active_pipeline() is pipeline  # back to the first structure: its pipeline
    node.scale = 1.5  # a scaled map is no translation either: the rotated one's structure
    frame = special.render(scene, SIZE)
    assert specialise.structure(special.scene.program) == rotated and special.active_pipeline() is turned
    _same_image(frame, plain.render(scene, SIZE))


@pytest.fixture(scope="module")
def kinds_renderer():
    """A renderer that draws with the kinds pipeline: the race never picks the unrolled one."""
    r = Renderer()
    r.specialiser.race = lambda special, base: False
    return r


@pytest.mark.parametrize("seed", range(2))
def test_the_kinds_pipeline_draws_the_interpreters_image(renderers, kinds_renderer, seed):
    plain, _ = renderers
    scene = _scene(10 + seed, floor=seed == 0)
    program = encode(scene, flat=True)
    used = set(program.data.view(np.int32)[:, CODE].tolist()) & {s.code for s in SPECS.values()}
    assert 2 <= len(used) < len(SPECS) - 1  # several kinds, not all of them
    code = specialise.kinds_source(program)
    assert code.count("case PRIM_") == len(used) - 1 and code.count("default: { return sd_") == 1
    _same_image(_specialised(kinds_renderer, scene, variant=specialise.KINDS), plain.render(scene, SIZE))


def test_the_kinds_pipeline_serves_scenes_of_any_size(renderers, kinds_renderer):
    plain, _ = renderers
    rng = np.random.default_rng(3)
    kinds = [copper.sphere, lambda r, **kw: copper.box((r, r * 0.7, r), **kw)]
    scene = Scene(Group(children=[kinds[i % 2](float(rng.uniform(0.1, 0.3)), position=tuple(rng.uniform(-2, 2, 3)))
                                  for i in range(specialise.MAX_INSTRUCTIONS + 40)]), floor=True,
                  camera=Camera(yaw=20, pitch=30, distance=7))
    key = specialise.structure(encode(scene, flat=True))
    assert key is not None  # known, but too large to unroll
    frame = _specialised(kinds_renderer, scene, variant=specialise.NARROW)
    assert (specialise.UNROLLED, key) not in kinds_renderer.specialiser.entries
    _same_image(frame, plain.render(scene, SIZE))


def test_the_kinds_key_is_the_set_of_kinds():
    def key(*nodes):
        return specialise.kinds_key(encode(Scene(Group(children=list(nodes))), flat=True))
    a, b = copper.sphere(1), copper.box((1, 1, 1), position=(2, 0, 0))
    both = key(a, b)
    assert both is not None
    assert key(b.copy(), a.copy(op="subtract", k=0.3), Group(children=[a.copy(), a.copy()])) == both
    assert key(a.copy(), a.copy()) != both and key(a, b, copper.torus(1, 0.2)) != both
    program = encode(Scene(Group(children=[a.copy(), b.copy()])), flat=True)
    program.data.view(np.int32)[1, CODE + 3] |= 128  # a flag the generated code does not know
    assert specialise.kinds_key(program) is None and specialise.structure(program) is None
    program = encode(Scene(Group(children=[a.copy(), b.copy()])), flat=True)
    program.data.view(np.int32)[1, CODE] = SPECS["mesh"].code  # its field is a buffer of its own: known
    assert specialise.kinds_key(program) not in (None, both)
    numbers = specialise.SCENE_BINDINGS.numbers
    assert specialise.data_bindings(program) == {numbers["mesh_atlas"], numbers["mesh_grids"]}
    program = encode(Scene(Group(children=[a.copy(), b.copy()])), flat=True)  # (a program keeps its codes)
    program.data.view(np.int32)[1, CODE] = _unknown_code()  # a code outside the primitives' table
    assert specialise.kinds_key(program) is None


def test_the_kinds_pipeline_draws_mesh_nodes_and_profile_solids(renderers, kinds_renderer, tmp_path):
    """Kinds whose field reads a buffer of its own (a mesh's grid, a profile) are drawn by the kinds pipeline
    with those buffers bound, and its image is the interpreter's; the unrolled shader is never built."""
    import trimesh

    plain, _ = renderers
    path = tmp_path / "ring.stl"
    trimesh.creation.torus(0.8, 0.25, major_sections=32, minor_sections=12).export(path)
    ring = copper.mesh_shape(path, 24)
    bar = copper.extrude(copper.polygon([(-0.3, -0.2), (0.4, -0.2), (0.1, 0.4)]), 0.3).translated(0, 0.9, 0)
    scene = Scene(Group(children=[ring, bar, copper.sphere(0.3, position=(1.2, 0, 0))]), floor=True,
                  camera=Camera(yaw=30, pitch=35, distance=5))
    program = encode(scene, flat=True)
    numbers = specialise.SCENE_BINDINGS.numbers
    assert specialise.data_bindings(program) == {numbers["mesh_atlas"], numbers["mesh_grids"], numbers["profiles"]}
    assert specialise.structure(program) is None  # not unrolled
    frame = _specialised(kinds_renderer, scene, variant=specialise.NARROW)  # (hard unions)
    reference = plain.render(scene, SIZE)
    assert {n.id for n in scene.root.children} <= set(np.unique(reference.ids).tolist())
    _same_image(frame, reference)


def test_the_race_repeats_a_fast_frame_so_that_the_frames_decide():
    """On a device where a small frame takes microseconds, each timing of the race draws it up to RACE_REPEAT
    times in one submission (a slow one, as lavapipe's, once), and the faster pipeline wins."""
    import time as _time

    r = Renderer()
    scene = Scene(Group(children=[copper.sphere(1)]), camera=Camera(distance=6))
    r.render(scene, SIZE)
    calls = {"base": [], "special": []}

    def offscreen(pipeline, size, params):
        name = "special" if pipeline == "special" else "base"

        def draw(repeat=1):
            calls[name].append(repeat)
            _time.sleep(repeat * (2e-5 if name == "special" else 4e-5))  # the special one twice as fast
        return draw

    r._offscreen = offscreen
    r.RACE_SECONDS = 1.0  # the probe's frame is far under it: the cap
    assert r._race("special") is True
    assert calls["base"][:3] == [1, 1, 8] and calls["special"][0] == 1  # warm-ups, then the probe: once, 8 times
    timed = calls["base"][3:] + calls["special"][1:]
    assert len(timed) == 2 * r.RACE_ROUNDS and set(timed) == {r.RACE_REPEAT}
    r.RACE_SECONDS = 0.0  # a frame slower than the budget: drawn once a timing
    calls = {"base": [], "special": []}
    assert r._race("special") is True and set(calls["base"] + calls["special"]) == {1}


@pytest.mark.parametrize("each, whole", [(1e-5, True), (2e-3, False)])
def test_the_race_is_at_the_frames_own_size_where_a_small_frame_costs_microseconds(each, whole):
    """A frame of RACE_PIXELS that adds less than RACE_WHOLE_SECONDS to a timing (a GPU's) is raced again at
    the frame's own size, where the pipelines' work rather than the dispatch decides; a slower one (a CPU
    driver's) stays small."""
    import time as _time

    r = Renderer()
    scene = Scene(Group(children=[copper.sphere(1)]), camera=Camera(distance=6))
    r.render(scene, (400, 300))
    sizes = []

    def offscreen(pipeline, size, params):
        sizes.append(size)

        def draw(repeat=1):
            _time.sleep(repeat * each * (0.5 if pipeline == "special" else 1.0))
        return draw

    r._offscreen = offscreen
    assert r._race("special") is True
    small = (round(400 * (r.RACE_PIXELS / 120000) ** 0.5), round(300 * (r.RACE_PIXELS / 120000) ** 0.5))
    assert sizes == [small, small] + ([(400, 300), (400, 300)] if whole else [])


def _narrowing(*nodes):
    return specialise.narrowing(encode(Scene(Group(children=list(nodes))), flat=True))


def test_what_narrows_the_kinds_pipeline():
    """UNIONS: a flat list of primitives folded by hard unions alone, none stretched nor modified;
    TRANSLATED: every primitive moved only (no rotation, no scale). Either gives a narrowed kinds pipeline,
    whose key is the kinds pipeline's with them; neither, none."""
    a, b = copper.sphere(1), copper.box((1, 1, 1), position=(2, 0, 0))
    turned = b.copy(rotation=transform.axis_angle((1, 2, 3), 40.0), scale=1.5)
    both, union, moved, neither = ({"UNIONS": u, "TRANSLATED": t} for u, t in ((1.0, 1.0), (1.0, 0.0), (0.0, 1.0),
                                                                                (0.0, 0.0)))
    assert _narrowing(a, b) == both and _narrowing(a, turned, copper.torus(1, 0.2, visible=False)) == union
    assert _narrowing(a, b.copy(k=0.2)) == moved and _narrowing(a, b.copy(op="subtract")) == moved
    assert _narrowing(a, b.copy(op="intersect")) == moved
    assert _narrowing(a, Group(children=[b.copy(), a.copy()], position=(1, 2, 3))) == moved  # PUSH and POP
    assert _narrowing(a, b.copy(scale=(1, 2, 1))) == neither  # stretched: raised to its box's distance (BOXED)
    assert _narrowing(a, b.copy(modifiers=[copper.Round(0.1)])) == moved
    assert _narrowing(turned, b.copy(k=0.2)) == neither
    # the first rows decide first: a rotation far down the list
    far = [copper.sphere(0.1, position=(i, 0, 0)) for i in range(300)]
    assert _narrowing(*far) == both and _narrowing(*far[:-1], turned) == union
    assert _narrowing(*far[:-1], b.copy(k=0.2)) == moved and _narrowing(*far[:-1], turned.copy(k=0.2)) == neither
    assert specialise.narrowing(encode(Scene(Group(children=[])), flat=True)) == neither

    def keys(*nodes):
        program = encode(Scene(Group(children=list(nodes))), flat=True)
        return specialise.kinds_key(program), specialise.narrow_key(program)
    kinds, narrow = keys(a, b)
    assert narrow.startswith(kinds) and narrow != kinds
    assert keys(a.copy(position=(3, 1, 2)), b.copy(color=(0, 1, 0), size=(2, 1, 1))) == (kinds, narrow)  # data
    assert keys(a, turned)[0] == kinds and keys(a, turned)[1] not in (None, narrow)
    assert keys(a, turned.copy(k=0.2)) == (kinds, None)


@pytest.fixture(scope="module")
def counters(renderers):
    """Counting builds (the depth image holds the primitives each pixel evaluated): the interpreter's, and
    one that draws with the kinds pipelines (the race never picks the unrolled one)."""
    device = renderers[0].device
    interpreted, kinds = Renderer(device, count=True), Renderer(device, count=True)
    interpreted.specialiser = None
    kinds.specialiser.race = lambda special, base: False
    return interpreted, kinds


@pytest.mark.parametrize("moved", [False, True])
def test_the_narrowed_pipeline_draws_the_interpreters_image_and_evaluates_as_much(renderers, kinds_renderer, counters,
                                                                                 moved):
    """UNIONS (rotated and scaled primitives of three kinds, a selection) and TRANSLATED with smooth and
    cutting ops: ids equal, depth and colour within the tests' tolerance, the same evaluations per pixel."""
    plain, _ = renderers
    rng = np.random.default_rng(5)
    kinds = [copper.sphere, lambda r, **kw: copper.box((r, 0.7 * r, r), **kw),
             lambda r, **kw: copper.torus(r, 0.3 * r, **kw)]
    nodes = [kinds[i % 3](float(rng.uniform(0.2, 0.4)), position=tuple(rng.uniform(-2, 2, 3)),
                          color=tuple(rng.uniform(0.2, 0.9, 3))) for i in range(specialise.MAX_INSTRUCTIONS + 6)]
    for i, node in enumerate(nodes):
        if moved:
            node.k, node.op = float(rng.choice([0.0, 0.2])), "subtract" if i % 5 == 4 else "union"
        else:
            node.rotation = transform.axis_angle(rng.normal(size=3), float(rng.uniform(0, 180)))
            node.scale = float(rng.uniform(0.8, 1.5))
    scene = Scene(Group(children=nodes), floor=True, camera=Camera(yaw=20, pitch=30, distance=7))
    program = encode(scene, flat=True)
    expected = {"UNIONS": float(not moved), "TRANSLATED": float(moved)}
    assert specialise.narrowing(program) == expected
    selected = frozenset({nodes[0].id, nodes[4].id})
    frame = _specialised(kinds_renderer, scene, selected, variant=specialise.NARROW)
    entry = kinds_renderer.specialiser.entries[specialise.NARROW, specialise.narrow_key(program)]
    assert {n: entry.build[2][n] for n in expected} == expected  # the constants it was built with
    reference = plain.render(scene, SIZE, selected)
    assert len(set(np.unique(reference.ids).tolist()) & {n.id for n in nodes}) >= 10
    # the same bits (a partial frame keeps pixels that another pipeline drew: copper.gpu.renderer)
    assert (frame.ids == reference.ids).all() and (frame.color == reference.color).all()
    assert np.array_equal(frame.depth, reference.depth)
    interpreted, narrowed = counters
    counts = interpreted.render(scene, SIZE).depth
    _specialised(narrowed, scene, variant=specialise.NARROW)
    assert counts.max() > 10 and (counts == narrowed.render(scene, SIZE).depth).all()


def test_an_edit_that_ends_the_narrowing_keeps_the_kinds_pipeline_until_the_next_is_built(renderers, kinds_renderer):
    plain, _ = renderers
    nodes = [copper.sphere(0.4, position=(i - 3.0, 0, 0)) for i in range(7)]
    scene = Scene(Group(children=nodes), floor=True, camera=Camera(yaw=10, pitch=20, distance=6))
    first = _specialised(kinds_renderer, scene, variant=specialise.NARROW)
    narrow = kinds_renderer.active_pipeline()
    _same_image(first, plain.render(scene, SIZE))
    for edit in (lambda n: setattr(n, "k", 0.3), lambda n: setattr(n, "rotation", transform.axis_angle((0, 0, 1), 30))):
        edit(nodes[3])
        frame = kinds_renderer.render(scene, SIZE)
        assert _variant(kinds_renderer) == specialise.KINDS  # not the interpreter, not the stale narrow one
        _same_image(frame, plain.render(scene, SIZE))
    assert specialise.narrow_key(kinds_renderer.scene.program) is None  # a smooth k and a rotation: no narrowing
    nodes[3].k, nodes[3].rotation = 0.0, (1.0, 0.0, 0.0, 0.0)
    kinds_renderer.render(scene, SIZE)
    assert kinds_renderer.active_pipeline() is narrow  # undone: its pipeline again


def test_a_patch_carries_what_narrows_the_kinds_pipeline():
    """A patch reads the rows it wrote for what narrows (``carry_narrowing``), not the whole list: after a
    move, an add, a rotation and a smooth k, what it carries is what the patched program gives afresh."""
    import dataclasses

    from copper.gpu.device import device
    from copper.gpu.scene_buffers import SceneBuffers
    spheres = [copper.sphere(0.3, position=(float(i), 0.0, 0.0)) for i in range(400)]
    scene = Scene(Group(children=spheres))
    buffers = SceneBuffers(device(), cull=True, grid=True)
    program = buffers.update(scene)
    assert specialise.narrowing(program) == {"UNIONS": 1.0, "TRANSLATED": 1.0}
    edits = [lambda: setattr(spheres[200], "position", (200.0, 0.1, 0.0)),
             lambda: scene.add(copper.sphere(0.3, position=(100.0, 0.2, 0.0))),
             lambda: setattr(spheres[10], "rotation", transform.axis_angle((0, 0, 1), 30.0)),
             lambda: setattr(spheres[20], "k", 0.2)]
    seen = []
    for edit in edits:
        edit()
        program = buffers.update(scene)
        assert buffers.last_update == "patched"
        seen.append(specialise.narrowing(program))
        assert seen[-1] == specialise.narrowing(dataclasses.replace(program))  # (made afresh)
    assert seen[1] == {"UNIONS": 1.0, "TRANSLATED": 1.0} and seen[2] == {"UNIONS": 1.0, "TRANSLATED": 0.0}
