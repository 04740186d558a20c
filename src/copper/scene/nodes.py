"""Scene nodes: primitives and groups, with their transforms, colours and operations.

A group folds its children left to right into a running result that starts far away: each child is
combined with what came before by its own ``op`` (union, subtract, intersect) and blend radius ``k``
(0 is the hard operator). The builder methods (``translated``, ``rotated``, ``|``, ``-``, ``&`` ...)
return new nodes and never change their operands, so shapes can be reused like values.
"""

from __future__ import annotations

import copy as _copy
import itertools
import warnings
import weakref
from collections.abc import Iterator
from typing import Any, ClassVar

from . import fields as f
from . import mesh_grid, transform
from . import modifiers as mods
from .errors import SceneError

OPS = ("union", "subtract", "intersect")

# Ids of nodes that no scene has numbered yet: high, counting down, so that they never meet the ids a
# scene gives (1, 2, ...) before that scene renumbers them.
_provisional = itertools.count(2**31 - 1, -1)


def new_id() -> int:
    """A provisional node id, unique in this process, for a node that no scene has numbered yet."""
    return next(_provisional)


class Tracker:
    """One scene's record of its node tree: the revision that every edit of a node in it increases, the
    allocator of its node ids (1, 2, ...; ids 0 and -1 are the floor and the background), and a log of
    which nodes changed at which revision.

    Every node of the tree holds its scene's tracker (weakly: a node outlives the throwaway scenes that
    ``copper.render(shape)`` makes), so an edit anywhere in the tree reaches the scene without a walk, and
    view state (camera, light, render settings) never touches it: caches of the encoded scene key on
    ``revision``. A node can sit in two scenes at once; both then see its edits.

    The log lets a cache that saw revision r ask what changed since (:meth:`changes_since`) and patch only
    that, however many caches there are. It keeps at most LOG_LIMIT entries: a cache further behind, or
    one from before the log was restarted (a new root), gets None and rebuilds. An edit of a group's
    children that took some out or put some in at one place also notes where (``spans``), so that what
    changed in a long list is found without comparing it whole (:meth:`children_window`).

    ``journal``, while it is a list (an undo step is open: ``copper.app.history``), gains what each edit
    changed before it changed it, so that the edit can be replayed backwards (:func:`replay`): a field's
    old value ``(node, name, old)``, a child put in or taken out ``(group, INSERT or REMOVE, index,
    child)``, a list of children rewritten whole ``(group, LIST, old children)``. Its size follows the
    edit, not the scene.
    """

    __slots__ = ("revision", "next_id", "log", "log_from", "spans", "journal", "__weakref__")
    LOG_LIMIT = 1 << 14

    def __init__(self) -> None:
        self.revision = 0
        self.next_id = 1
        self.log: list[tuple[int, Node, str]] = []  # (revision after the edit, node, field or "children")
        self.log_from = 0  # the log holds every edit after this revision
        # (index, taken out, put in) of each logged edit of a list of children that was one such splice, by
        # the revision it made
        self.spans: dict[int, tuple[int, int, int]] = {}
        self.journal: list[tuple] | None = None

    def record(self, node: Node, name: str, span: tuple[int, int, int] | None = None) -> None:
        """Count an edit of ``node``'s field ``name`` ("children": its list of children; ``span``: the
        edit took ``span[1]`` children out at index ``span[0]`` and put ``span[2]`` in there)."""
        self.revision += 1
        log = self.log
        log.append((self.revision, node, name))
        if span is not None:
            self.spans[self.revision] = span
        if len(log) > self.LOG_LIMIT:
            drop = len(log) // 2
            self.log_from = log[drop - 1][0]
            del log[:drop]
            self.spans = {r: v for r, v in self.spans.items() if r > self.log_from}

    def restart_log(self) -> None:
        """Forget the log: whatever happened before now is unknown to it (a new root, bulk renumbering)."""
        self.log.clear()
        self.spans.clear()
        self.log_from = self.revision

    def changes_since(self, revision: int) -> list[tuple[Node, set[str]]] | None:
        """The nodes edited after ``revision``, each with the names of its fields that changed ("children"
        for its list of children); None where the log no longer reaches back that far."""
        if revision < self.log_from or revision > self.revision:
            return None
        log, out = self.log, {}
        lo, hi = 0, len(log)
        while lo < hi:  # the first entry after ``revision`` (the log is in revision order)
            mid = (lo + hi) // 2
            if log[mid][0] <= revision:
                lo = mid + 1
            else:
                hi = mid
        for _, node, name in log[lo:]:  # (nodes compare by value: keyed by identity)
            out.setdefault(id(node), (node, set()))[1].add(name)
        return list(out.values())

    def children_spans(self, revision: int, group: Node) -> list[tuple[int, int, int]] | None:
        """The edits of ``group``'s children after ``revision``, in order, each (index, taken out, put in);
        None where they are not known (the log does not reach back, or an edit rewrote the list whole,
        sliced or reordered it)."""
        if revision < self.log_from or revision > self.revision:
            return None
        log, spans = self.log, self.spans
        lo, hi = 0, len(log)
        while lo < hi:
            mid = (lo + hi) // 2
            if log[mid][0] <= revision:
                lo = mid + 1
            else:
                hi = mid
        out = []
        for rev, node, name in log[lo:]:
            if node is group and name == "children":
                span = spans.get(rev)
                if span is None:
                    return None
                out.append(span)
        return out

    def children_window(self, revision: int, group: Node) -> tuple[int, int, int] | None:
        """Where ``group``'s children changed after ``revision``: (a, old_end, new_end) such that the list
        then and the list now differ at most in the then ``[a:old_end]`` being the now ``[a:new_end]`` (the
        children before ``a`` and after the ends are the same nodes; (0, 0, 0): no change); None where
        that is not known (:meth:`children_spans`)."""
        spans = self.children_spans(revision, group)
        if spans is None:
            return None
        window = None
        for i, r, k in spans:
            if window is None:
                window = (i, i + r, i + k)
            else:  # (compose: what this edit touches joins what changed before it)
                a, old_end, new_end = window
                end = max(new_end, i + r)  # the end of both, in the list before this edit
                window = (min(a, i), old_end + end - new_end, end - r + k)
        return window or (0, 0, 0)

    def allocate(self) -> int:
        nid = self.next_id
        self.next_id += 1
        return nid

    def reserve(self, largest: int) -> None:
        """Later ids come after ``largest``."""
        self.next_id = max(self.next_id, largest + 1)

    def __deepcopy__(self, memo) -> Tracker:
        return self  # copies of nodes are detached from their trackers by Node.copy


