"""The encoder's reading of the scene (copper.gpu.program._Tree): the fields it reads in bulk, a kind of
node at a time, against each node read on its own."""

import numpy as np
import pytest
from random_scenes import BOUNDED, MODIFIER_KINDS, random_modifier, random_primitive, random_scene

from copper.gpu import program
from copper.gpu.program import OP_CODES, encode
from copper.gpu.scene_buffers import materials
from copper.scene import Group, Primitive, Scene
from copper.sdf.primitives import SPECS


def _every_kind_scene(rng) -> Scene:
    """Every primitive kind (but the mesh node) under every op, uniform and non-uniform scales, every
    modifier on a primitive and on a group, hidden nodes and nested groups (one stretched)."""
    root = Group()
    for j, kind in enumerate(BOUNDED + ["plane"]):
        node = random_primitive(rng, kind, stretch=True)
        node.op = ("union", "subtract", "intersect")[j % 3]
        if kind != "plane" and j < len(MODIFIER_KINDS):
            node.modifiers = (random_modifier(rng, MODIFIER_KINDS[j]),)
        node.roughness, node.metalness, node.emission = rng.uniform(0, 1, 3).tolist()
        root.add(node)
    inner = Group(scale=(1.0, 2.0, 0.5), modifiers=(random_modifier(rng, "twist"),))
    inner.add(random_primitive(rng, "box"))
    hidden = random_primitive(rng, "sphere")
    hidden.visible = False
    inner.add(hidden)
    nested = Group(op="intersect", k=0.2)
    nested.add(random_primitive(rng, "torus"))
    inner.add(nested)
    root.add(inner)
    root.children[0].op = "union"
    return Scene(root, floor=False)


def _read_alone(tree) -> None:
    """Assert that every node's fields in ``tree`` are what reading that node alone gives."""
    widths = {kind: spec.widths() for kind, spec in SPECS.items()}
    for i, node in enumerate(tree.nodes):
        assert tree.code[i] == (0 if isinstance(node, Group) else SPECS[node.kind].code)
        assert tree.op[i] == OP_CODES[node.op] and tree.ids[i] == node.id
        assert tree.modified[i] == bool(node.modifiers)
        assert tree.k[i] == node.k * tree.parent_s[i]
        if isinstance(node, Group):
            continue
        assert tree.color[i].tolist() == list(node.color)
        params = []
        for name, width in zip(SPECS[node.kind].sizes, widths[node.kind]):
            value = getattr(node, name)
            params += [value] if width == 1 else list(value)
        assert tree.params[i].tolist() == params + [0.0] * (4 - len(params))


@pytest.mark.parametrize("seed", range(4))
def test_tree_reads_every_field_of_every_kind_as_each_node_alone(seed):
    rng = np.random.default_rng(seed)
    scene = _every_kind_scene(rng)
    tree = program._Tree(scene.root)
    assert len(tree.nodes) == sum(1 for n in scene.root.walk() if n.visible)  # (not the hidden sphere)
    # (every kind but the mesh node, made from a file: tests/test_mesh_import.py encodes those)
    assert set(tree.code.tolist()) == {0} | {s.code for kind, s in SPECS.items() if kind != "mesh"}
    assert tree.modified.sum() == len(MODIFIER_KINDS) + 1
    _read_alone(tree)


@pytest.mark.parametrize("seed", range(6))
def test_encoding_is_that_of_fields_read_a_node_at_a_time(seed, monkeypatch):
    """The instructions, items, bounds and modifier records of scenes of every kind, as encoded, against
    the encoding whose field reader (program._columns) reads every node alone in plain Python."""
    rng = np.random.default_rng(100 + seed)
    scene = _every_kind_scene(rng) if seed % 2 else random_scene(rng, n=30, depth=3, stretch=True, solids=True,
                                                               modified=0.3)
    selected = {n.id for n in list(scene.root.walk())[::3]}
    fast = [encode(scene, selected, flat=flat) for flat in (True, False)]

    def columns(nodes, names, widths):
        out = {}
        for name, width in zip(names, widths):
            values = [getattr(n, name) for n in nodes]
            if width == 1 and any(isinstance(v, tuple) for v in values):
                raise TypeError("a tuple among numbers")
            out[name] = np.array(values, np.float64).reshape(len(nodes), *(() if width == 1 else (width,)))
        return out

    monkeypatch.setattr(program, "_columns", columns)
    slow = [encode(scene, selected, flat=flat) for flat in (True, False)]
    for a, b in zip(fast, slow):
        assert a.data.tobytes() == b.data.tobytes() and a.modifiers.tobytes() == b.modifiers.tobytes()
        assert [id(n) for n in a.nodes] == [id(n) for n in b.nodes] and a.unbounded == b.unbounded
        assert np.array_equal(a.bounds[0], b.bounds[0]) and np.array_equal(a.bounds[1], b.bounds[1])
        assert materials(a).tobytes() == materials(b).tobytes()
    for name, value in vars(slow[0].items).items():
        assert np.array_equal(getattr(fast[0].items, name), value), name
    # the materials are each primitive's own
    prims = [(row, n) for row, n in enumerate(fast[0].nodes) if isinstance(n, Primitive)
             and fast[0].data.view(np.int32)[row, program.CODE] < program.CODE_PUSH]
    mats = materials(fast[0])
    assert [mats[row]["roughness"] for row, _ in prims] == [np.float32(n.roughness) for _, n in prims]
    assert [mats[row]["emission"] for row, _ in prims] == [np.float32(n.emission) for _, n in prims]
