"""The scene: a root group of nodes plus the floor, the light, the camera and the render settings."""

from __future__ import annotations

import math
from itertools import chain, repeat
from operator import attrgetter
from typing import Any, ClassVar

import numpy as np

from . import fields as f
from .errors import SceneError
from .modifiers import BOUNDED_ONLY, MAX_NESTED
from .nodes import Group, Node, Primitive, Tracker, adopt

# The deepest nesting of groups the GPU interpreter folds (its stack size); the root counts as one.
MAX_DEPTH = 16
# The most nodes a scene holds (its root included). Twice the largest scene measured in use (200000),
# and the renderer holds it (lavapipe renders 10000 in 18 s, an H100 at 157 FPS); its file stays within
# files.MAX_FILE_BYTES (some 600 bytes a node at the deepest nesting, with full digits) and loads in
# seconds, so a larger file is refused before its nodes are built.
MAX_NODES = 500_000
# Scene.remove keeps the positions of the children of at most this many groups, and of at most this many
# nodes added to one of them since (or edits of its list since, beyond which they are made again)
POSITIONS_GROUPS = 8
POSITIONS_LATE = 1024


class Light(f.Validated):
    """One point light: ``position`` in world units, or None to place it from the scene's bounds (above
    and to the left of the shape, at any scale); ``color`` sRGB, each in [0, 1]."""

    FIELDS: ClassVar[dict] = {"position": f.optional(f.vec3), "color": f.color}

    def __init__(self, position=None, color=(1.0, 1.0, 1.0)):
        self._set_fields(dict(position=position, color=color))

    # where a light without a position sits, relative to the centre of the scene's box, in box radii
    PLACED = (-1.2, 2.2, 0.9)

    def placed(self, bounds) -> np.ndarray:
        """The light's world position for a scene whose surface lies in ``bounds`` (lo, hi) or None."""
        if self.position is not None:
            return np.asarray(self.position, dtype=float)
        lo, hi = (np.zeros(3), np.zeros(3)) if bounds is None else (np.asarray(b, float) for b in bounds)
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6) if bounds is not None else 2.5
        return (lo + hi) / 2 + radius * np.asarray(self.PLACED)


class Camera(f.Validated):
    """An orbit camera: it looks at ``target`` from ``distance`` away, turned by ``yaw`` and ``pitch``.

    Angles are in degrees. At yaw 0 and pitch 0 the eye sits on +z and looks along -z; positive pitch
    raises the eye. ``fov`` is the vertical field of view.
    """

    FIELDS: ClassVar[dict] = {
        "target": f.vec3,
        "yaw": f.number,
        "pitch": f.number,
        "distance": f.positive,
        "fov": f.positive,
    }

    def __init__(self, target=(0.0, 0.0, 0.0), yaw=30.0, pitch=20.0, distance=10.0, fov=50.0):
        self._set_fields(dict(target=target, yaw=yaw, pitch=pitch, distance=distance, fov=fov))

    def eye(self) -> np.ndarray:
        """The eye position in world units."""
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        offset = np.array([math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)])
        return np.asarray(self.target) + self.distance * offset

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit (forward, right, up) vectors of the view."""
        forward = np.asarray(self.target) - self.eye()
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, (0.0, 1.0, 0.0))
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def ray(self, x: float, y: float, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Origin and unit direction of the ray through pixel coordinates (x, y), y down, as the renderer casts it."""
        forward, right, up = self.basis()
        t = math.tan(math.radians(self.fov) / 2)
        u = (2.0 * x / width - 1.0) * t * width / height
        v = (1.0 - 2.0 * y / height) * t
        d = forward + u * right + v * up
        return self.eye(), d / np.linalg.norm(d)

    def project(self, point, width: int, height: int) -> tuple[float, float, float]:
        """Pixel coordinates (x, y) and view depth of a world point; the inverse of :meth:`ray`."""
        forward, right, up = self.basis()
        rel = np.asarray(point, dtype=float) - self.eye()
        z = float(rel @ forward)
        t = math.tan(math.radians(self.fov) / 2)
        u = float(rel @ right) / z / (t * width / height)
        v = float(rel @ up) / z / t
        return (u + 1.0) * width / 2, (1.0 - v) * height / 2, z

    def fit(self, bounds, aspect: float = 1.0, margin: float = 1.1) -> Camera:
        """Aim at the centre of ``bounds`` (lo, hi; world units) and move to the distance where their
        bounding sphere, grown by ``margin``, fills the view of ``aspect`` (width / height) as far as the
        narrower field of view allows; yaw, pitch and fov stay. None (nothing to show) leaves the camera."""
        if bounds is None:
            return self
        lo, hi = (np.asarray(b, dtype=float) for b in bounds)
        radius = max(float(np.linalg.norm(hi - lo)) / 2, f.MIN_SIZE) * margin
        half = math.radians(self.fov) / 2
        narrow = min(half, math.atan(math.tan(half) * aspect))
        self.target = tuple((lo + hi) / 2)
        self.distance = radius / math.sin(narrow)
        return self

    def _after_set(self, name: str) -> None:
        if name == "pitch" and not -89.9 <= self.pitch <= 89.9:
            raise SceneError(f"camera: pitch must be in [-89.9, 89.9] degrees, got {self.pitch:g}", field=name)
        if name == "fov" and not 1.0 <= self.fov <= 170.0:
            raise SceneError(f"camera: fov must be in [1, 170] degrees, got {self.fov:g}", field=name)