# journal entries of a group's children (Tracker.journal)
INSERT, REMOVE, LIST = "+child", "-child", "children"
MISSING = object()  # the old value of a field that was not set


def _journals(node: Node):
    """The open journals of ``node``'s scenes."""
    trackers = node.__dict__.get("_trackers")
    if not trackers:
        return ()
    return [t.journal for t in trackers if t.journal is not None]


def replay(entries: list[tuple]) -> list[tuple]:
    """Undo the edits that journal ``entries`` describe, last first, and return the entries of this
    replay, which :func:`replay` undoes in turn (redo). Values are put back as they were, unchecked (they
    passed their checks when they were set), and every change is counted by the scenes' trackers as an
    edit is, so their caches patch rather than rebuild."""
    out: list[tuple] = []
    for entry in reversed(entries):
        node, what = entry[0], entry[1]
        if what == INSERT or what == REMOVE:
            index, child = entry[2], entry[3]
            kids = node.children
            if what == INSERT:
                assert kids[index] is child, "the journal does not match the tree"
                list.__delitem__(kids, index)
                out.append((node, REMOVE, index, child))
                node._children_changed((index, 1, 0))
            else:
                list.insert(kids, index, child)
                adopt(child, node._trackers, renumber=False)
                out.append((node, INSERT, index, child))
                node._children_changed((index, 0, 1))
        elif what == LIST:
            kids = node.children
            out.append((node, LIST, tuple(kids)))
            list.__setitem__(kids, slice(None), entry[2])
            for c in entry[2]:
                adopt(c, node._trackers, renumber=False)
            node._changed("children")
        else:
            old = entry[2]
            out.append((node, what, node.__dict__.get(what, MISSING)))
            if old is MISSING:
                object.__delattr__(node, what)
            else:
                object.__setattr__(node, what, old)
            node._changed(what)
    return out


def _as_vec3(args: tuple) -> tuple:
    if len(args) == 1:
        a = args[0]
        return tuple(a) if hasattr(a, "__len__") else (a, a, a)
    return args


class Node(f.Validated):
    """Common part of every node: identity, transform, visibility and how it folds into its parent."""

    kind: ClassVar[str] = "node"
    FIELDS: ClassVar[dict] = {
        "id": f.int_range(1, 2**31 - 1),
        "name": f.text,
        "position": f.vec3,
        "rotation": f.quaternion,
        "scale": f.scale,
        "visible": f.boolean,
        "op": f.one_of(*OPS),
        "k": f.non_negative,
        "modifiers": mods.modifier_list,
    }

    def __init__(self, *, id: int | None = None, name: str | None = None, position=(0.0, 0.0, 0.0),
                 rotation=transform.IDENTITY, scale: float | tuple = 1.0, visible: bool = True,
                 op: str = "union", k: float = 0.0, modifiers=(), **values: Any):
        if not values.keys() <= self.FIELDS.keys():
            unknown = [n for n in values if n not in self.FIELDS]
            raise TypeError(f"{type(self).__name__}() got an unknown keyword {unknown[0]!r} (known: "
                            f"{', '.join(sorted(n for n in self.FIELDS))})")
        object.__setattr__(self, "name", "")  # so that errors raised below can already label the node
        object.__setattr__(self, "_trackers", weakref.WeakSet())
        object.__setattr__(self, "_auto_id", id is None)  # a scene numbers it when it joins one
        self._init_fields({"id": new_id() if id is None else id})
        self._init_fields(dict(name=self.default_name() if name is None else name, position=position,
                               rotation=rotation, scale=scale, visible=visible, op=op, k=k,
                               modifiers=modifiers, **values))
        if not self.FIELDS.keys() <= self.__dict__.keys():
            missing = [n for n in self.FIELDS if n not in self.__dict__]
            raise SceneError(f"{self._label()}: missing {', '.join(missing)}")

    def default_name(self) -> str:
        return f"{type(self).__name__} {self.id}"

    def _label(self) -> str:
        return f"node '{self.name}' (id {self.id})" if "id" in self.__dict__ else f"{self.kind}"

    # -- change tracking ------------------------------------------------------------------------------
    def __setattr__(self, name: str, value: Any) -> None:
        if name != "children":  # (a group journals its list of children itself)
            for journal in _journals(self):
                journal.append((self, name, self.__dict__.get(name, MISSING)))
        super().__setattr__(name, value)

    def _changed(self, name: str) -> None:
        trackers = self._trackers
        if trackers:  # most nodes under construction or outside any scene: skip the WeakSet's iterator
            for tracker in trackers:
                tracker.record(self, name)

    def _children_changed(self, span: tuple[int, int, int] | None) -> None:
        """Count an edit of the node's children (a group's) that took ``span[1]`` out at index ``span[0]``
        and put ``span[2]`` in there (None: another kind of edit), as ``Tracker.record`` notes it."""
        for tracker in self._trackers:
            tracker.record(self, "children", span)

    def _renumber(self, nid: int) -> None:
        """Give the node id ``nid`` (its default name follows), counted as an edit."""
        self._set_id(nid)
        self._changed("id")

    def _set_id(self, nid: int) -> None:
        """Give the node id ``nid`` (its default name follows), not counted."""
        default = self.name == self.default_name()
        object.__setattr__(self, "id", nid)
        if default:
            object.__setattr__(self, "name", self.default_name())

    # -- tree walking ---------------------------------------------------------------------------------
    def walk(self) -> Iterator[Node]:
        """This node and all below it, depth first, in fold order."""
        yield self

    # -- value-style builders -------------------------------------------------------------------------
    def copy(self, **changes: Any) -> Node:
        """A deep copy with fresh ids (its name too, where it was the default), with ``changes`` applied."""
        dup = _copy.deepcopy(self)
        for node in dup.walk():
            object.__setattr__(node, "_trackers", weakref.WeakSet())
            object.__setattr__(node, "_auto_id", True)
            node._renumber(new_id())
        dup._set_fields(changes)
        return dup

    def translated(self, *offset) -> Node:
        """Moved by ``offset`` (world units): ``translated(1, 0, 0)`` or ``translated((1, 0, 0))``."""
        d = _argument("translated", "offset", f.vec3, _as_vec3(offset))
        return self.copy(position=tuple(p + o for p, o in zip(self.position, d)))

    def rotated(self, degrees: float, axis=(0.0, 0.0, 1.0)) -> Node:
        """Turned by ``degrees`` about ``axis`` through the world origin."""
        degrees = _argument("rotated", "degrees", f.number, degrees)
        axis = _argument("rotated", "axis", f.vec3, axis)
        q = transform.axis_angle(axis, degrees)
        return self.copy(rotation=transform.multiply(q, self.rotation), position=transform.rotate(q, self.position))

    def scaled(self, *factor) -> Node:
        """Scaled about the world origin: ``scaled(2)`` uniformly, ``scaled(2, 1, 0.5)`` (or a tuple) along
        the world x, y and z axes. A rotated node cannot hold a non-uniform scale along world axes (it would
        shear): scale a group holding it, ``group(node).scaled(2, 1, 1)``."""
        if len(factor) == 1:
            factor = factor[0]
        s = _argument("scaled", "factor", f.scale, factor)
        if isinstance(s, float):
            mine = self.scale * s if isinstance(self.scale, float) else tuple(c * s for c in self.scale)
            return self.copy(scale=mine, position=tuple(p * s for p in self.position))
        if self.rotation != transform.IDENTITY:
            raise ValueError(f"scaled(): {self._label()} is rotated, so a scale along the world axes would "
                             "shear it; scale a group that holds it instead")
        mine = tuple(c * d for c, d in zip(transform.scale_vector(self.scale).tolist(), s))
        return self.copy(scale=mine, position=tuple(p * d for p, d in zip(self.position, s)))

    def named(self, name: str) -> Node:
        return self.copy(name=name)

    def smooth(self, k: float) -> Node:
        """The same node with blend radius ``k``, used when it is combined: ``a | b.smooth(0.3)``."""
        return self.copy(k=k)

    def hidden(self) -> Node:
        return self.copy(visible=False)

    # -- modifiers (copper.scene.modifiers): each returns a copy with one more, applied after the others --
    # A builder acts on the shape as it stands: where the node is moved, turned or scaled (and the modifier
    # would see that), the copy is wrapped in a group first, so the modifier acts in the frame the builder
    # was called in (``sphere(0.3).translated(1, 0, 0).repeated_polar(6)`` rings the origin).
    def modified(self, *modifiers: mods.Modifier) -> Node:
        """The shape with ``modifiers`` applied after what it already has (in the frame it stands in)."""
        try:
            added = mods.modifier_list(modifiers)
        except ValueError as e:
            raise SceneError(f"{self._label()}: modifiers {e}", field="modifiers") from None
        placed = self.position != (0.0, 0.0, 0.0) or self.rotation != transform.IDENTITY
        if (placed and any(m.DOMAIN for m in added)) or (self.scale != 1.0 and added):
            inner = self.copy(op="union", k=0.0)
            return Group(children=[inner], op=self.op, k=self.k, modifiers=added)
        try:
            value = mods.modifier_list(self.modifiers + added)
        except ValueError as e:
            raise SceneError(f"{self._label()}: modifiers {e}", field="modifiers") from None
        return self.copy(modifiers=value)

    def _add(self, cls: type[mods.Modifier], *args: Any, **values: Any) -> Node:
        try:
            m = cls(*args, **values)
        except SceneError as e:
            raise SceneError(f"{self._label()}: modifiers[{len(self.modifiers)}] {e}", field="modifiers") from None
        return self.modified(m)

    def rounded(self, radius: float) -> Node:
        """The surface moved out by ``radius`` (local units), rounding its edges: d - radius."""
        return self._add(mods.Round, radius)

    def shell(self, thickness: float) -> Node:
        """Hollowed to a wall ``thickness`` thick on each side of the surface (local units): |d| - thickness."""
        return self._add(mods.Shell, thickness)

    def elongated(self, *extent) -> Node:
        """Cut at its centre planes and pulled apart by 2 ``extent`` (x, y, z or one number; local units)."""
        return self._add(mods.Elongate, _as_vec3(extent))

    def mirrored(self, *axes, k: float = 0.0) -> Node:
        """Symmetric across its own planes ``axes`` (copper.X, Y, Z or "x", "xz" ...): the positive half
        reflected; ``k`` > 0 blends across the plane (local units)."""
        return self._add(mods.Mirror, axes if len(axes) != 1 else axes[0], k)

    def repeated(self, count=(1, 1, 1), spacing=(0.0, 0.0, 0.0)) -> Node:
        """A grid of ``count`` (x, y, z) copies ``spacing`` apart (local units), centred on the node."""
        return self._add(mods.Repeat, count, spacing)

    def repeated_polar(self, count: int, axis=(0.0, 1.0, 0.0)) -> Node:
        """``count`` copies turned evenly about its own ``axis`` (copper.X, Y, Z)."""
        return self._add(mods.Polar, count, axis)

    def twisted(self, turns: float, axis=(0.0, 1.0, 0.0)) -> Node:
        """Twisted about its own ``axis`` by ``turns`` whole turns per unit of length (local units)."""
        return self._add(mods.Twist, turns, axis)

    def bent(self, curvature: float, axis=(0.0, 0.0, 1.0), along=(1.0, 0.0, 0.0)) -> Node:
        """Bent about its own ``axis``: the cross plane turns by ``curvature`` radians per unit of length
        along ``along`` (local units)."""
        return self._add(mods.Bend, curvature, axis, along)

    def union(self, *others: Node, k: float = 0.0) -> Group:
        return _combine(self, others, "union", k)

    def subtract(self, *others: Node, k: float = 0.0) -> Group:
        return _combine(self, others, "subtract", k)

    def intersect(self, *others: Node, k: float = 0.0) -> Group:
        return _combine(self, others, "intersect", k)

    def __or__(self, other: Node) -> Group:
        return _combine(self, (other,), "union", None)

    def __sub__(self, other: Node) -> Group:
        return _combine(self, (other,), "subtract", None)

    def __and__(self, other: Node) -> Group:
        return _combine(self, (other,), "intersect", None)