class RenderSettings(f.Validated):
    """How the scene is drawn (copper/gpu/wgsl/render.wgsl; docs/shading.md).

    ``shadows``, ``softness``: the key light's soft shadow and its penumbra's width (a ratio: any scale).
    ``max_steps``: the sphere tracer's step limit. ``background_top``, ``background_bottom``: the sky's
    gradient (sRGB), which also lights the scene from every side with strength ``ambient``.
    ``ambient_occlusion``: how much the ambient light is dimmed in creases (0: off, skipped).
    ``ao_radius``: how far the occlusion looks, world units (None: from the sizes of the primitives).
    ``exposure``: a multiplier of the light before the filmic tone curve. ``floor_height``: the floor's
    y, world units (None: just under the scene's lowest point).
    """

    FIELDS: ClassVar[dict] = {
        "shadows": f.boolean,
        "softness": f.positive,
        "max_steps": f.int_range(1, 10000),
        "background_top": f.color,
        "background_bottom": f.color,
        "ambient": f.non_negative,
        "ambient_occlusion": f.non_negative,
        "ao_radius": f.optional(f.positive),
        "exposure": f.positive,
        "floor_height": f.optional(f.number),
    }

    def __init__(self, shadows=True, softness=0.2, max_steps=256, background_top=(0.32, 0.42, 0.58),
                 background_bottom=(0.75, 0.78, 0.82), ambient=0.6, ambient_occlusion=1.0, ao_radius=None,
                 exposure=1.0, floor_height=None):
        self._set_fields(dict(shadows=shadows, softness=softness, max_steps=max_steps,
                              background_top=background_top, background_bottom=background_bottom,
                              ambient=ambient, ambient_occlusion=ambient_occlusion, ao_radius=ao_radius,
                              exposure=exposure, floor_height=floor_height))