def _argument(method: str, name: str, check, value):
    """``value`` through the field checker ``check``; its ValueError names the method and the argument."""
    try:
        return check(value)
    except ValueError as e:
        raise ValueError(f"{method}(): {name} {e}") from None


def _combine(first: Node, others: tuple, op: str, k: float | None) -> Group:
    """``first`` folded with ``others``; an operator-made group on the left is extended, not nested."""
    for o in others:
        if not isinstance(o, Node):
            raise TypeError(f"cannot combine a node with {type(o).__name__}")
    if isinstance(first, Group) and first._implicit and first.has_identity_transform() and not first.modifiers:
        result = first.copy()
    else:
        if first.k > 0:  # the fold starts from the first shape: its k blends with nothing
            warnings.warn(f"{first._label()}: its blend radius k={first.k:g} is dropped, since it comes first in "
                          f"the {op}; put .smooth(k) on the shape after the operator (a | b.smooth(k)), or pass "
                          f"k to {op}()", stacklevel=3)
        result = Group(children=[first.copy(op="union")])
    for o in others:
        result.children.append(o.copy(op=op) if k is None else o.copy(op=op, k=k))
    object.__setattr__(result, "_implicit", True)
    return result


class Primitive(Node):
    """A shape with a material: ``color`` (sRGB, each in [0, 1]), ``roughness`` (0 polished .. 1 matte),
    ``metalness`` (0 dielectric .. 1 metal) and ``emission`` (light it gives off, times its colour; 0 none).
    Smooth joins blend all four as they blend the distance. ``SIZES`` are its size fields, in the order the
    original's files use."""

    SIZES: ClassVar[tuple[str, ...]] = ()
    DEFAULT_COLOR: ClassVar[tuple[float, float, float]] = (0.8, 0.5, 0.3)
    MATERIAL: ClassVar[tuple[str, ...]] = ("roughness", "metalness", "emission")
    FIELDS: ClassVar[dict] = {**Node.FIELDS, "color": f.color, "roughness": f.unit_interval,
                              "metalness": f.unit_interval, "emission": f.non_negative}

    def __init__(self, *sizes: Any, color=None, roughness: float = 0.5, metalness: float = 0.0,
                 emission: float = 0.0, **values: Any):
        if len(sizes) > len(self.SIZES):
            raise TypeError(f"{type(self).__name__} takes at most {len(self.SIZES)} sizes, got {len(sizes)}")
        values.update(zip(self.SIZES, sizes))
        for name in self.SIZES:
            values.setdefault(name, self.DEFAULTS[name])
        super().__init__(color=self.DEFAULT_COLOR if color is None else color, roughness=roughness,
                         metalness=metalness, emission=emission, **values)

    DEFAULTS: ClassVar[dict[str, Any]] = {}

    def sizes(self) -> dict[str, Any]:
        return {n: getattr(self, n) for n in self.SIZES}

    def painted(self, *rgb) -> Primitive:
        """The same shape in colour ``rgb`` (each in [0, 1])."""
        return self.copy(color=_as_vec3(rgb))  # type: ignore[return-value]