class Scene(f.Validated):
    """Everything a file stores. ``root`` is the group whose fold is the shape.

    The scene numbers its nodes and counts their edits (:attr:`revision`); the floor, light, camera and
    render settings are view state, which only changes the renderer's uniforms and is not counted.
    Nodes that no scene had numbered get ids 1, 2, ... in fold order after any ids they were given, so a
    scene built by the same code gets the same ids in any process.
    """

    FIELDS: ClassVar[dict] = {"floor": f.boolean}

    def __init__(self, root: Group | None = None, *, floor: bool = True, light: Light | None = None,
                 camera: Camera | None = None, render: RenderSettings | None = None):
        object.__setattr__(self, "_tracker", Tracker())
        self.root = Group(name="Scene") if root is None else root
        self.floor = floor
        self.light = Light() if light is None else light
        self.camera = Camera() if camera is None else camera
        self.render = RenderSettings() if render is None else render
        self.validate()

    def _label(self) -> str:
        return "scene"

    @property
    def revision(self) -> int:
        """Increases with every edit of a node in the tree (not with view state): what caches compare."""
        return self._tracker.revision

    def _changed(self, name: str) -> None:
        if name == "root":
            self._tracker.revision += 1
            if isinstance(self.root, Node):
                adopt(self.root, {self._tracker})
            self._tracker.restart_log()

    def changes_since(self, revision: int) -> list[tuple[Node, set[str]]] | None:
        """The nodes edited after ``revision`` (see :attr:`revision`), each with the names of the fields
        that changed ("children" for a group's list); None where that is no longer known (rebuild)."""
        return self._tracker.changes_since(revision)

    def children_window(self, revision: int, group: Group | None = None) -> tuple[int, int, int] | None:
        """Where the children of ``group`` (the root's by default) changed after ``revision``: (a, old_end,
        new_end), the list then and now differing at most in the then ``[a:old_end]`` being the now
        ``[a:new_end]``; None where that is not known (see ``Tracker.children_window``)."""
        return self._tracker.children_window(revision, self.root if group is None else group)

    @classmethod
    def of(cls, shape: Node | Scene, **settings: Any) -> Scene:
        """A scene holding ``shape`` (a scene is returned as it is)."""
        if isinstance(shape, Scene):
            return shape
        if not isinstance(shape, Node):
            raise TypeError(f"expected a copper node or scene, got {type(shape).__name__}")
        root = shape if isinstance(shape, Group) else Group(children=[shape], name="Scene")
        return cls(root, **settings)

    # -- queries --------------------------------------------------------------------------------------
    def nodes(self):
        """Every node below the root, depth first in fold order."""
        it = self.root.walk()
        next(it)
        return it

    def find(self, node_id: int) -> Node | None:
        """The node of id ``node_id`` in the tree (None if there is none)."""
        return self._lookup()[0].get(node_id)

    def parent_of(self, node: Node) -> Group | None:
        """The group whose child ``node`` is (None for the root and for nodes not in the tree)."""
        return self._lookup()[1].get(id(node))

    def count(self) -> int:
        """How many nodes the tree holds below the root."""
        return len(self._lookup()[1])

    def _lookup(self) -> tuple[dict[int, Node], dict[int, Group]]:
        """The tree's nodes by id and their parents by ``id()``, made again only after an edit of the tree's
        shape or ids (as :meth:`validate` walks), so that the modeler's every-frame look-ups of the
        selection cost nothing in a scene of any size."""
        stamp = (self._tracker.revision, id(self.root))
        cached = self.__dict__.get("_lookups")
        if cached is not None and (cached[0] == stamp or (cached[0][1] == stamp[1] and _fields_only(
                self._tracker.changes_since(cached[0][0])))):
            object.__setattr__(self, "_lookups", (stamp, *cached[1:]))
            return cached[1], cached[2]
        by_id: dict[int, Node] = {}
        parents: dict[int, Group] = {}
        for level in reversed(levels(self.root)):  # (an id used twice, which validate refuses: the higher)
            by_id.update(zip(map(attrgetter("id"), reversed(level)), reversed(level)))
            for g in level:
                if isinstance(g, Group):
                    parents.update(zip(map(id, g.children), repeat(g)))
        object.__setattr__(self, "_lookups", (stamp, by_id, parents, self.root))  # (the root held: its id)
        return by_id, parents

    # -- edits ----------------------------------------------------------------------------------------
    def add(self, node: Node, parent: Group | None = None, index: int | None = None) -> Node:
        """Add ``node`` under ``parent`` (the root by default), giving it a fresh id if its id is taken.

        In a checked scene without modifiers the checks of the new subtree are made on it alone, with the
        lookups of :meth:`find` kept up to date, so an add costs the size of what is added, not of the
        scene (else the tree is checked whole, as :meth:`validate` does)."""
        group = parent or self.root
        known = self._checked()
        by_id = known[0] if known is not None else {
            n.id: n for n in chain.from_iterable(levels(self.root))}
        nodes = list(node.walk())
        used: set[int] = set()
        for n in nodes:
            if n.id in by_id or n.id in used:  # a taken id: the scene numbers it anew when it joins
                object.__setattr__(n, "_auto_id", True)
            used.add(n.id)
        group.add(node, index)
        kept = self.__dict__.get("_positions", {}).get(id(group))
        tracker = self._tracker
        last = tracker.log[-1] if tracker.log else None  # (where the add put it, as the tracker noted it)
        span = tracker.spans.get(tracker.revision) if last is not None and last[1] is group else None
        if kept is not None and kept[0] is group and span is not None:
            late = kept[3]
            if len(late) >= POSITIONS_LATE:
                late.clear()
            late[id(node)] = (span[0], tracker.revision)
        if known is None or not self._added(known, nodes, group):
            self.validate()
        return node

    def remove(self, node: Node) -> None:
        known = self._checked()
        parent = self.parent_of(node)
        if parent is None:
            raise SceneError(f"scene: node '{node.name}' (id {node.id}) is not in the scene")
        index = self._position(parent, node)
        del parent.children[index]  # (one entry in an open undo journal, not a copy of the list)
        if known is not None:  # taking a subtree out of a tree without modifiers keeps it valid
            by_id, parents = known
            for n in node.walk():
                by_id.pop(n.id, None)
                parents.pop(id(n), None)
            self._stamp(by_id, parents)

    def _position(self, group: Group, node: Node) -> int:
        """The index of ``node`` (a child of ``group``) in ``group``'s children. Where a group's children
        were first looked up, their positions are kept (and those of nodes :meth:`add` put in since, with
        the revision of each), brought up to date by the edits of the list that the tracker noted since
        (``Tracker.children_spans``) and checked against the list, so that a delete in a long list does not
        search it. Where they do not tell (a node put in behind the scene's back, a list sorted), the
        positions are made again."""
        kids, tracker = group.children, self._tracker
        kept = self.__dict__.get("_positions")
        if kept is None:
            kept = {}
            object.__setattr__(self, "_positions", kept)
        entry = kept.get(id(group))
        if entry is not None and entry[0] is group:
            _, revision, base, late = entry
            at, since = late.get(id(node), (base.get(id(node)), revision))
            spans = None if at is None else tracker.children_spans(since, group)  # (None: put in behind its back)
            if spans is not None and len(spans) <= POSITIONS_LATE:
                for i, r, k in spans:
                    if at >= i + r:
                        at += k - r
                    elif at >= i:  # (taken out since, and put back)
                        break
                else:
                    if at < len(kids) and kids[at] is node:
                        late.pop(id(node), None)
                        return at
        if id(group) not in kept and len(kept) >= POSITIONS_GROUPS:
            kept.clear()
        base = dict(zip(map(id, reversed(kids)), range(len(kids) - 1, -1, -1)))  # (the first of each: a search's)
        kept[id(group)] = (group, tracker.revision, base, {})
        return base[id(node)]  # (parent_of says it is there)

    def _checked(self) -> tuple[dict[int, Node], dict[int, Group]] | None:
        """The lookups of a tree that passed :meth:`validate` at its current revision and holds no
        modifiers (where an edit's checks may be made on what it changed alone), else None."""
        try:
            self.validate()
        except SceneError:  # (the edit's own check names the fault)
            return None
        stamp = (self._tracker.revision, id(self.root))
        if self.__dict__.get("_plain") != stamp:
            return None
        return self._lookup()

    def _added(self, known, nodes: list[Node], group: Group) -> bool:
        """The checks of :func:`check_tree` for ``nodes`` (a subtree just put into ``group``) against the
        rest of the tree, with the lookups brought up to date; False where only the whole walk will do
        (``group`` outside the tree, modifiers, or a fault, which the walk then names)."""
        by_id, parents = known
        depth, g = 0, group  # the group's level (the root's is 0)
        while g is not self.root:
            g = parents.get(id(g))
            if g is None:
                return False
            depth += 1
        level = {id(nodes[0]): depth + 1}
        for n in nodes:
            if isinstance(n, Group):
                if level[id(n)] >= MAX_DEPTH:
                    return False
                level.update(zip(map(id, n.children), repeat(level[id(n)] + 1)))
        if (len(parents) + 1 + len(nodes) > MAX_NODES or any(map(attrgetter("modifiers"), nodes))
                or len(set(map(id, nodes))) < len(nodes) or any(id(n) in parents or n is self.root for n in nodes)):
            return False
        ids = [n.id for n in nodes]
        if len(set(ids)) < len(ids) or any(i in by_id for i in ids):
            return False
        by_id.update(zip(ids, nodes))
        parents[id(nodes[0])] = group
        for n in nodes:
            if isinstance(n, Group):
                parents.update(zip(map(id, n.children), repeat(n)))
        self._stamp(by_id, parents)
        return True

    def _stamp(self, by_id: dict[int, Node], parents: dict[int, Group]) -> None:
        """Mark the tree checked, without modifiers, with these lookups, at its current revision."""
        stamp = (self._tracker.revision, id(self.root))
        object.__setattr__(self, "_lookups", (stamp, by_id, parents, self.root))
        object.__setattr__(self, "_validated", stamp)
        object.__setattr__(self, "_plain", stamp)

    # -- checks ---------------------------------------------------------------------------------------
    def validate(self) -> Scene:
        """Check what single assignments cannot: unique ids, a tree (no node twice), the nesting depth, the
        node count. Every entry point that evaluates a scene calls it; it walks the tree only when the tree
        changed (``revision``) since the last walk that passed."""
        if not isinstance(self.root, Group):
            raise SceneError(f"scene: root must be a group, got {type(self.root).__name__}")
        stamp = (self._tracker.revision, id(self.root))
        last = self.__dict__.get("_validated")
        if last == stamp:
            return self
        if last is not None and last[1] == stamp[1] and _fields_only(self._tracker.changes_since(last[0])):
            if self.__dict__.get("_plain") == last:  # (no edit of a node's modifiers since)
                object.__setattr__(self, "_plain", stamp)
            object.__setattr__(self, "_validated", stamp)
            return self
        plain = check_tree(self.root)
        object.__setattr__(self, "_validated", stamp)
        object.__setattr__(self, "_plain", stamp if plain else None)
        return self

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Scene) and self.root == other.root and self.floor == other.floor
                and self.light == other.light and self.camera == other.camera and self.render == other.render)

    __hash__ = None  # type: ignore[assignment]


# Edits of these change what check_tree checks; every other field is checked when it is assigned.
_TREE_FIELDS = frozenset({"children", "id", "modifiers"})


def _fields_only(changes: list[tuple[Node, set[str]]] | None) -> bool:
    """Whether ``changes`` (Tracker.changes_since) are known and leave the tree's shape and ids alone."""
    return changes is not None and all(names.isdisjoint(_TREE_FIELDS) for _, names in changes)


def levels(root: Node) -> list[list]:
    """The tree below ``root`` a depth at a time (the root's level first), each level in fold order of
    its groups; stops past MAX_NODES nodes or MAX_DEPTH + 1 levels (where check_tree finds a fault)."""
    out, level, count = [], [root], 0
    while level and count <= MAX_NODES and len(out) <= MAX_DEPTH + 1:
        out.append(level)
        count += len(level)
        level = list(chain.from_iterable(n.children for n in level if isinstance(n, Group)))
    return out


def check_tree(root: Node) -> bool:
    """The checks of :meth:`Scene.validate` on the tree below ``root``: unique ids, no node twice, the
    nesting depth (MAX_DEPTH; a primitive with modifiers counts as a level, as a group does) and of
    modified nodes (MAX_NESTED), and the node count (MAX_NODES). True where no node has modifiers.

    A level at a time, in a few passes of C code each (it runs after every add or delete in a scene of
    up to MAX_NODES); where that finds a fault, or a node has modifiers, the walk below checks node by
    node (and finds which, for its message)."""
    tree = levels(root)
    nodes = list(chain.from_iterable(tree))
    deepest = len(tree) > MAX_DEPTH and any(isinstance(n, Group) for n in tree[MAX_DEPTH])
    if (len(nodes) <= MAX_NODES and not deepest and all(map(Node.__instancecheck__, nodes))
            and len(set(map(id, nodes))) == len(nodes) and len(set(map(attrgetter("id"), nodes))) == len(nodes)
            and not any(map(attrgetter("modifiers"), nodes))):
        return True
    _walk_checks(root)
    return False