# Sizes are in the node's own frame, before its scale. The first four mean what the original's do.
class Sphere(Primitive):
    """Centred on its position."""

    kind = "sphere"
    SIZES = ("radius",)
    DEFAULTS = {"radius": 1.0}
    DEFAULT_COLOR = (0.85, 0.3, 0.25)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive}


class Box(Primitive):
    """Centred on its position; ``size`` holds the half-extents (x, y, z)."""

    kind = "box"
    SIZES = ("size",)
    DEFAULTS = {"size": (1.0, 1.0, 1.0)}
    DEFAULT_COLOR = (0.3, 0.55, 0.85)
    FIELDS = {**Primitive.FIELDS, "size": f.positive_vec3}


class Cylinder(Primitive):
    """Axis along y through its position, ``radius``, reaching ``height`` above and below."""

    kind = "cylinder"
    SIZES = ("radius", "height")
    DEFAULTS = {"radius": 0.5, "height": 1.0}
    DEFAULT_COLOR = (0.35, 0.75, 0.4)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive, "height": f.positive}


class Cone(Primitive):
    """Apex at its position, axis pointing down (-y); the base disc of ``radius`` lies ``height`` below.

    The original stores (h, a, b) with base radius h * a / b; its files are converted on load.
    """

    kind = "cone"
    SIZES = ("height", "radius")
    DEFAULTS = {"height": 1.0, "radius": 0.5}
    DEFAULT_COLOR = (0.9, 0.75, 0.3)
    FIELDS = {**Primitive.FIELDS, "height": f.positive, "radius": f.positive}


class Torus(Primitive):
    """Ring in the xz plane: ``major`` radius of the ring, ``minor`` radius of the tube."""

    kind = "torus"
    SIZES = ("major", "minor")
    DEFAULTS = {"major": 1.0, "minor": 0.25}
    DEFAULT_COLOR = (0.7, 0.4, 0.8)
    FIELDS = {**Primitive.FIELDS, "major": f.positive, "minor": f.positive}


class Capsule(Primitive):
    """The points within ``radius`` of the segment from -``height`` to +``height`` on y."""

    kind = "capsule"
    SIZES = ("radius", "height")
    DEFAULTS = {"radius": 0.5, "height": 0.5}
    DEFAULT_COLOR = (0.3, 0.75, 0.75)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive, "height": f.positive}


class Ellipsoid(Primitive):
    """Centred on its position with semi-axes ``radii`` (x, y, z)."""

    kind = "ellipsoid"
    SIZES = ("radii",)
    DEFAULTS = {"radii": (1.0, 0.6, 0.8)}
    DEFAULT_COLOR = (0.9, 0.55, 0.6)
    FIELDS = {**Primitive.FIELDS, "radii": f.positive_vec3}


class RoundBox(Primitive):
    """A box of half-extents ``size`` whose edges are rounded with ``radius`` (inside the box)."""

    kind = "roundbox"
    SIZES = ("size", "radius")
    DEFAULTS = {"size": (1.0, 1.0, 1.0), "radius": 0.2}
    DEFAULT_COLOR = (0.55, 0.6, 0.7)
    FIELDS = {**Primitive.FIELDS, "size": f.positive_vec3, "radius": f.non_negative}

    def _after_set(self, name: str) -> None:
        if name in ("size", "radius") and "size" in self.__dict__ and "radius" in self.__dict__:
            if self.radius > min(self.size):
                raise SceneError(f"{self._label()}: radius must be <= the smallest half-extent "
                                 f"{min(self.size):g}, got {self.radius:g}", field="radius")


class Plane(Primitive):
    """A half-space: the solid lies below the plane y = 0 of its own frame, so its position is a point of
    the plane and its rotation turns the plane's outward normal (+y). It has no sizes and no end: in a
    subtraction or an intersection the other shape bounds what it cuts; in a union it draws to the horizon
    (README: how the view, the floor and export treat it)."""

    kind = "plane"
    SIZES = ()
    DEFAULTS = {}
    DEFAULT_COLOR = (0.55, 0.6, 0.5)
    FIELDS = Primitive.FIELDS


class CappedCone(Primitive):
    """A frustum on the y axis: ``height`` above and below its position (half its height, as the cylinder's),
    the disc of ``bottom`` radius at -``height`` and of ``top`` radius at +``height`` (world units). One
    radius may be 0 (a cone), not both."""

    kind = "cappedcone"
    SIZES = ("height", "bottom", "top")
    DEFAULTS = {"height": 0.6, "bottom": 0.7, "top": 0.3}
    DEFAULT_COLOR = (0.85, 0.6, 0.25)
    FIELDS = {**Primitive.FIELDS, "height": f.positive, "bottom": f.non_negative, "top": f.non_negative}

    def _after_set(self, name: str) -> None:
        if name in ("bottom", "top") and "bottom" in self.__dict__ and "top" in self.__dict__:
            if self.bottom == 0 and self.top == 0:
                raise SceneError(f"{self._label()}: {name} must be > 0 where the other radius is 0 (a capped "
                                 f"cone with both radii 0 draws nothing)", field=name)


class HexPrism(Primitive):
    """A hexagonal prism on the y axis (a nut's blank): ``radius`` from the axis to the middle of each side
    (corners on x), reaching ``height`` above and below its position (world units)."""

    kind = "hexprism"
    SIZES = ("radius", "height")
    DEFAULTS = {"radius": 0.6, "height": 0.4}
    DEFAULT_COLOR = (0.6, 0.65, 0.7)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive, "height": f.positive}


class TriPrism(Primitive):
    """A prism of equilateral cross-section lying along z (a roof): the triangle in the xy plane has a
    corner pointing up (+y) and ``radius`` from its centre (the axis, through its position) to the middle of
    each side; it reaches ``length`` in front and behind (world units)."""

    kind = "triprism"
    SIZES = ("radius", "length")
    DEFAULTS = {"radius": 0.4, "length": 0.8}
    DEFAULT_COLOR = (0.8, 0.35, 0.45)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive, "length": f.positive}


class Octahedron(Primitive):
    """A regular octahedron centred on its position, its six corners ``radius`` away on the axes (world
    units)."""

    kind = "octahedron"
    SIZES = ("radius",)
    DEFAULTS = {"radius": 1.0}
    DEFAULT_COLOR = (0.45, 0.7, 0.9)
    FIELDS = {**Primitive.FIELDS, "radius": f.positive}


class Pyramid(Primitive):
    """A pyramid on a square base: the base of side ``base`` (edges along x and z) at -``height`` / 2 and
    the apex ``height`` above it, so its box is centred on its position (world units)."""

    kind = "pyramid"
    SIZES = ("base", "height")
    DEFAULTS = {"base": 1.2, "height": 1.0}
    DEFAULT_COLOR = (0.9, 0.8, 0.45)
    FIELDS = {**Primitive.FIELDS, "base": f.positive, "height": f.positive}


class Link(Primitive):
    """A chain link in the xy plane: a torus of ``major`` radius (to the tube's centre) and tube radius
    ``minor`` cut across the y axis and pulled apart so its straight sides reach ``length`` above and below
    its position (0: a torus about z; world units)."""

    kind = "link"
    SIZES = ("length", "major", "minor")
    DEFAULTS = {"length": 0.4, "major": 0.4, "minor": 0.12}
    DEFAULT_COLOR = (0.7, 0.7, 0.75)
    FIELDS = {**Primitive.FIELDS, "length": f.non_negative, "major": f.positive, "minor": f.positive}