def _reach(node: Node) -> str:
    """Whether ``node``'s shape is "empty", "bounded" or "unbounded" (a plane reaching it through unions),
    by the rules that copper.sdf.bounds folds boxes with. Its modifiers do not change it: they keep what
    they are given, and those that could not are refused on an unbounded shape."""
    if not node.visible:
        return "empty"
    if isinstance(node, Primitive):
        return "unbounded" if node.kind == "plane" else "bounded"
    acc = "empty"
    for child in node.children:
        reach = _reach(child)
        if child.op == "union":
            if reach != "empty" and acc != "unbounded":
                acc = reach
        elif child.op == "intersect":
            if reach == "empty":
                acc = "empty"
            elif acc == "unbounded" and reach == "bounded":
                acc = "bounded"
    return acc


def _walk_checks(root: Node) -> None:
    """check_tree's checks node by node, raising the first fault met."""
    seen: dict[int, Node] = {}
    objects: set[int] = set()
    todo = [(root, 1, 0)]
    while todo:
        node, depth, modified = todo.pop()
        if id(node) in objects:
            raise SceneError(f"scene: node '{node.name}' (id {node.id}) appears twice in the tree")
        objects.add(id(node))
        if len(objects) > MAX_NODES:
            raise SceneError(f"scene: more than {MAX_NODES} nodes; a scene holds at most {MAX_NODES} nodes")
        if node.id in seen:
            raise SceneError(f"scene: id {node.id} is used by both '{seen[node.id].name}' and '{node.name}'")
        seen[node.id] = node
        if node.modifiers:
            modified += 1
            if modified > MAX_NESTED:
                raise SceneError(f"scene: node '{node.name}' (id {node.id}) has modifiers inside {modified - 1} "
                                 f"modified nodes; at most {MAX_NESTED} may nest", field="modifiers")
            needs = [i for i, m in enumerate(node.modifiers) if m.kind in BOUNDED_ONLY]
            if needs and _reach(node) == "unbounded":
                m = node.modifiers[needs[0]]
                raise SceneError(f"{node._label()}: modifiers[{needs[0]}] {m.kind} needs a bounded shape; this one "
                                 f"reaches to infinity (a plane in a union): cut it with an intersection first",
                                 field="modifiers")
        if isinstance(node, Group) or node.modifiers:
            if depth > MAX_DEPTH:
                what = "group" if isinstance(node, Group) else "modified node"
                raise SceneError(f"scene: {what} '{node.name}' (id {node.id}) is nested {depth} deep; "
                                 f"at most {MAX_DEPTH} levels are supported")
        if isinstance(node, Group):
            for c in reversed(node.children):
                if not isinstance(c, Node):
                    raise SceneError(f"{node._label()}: children must be nodes, got {type(c).__name__}")
                todo.append((c, depth + 1, modified))