class BoxFrame(Primitive):
    """The edges of a box of half-extents ``size`` (x, y, z): twelve bars of square section ``thickness``
    wide, inside the box (world units); the thickness must leave an opening, so it is below the smallest
    half-extent."""

    kind = "boxframe"
    SIZES = ("size", "thickness")
    DEFAULTS = {"size": (1.0, 0.8, 0.6), "thickness": 0.12}
    DEFAULT_COLOR = (0.4, 0.45, 0.55)
    FIELDS = {**Primitive.FIELDS, "size": f.positive_vec3, "thickness": f.positive}

    def _after_set(self, name: str) -> None:
        if name in ("size", "thickness") and "size" in self.__dict__ and "thickness" in self.__dict__:
            if self.thickness >= min(self.size):
                raise SceneError(f"{self._label()}: thickness must be < the smallest half-extent "
                                 f"{min(self.size):g} (a thicker frame is a solid box), got {self.thickness:g}",
                                 field="thickness")


class MeshShape(Primitive):
    """A triangle mesh read from ``path`` (STL, OBJ, PLY, GLB), as the signed distance grid of its box
    (``copper.scene.mesh_grid``): ``resolution`` cells along the box's longest side. Its own frame is
    centred on the mesh's box; ``digest`` is the SHA-256 of the file's bytes the grid was made from.

    ``embed``: scene files hold the grid too, so they open without the mesh file or recomputation. Not in
    ``PRIMITIVES`` (the Add menu's list): it is made from a file (``copper.mesh_shape``, File > Import mesh).
    """

    kind = "mesh"
    SIZES = ("half", "slot")  # what the instruction packs: the grid box's half extents, the atlas slot
    DEFAULTS = {"half": (1.0, 1.0, 1.0), "slot": 0.0}
    DEFAULT_COLOR = (0.75, 0.7, 0.6)
    FIELDS = {**Primitive.FIELDS, "path": f.text, "digest": f.text,
              "resolution": f.int_range(mesh_grid.MIN_RESOLUTION, mesh_grid.MAX_RESOLUTION),
              "embed": f.boolean}

    def __init__(self, path: str, digest: str, resolution: int = 64, embed: bool = False, color=None,
                 **values: Any):
        material = {"roughness": 0.5, "metalness": 0.0, "emission": 0.0, **values}
        Node.__init__(self, path=str(path), digest=digest, resolution=resolution, embed=embed,
                      color=self.DEFAULT_COLOR if color is None else color, **material)

    @property
    def grid(self) -> mesh_grid.MeshGrid:
        """The distance grid (computed on first use from the file, if no scene brought it)."""
        return mesh_grid.grid_of(self)

    @property
    def half(self) -> tuple[float, float, float]:
        return self.grid.half

    @property
    def slot(self) -> float:
        return 0.0  # the GPU layer writes each grid's place in its atlas into the instruction


PRIMITIVES: dict[str, type[Primitive]] = {
    c.kind: c for c in (Sphere, Box, Cylinder, Cone, Torus, Capsule, Ellipsoid, RoundBox, Plane, CappedCone,
                        HexPrism, TriPrism, Octahedron, Pyramid, Link, BoxFrame)
}


def adopt(node: Node, trackers, renumber: bool = True) -> None:
    """Make ``node``'s subtree report its edits to ``trackers`` (its new scenes'); with ``renumber``, nodes
    that no scene has numbered get ids from them, in fold order."""
    nodes = list(node.walk())
    largest = max((n.id for n in nodes if not n._auto_id), default=0)
    trackers = list(trackers)
    for t in trackers:
        t.reserve(largest)
    renumbered = 0
    journals = [t.journal for t in trackers if t.journal is not None]
    for n in nodes:
        n._trackers.update(trackers)
        if renumber and n._auto_id:
            for journal in journals:  # (so that an undo gives the node its id back)
                journal += [(n, "id", n.id), (n, "name", n.name)]
            for t in trackers:
                n._set_id(t.allocate())
            renumbered += 1
    for t in trackers:  # each renumbering is an edit (as _renumber counts it), counted once here
        t.revision += renumbered * len(trackers)


class NodeList(list):
    """A group's children: a list whose every change counts as an edit of the group (its scenes' revision),
    and whose new members join the group's scenes."""

    __slots__ = ("group",)

    def __init__(self, items=(), group: Group | None = None):
        super().__init__(items)
        self.group = group
        if group is not None and group._trackers:
            for c in self:
                adopt(c, group._trackers)

    def _journal(self, *entry) -> None:
        """Note a change of the list, before it is made, in its group's open journals."""
        if self.group is not None:
            for journal in _journals(self.group):
                journal.append((self.group, *entry))

    def _index(self, index: int, insert: bool = False) -> int:
        """``index`` as a position from the start, as list.insert (``insert``) or list.pop take it."""
        n = len(self)
        i = index + n if index < 0 else index
        if insert:
            return min(max(i, 0), n)
        if not 0 <= i < n:
            raise IndexError("list index out of range")
        return i

    def _joined(self, new, span: tuple[int, int, int] | None = None) -> None:
        """After an edit that put ``new`` (nodes) in the list (``span``: it took ``span[1]`` nodes out at
        index ``span[0]`` and put ``span[2]`` in there; None: another kind of edit)."""
        g = self.group
        if g is not None and g._trackers:
            for c in new:
                if isinstance(c, Node):
                    adopt(c, g._trackers)
            g._children_changed(span)

    def append(self, node) -> None:
        self._journal(INSERT, len(self), node)
        list.append(self, node)
        self._joined((node,), (len(self) - 1, 0, 1))

    def insert(self, index, node) -> None:
        i = self._index(index, insert=True)
        self._journal(INSERT, i, node)
        list.insert(self, index, node)
        self._joined((node,), (i, 0, 1))

    def extend(self, nodes) -> None:
        nodes = list(nodes)
        for j, node in enumerate(nodes):
            self._journal(INSERT, len(self) + j, node)
        list.extend(self, nodes)
        self._joined(nodes, (len(self) - len(nodes), 0, len(nodes)))

    def __iadd__(self, nodes) -> NodeList:
        self.extend(nodes)
        return self

    def __setitem__(self, index, value) -> None:
        if isinstance(index, slice):
            value = list(value)
            self._journal(LIST, tuple(self))
        else:
            i = self._index(index)
            self._journal(REMOVE, i, self[i])
            self._journal(INSERT, i, value)
        list.__setitem__(self, index, value)
        if isinstance(index, slice):
            self._joined(value)
        else:
            self._joined((value,), (i, 1, 1))

    def remove(self, node) -> None:
        i = self.index(node)  # (the first equal one, as list.remove takes)
        self._journal(REMOVE, i, self[i])
        list.__delitem__(self, i)
        self._joined((), (i, 1, 0))

    def pop(self, index=-1):
        i = self._index(index)
        self._journal(REMOVE, i, self[i])
        node = list.pop(self, i)
        self._joined((), (i, 1, 0))
        return node

    def __delitem__(self, index) -> None:
        span = None
        if isinstance(index, slice):
            self._journal(LIST, tuple(self))
        else:
            i = self._index(index)
            self._journal(REMOVE, i, self[i])
            span = (i, 1, 0)
        list.__delitem__(self, index)
        self._joined((), span)

    def _left(name):
        def method(self, *args):
            self._journal(LIST, tuple(self))
            result = getattr(list, name)(self, *args)
            self._joined(())
            return result

        method.__name__ = name
        return method

    for _name in ("clear", "sort", "reverse"):
        locals()[_name] = _left(_name)
    del _name, _left

    def __deepcopy__(self, memo) -> NodeList:
        dup = NodeList()
        memo[id(self)] = dup
        list.extend(dup, (_copy.deepcopy(c, memo) for c in self))
        dup.group = _copy.deepcopy(self.group, memo)
        return dup

    def __reduce_ex__(self, protocol):
        return (NodeList, (list(self),))


class Group(Node):
    """Ordered children folded left to right; the result folds into the parent with the group's op and k."""

    kind = "group"
    FIELDS = Node.FIELDS

    def __init__(self, children=(), **values: Any):
        super().__init__(**values)
        object.__setattr__(self, "_implicit", False)
        self.children: list[Node] = NodeList()
        for c in children:
            self.add(c)

    def painted(self, *rgb) -> Group:
        """The same group with every primitive in it, at any depth, in colour ``rgb`` (each in [0, 1])."""
        colour = _as_vec3(rgb)
        out = self.copy()
        for node in out.walk():
            if isinstance(node, Primitive):
                node.color = colour
        return out  # type: ignore[return-value]

    def add(self, node: Node, index: int | None = None) -> Node:
        """Append (or insert at ``index``) a child node and return it."""
        if not isinstance(node, Node):
            raise SceneError(f"{self._label()}: children must be nodes, got {type(node).__name__}")
        self.children.insert(len(self.children) if index is None else index, node)
        return node

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "children":
            old = self.__dict__.get("children")
            if old is not None:
                for journal in _journals(self):  # (replay puts the old ones back in the new list)
                    journal.append((self, LIST, tuple(old)))
            value = NodeList(value, self)
        super().__setattr__(name, value)

    def walk(self) -> Iterator[Node]:
        yield self
        for c in self.children:
            yield from c.walk()

    def has_identity_transform(self) -> bool:
        return self.position == (0.0, 0.0, 0.0) and self.rotation == transform.IDENTITY and self.scale == 1.0

    def __eq__(self, other: object) -> bool:
        return super().__eq__(other) and self.children == other.children  # type: ignore[attr-defined]
