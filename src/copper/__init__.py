"""Copper: model 3D shapes with signed distance functions, sphere-traced on the GPU.

Build shapes with factories and operators that read like the math::

    import copper
    from copper import sphere, box, cylinder, X, Z

    body = sphere(1.2) & box(1)                     # intersection
    hole = cylinder(0.5, 2)
    part = body - hole - hole.rotated(90, X) - hole.rotated(90, Z)
    blob = part | sphere(0.6).translated(1, 1, 0).smooth(0.3)   # smooth union, blend radius 0.3
    grille = box((0.1, 1, 0.1)).rounded(0.02).repeated(count=(20, 1, 1), spacing=(0.3, 0, 0))   # modifiers

    copper.save(copper.Scene.of(blob), "part.copper.json")
    image = copper.render(blob, size=(640, 480))    # (480, 640, 4) uint8
    d = copper.distance(blob, [[0, 0, 0], [2, 0, 0]])

Sizes follow the original Copper: a box takes half-extents, a cylinder its radius and half height, a cone
its height and base radius with the apex at its position. Angles are in degrees.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .scene import (
    Box,
    BoxFrame,
    Camera,
    CappedCone,
    Capsule,
    Circle,
    Cone,
    Cylinder,
    Ellipsoid,
    Extrude,
    Group,
    HexPrism,
    Light,
    Link,
    MeshShape,
    Node,
    Octahedron,
    Plane,
    Polygon,
    Primitive,
    Profile,
    Pyramid,
    Rectangle,
    RenderSettings,
    Revolve,
    RoundBox,
    Scene,
    SceneError,
    Sphere,
    Torus,
    TriPrism,
    load,
    save,
)
from .scene import mesh_grid as _mesh_grid
from .scene.modifiers import Bend, Elongate, Mirror, Modifier, Polar, Repeat, Round, Shell, Twist

if TYPE_CHECKING:
    import trimesh

    from .gpu.renderer import Frame

from .version import __version__  # noqa: F401

X = (1.0, 0.0, 0.0)
Y = (0.0, 1.0, 0.0)
Z = (0.0, 0.0, 1.0)


def _v3(v) -> tuple:
    return tuple(v) if hasattr(v, "__len__") else (v, v, v)


# -- factories -------------------------------------------------------------------------------------------
def sphere(radius: float = 1.0, **kw) -> Sphere:
    """A sphere of ``radius`` (world units) centred on its position."""
    return Sphere(radius, **kw)


def box(size=1.0, **kw) -> Box:
    """A box of half-extents ``size`` (a number or (x, y, z))."""
    return Box(_v3(size), **kw)


def rounded_box(size=1.0, radius: float = 0.1, **kw) -> RoundBox:
    """A box of half-extents ``size`` (world units) with its edges rounded by ``radius``."""
    return RoundBox(_v3(size), radius, **kw)


def cylinder(radius: float = 0.5, height: float = 1.0, **kw) -> Cylinder:
    """A cylinder on the y axis reaching ``height`` above and below its centre."""
    return Cylinder(radius, height, **kw)


def cone(height: float = 1.0, radius: float = 0.5, **kw) -> Cone:
    """A cone with its apex at the position and its base disc ``height`` below."""
    return Cone(height, radius, **kw)


def torus(major: float = 1.0, minor: float = 0.25, **kw) -> Torus:
    """A torus around the y axis: ``major`` radius to the tube's centre, ``minor`` the tube's (world units)."""
    return Torus(major, minor, **kw)


def capsule(radius: float = 0.5, height: float = 0.5, **kw) -> Capsule:
    """A capsule on the y axis: ``radius``, and its segment reaching ``height`` above and below (world units)."""
    return Capsule(radius, height, **kw)


def ellipsoid(radii=(1.0, 0.6, 0.8), **kw) -> Ellipsoid:
    """An ellipsoid of semi-axes ``radii`` (x, y, z; world units)."""
    return Ellipsoid(_v3(radii), **kw)


def plane(normal=(0.0, 1.0, 0.0), offset: float = 0.0, **kw) -> Plane:
    """The half-space below the plane through ``offset * normal`` (world units) facing ``normal`` (any
    length): the points p with dot(p, n) <= offset, n the unit normal. Unbounded: subtract or intersect it
    to cut a shape; in a union it reaches to the horizon (README)."""
    from .scene import fields, transform

    n = np.asarray(_argument_vec("plane", "normal", normal), float)
    length = float(np.linalg.norm(n))
    if not length > 0:
        raise ValueError(f"plane(): normal must not be zero, got {tuple(normal)}")
    n /= length
    offset = float(fields.number(offset))
    axis = np.cross((0.0, 1.0, 0.0), n)
    angle = float(np.degrees(np.arctan2(np.linalg.norm(axis), n[1])))
    if np.linalg.norm(axis) < 1e-12:
        axis = np.array([1.0, 0.0, 0.0])  # +y as it is, or turned over
    kw.setdefault("rotation", transform.axis_angle(tuple(axis), angle))
    kw.setdefault("position", tuple(float(c) for c in n * offset))
    return Plane(**kw)


def _argument_vec(method: str, name: str, value):
    from .scene import fields

    try:
        return fields.vec3(value)
    except ValueError as e:
        raise ValueError(f"{method}(): {name} {e}") from None


def capped_cone(height: float = 0.6, bottom: float = 0.7, top: float = 0.3, **kw) -> CappedCone:
    """A frustum on the y axis reaching ``height`` above and below its centre, radius ``bottom`` at the
    bottom and ``top`` at the top (world units; one of them may be 0)."""
    return CappedCone(height, bottom, top, **kw)


def hex_prism(radius: float = 0.6, height: float = 0.4, **kw) -> HexPrism:
    """A hexagonal prism on the y axis: ``radius`` from the axis to each side's middle, reaching ``height``
    above and below its centre (world units)."""
    return HexPrism(radius, height, **kw)


def tri_prism(radius: float = 0.4, length: float = 0.8, **kw) -> TriPrism:
    """An equilateral triangular prism along z, a corner up: ``radius`` from the axis to each side's middle,
    reaching ``length`` in front and behind its centre (world units)."""
    return TriPrism(radius, length, **kw)


def octahedron(radius: float = 1.0, **kw) -> Octahedron:
    """A regular octahedron with its corners ``radius`` (world units) from its centre on the axes."""
    return Octahedron(radius, **kw)


def pyramid(base: float = 1.2, height: float = 1.0, **kw) -> Pyramid:
    """A square pyramid: base side ``base``, apex ``height`` above the base (world units), its box centred
    on its position."""
    return Pyramid(base, height, **kw)


def link(length: float = 0.4, major: float = 0.4, minor: float = 0.12, **kw) -> Link:
    """A chain link in the xy plane: straight sides reaching ``length`` above and below, bent with radius
    ``major`` to the tube's centre, tube radius ``minor`` (world units)."""
    return Link(length, major, minor, **kw)


def box_frame(size=(1.0, 0.8, 0.6), thickness: float = 0.12, **kw) -> BoxFrame:
    """The edges of a box of half-extents ``size`` (a number or (x, y, z)), as bars ``thickness`` wide
    (world units) inside it."""
    return BoxFrame(_v3(size), thickness, **kw)


def mesh_shape(path, resolution: int = 64, *, embed: bool = False, progress=None, cancel=None,
               **kw) -> MeshShape:
    """The triangle mesh in file ``path`` (STL, OBJ, PLY, GLB) as a shape: its signed distance grid with
    ``resolution`` cells along its box's longest side, placed where the file puts it (unless ``position``
    is given). ``embed``: scene files keep the grid. ``progress(fraction, stage)`` may return False to
    stop, as may ``cancel.is_set()``; a bad file raises SceneError naming it and what is wrong."""
    from .sdf import mesh_field

    path = Path(path).resolve()
    digest, _, centre = mesh_field.import_mesh(path, resolution, progress, cancel, _mesh_builder())
    kw.setdefault("position", tuple(float(c) for c in centre))
    kw.setdefault("name", path.stem)
    return MeshShape(str(path), digest, resolution, embed=embed, **kw)


def _mesh_builder():
    """The function computing mesh grids: the GPU layer's choice (``copper.gpu.mesh_build.choose``: by the
    adapter and COPPER_MESH_GRID), the numpy one where wgpu is missing."""
    try:
        from .gpu import mesh_build
    except ImportError:
        from .sdf.mesh_field import build_grid

        return build_grid
    return mesh_build.choose()


def _node_grid(node):
    from .sdf import mesh_field

    return mesh_field.node_grid(node, _mesh_builder())


_mesh_grid.BUILD = _node_grid  # a node loaded without its grid computes it through this


# -- 2D profiles and their solids ------------------------------------------------------------------------
def circle(radius: float = 0.5, center=(0.0, 0.0)) -> Circle:
    """A 2D profile: the disc of ``radius`` around ``center`` (world units)."""
    return Circle(radius, center)


def rectangle(width: float = 1.0, height: float = 1.0, radius: float = 0.0, center=(0.0, 0.0)) -> Rectangle:
    """A 2D profile: ``width`` by ``height`` (full sizes, world units) around ``center``, corners rounded
    by ``radius``."""
    return Rectangle(width, height, radius, center)


def polygon(points) -> Polygon:
    """A 2D profile: the inside of the closed path through ``points`` ((x, y), at least three, no edges
    crossing). Profiles combine with ``a | b`` (union) and ``a - b`` (subtraction)."""
    return Polygon(points)


def extrude(profile: Profile, height: float = 0.5, **kw) -> Extrude:
    """The 2D ``profile`` (in the xy plane) extruded along z, ``height`` thick and centred on z = 0."""
    return Extrude(profile, height, **kw)


def revolve(profile: Profile, offset: float = 0.0, **kw) -> Revolve:
    """The 2D ``profile`` turned about the y axis: its x is the distance from the axis less ``offset``,
    its y the height."""
    return Revolve(profile, offset, **kw)


def group(*children: Node, **kw) -> Group:
    """A group of ``children``, folded left to right by each child's operation and blend radius."""
    return Group(children=children, **kw)


def _first(name: str, shapes: tuple) -> Node:
    if not shapes:
        raise TypeError(f"{name}() needs at least one shape")
    if not isinstance(shapes[0], Node):
        raise TypeError(f"{name}(): expected copper nodes, got {type(shapes[0]).__name__}")
    return shapes[0]


def union(*shapes: Node, k: float = 0.0) -> Group:
    """All ``shapes`` joined; ``k`` > 0 (world units) blends them smoothly."""
    return _first("union", shapes).union(*shapes[1:], k=k)


def subtract(shape: Node, *cutters: Node, k: float = 0.0) -> Group:
    """``shape`` with every cutter removed; ``k`` > 0 (world units) blends the cuts smoothly."""
    return _first("subtract", (shape,)).subtract(*cutters, k=k)


def intersect(*shapes: Node, k: float = 0.0) -> Group:
    """What all ``shapes`` share; ``k`` > 0 (world units) blends the edges smoothly."""
    return _first("intersect", shapes).intersect(*shapes[1:], k=k)


# -- GPU entry points ------------------------------------------------------------------------------------
def distance(shape: Scene | Node, points) -> np.ndarray:
    """Signed distances (...) float32 of ``shape`` (world units) at world ``points`` (..., 3), on the GPU."""
    return field(shape, points)[0]


def _points(points) -> np.ndarray:
    """``points`` as a float array of shape (..., 3), or a ValueError that says so."""
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"points must be numbers of shape (..., 3), got {type(points).__name__}") from None
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"points must have shape (..., 3) (x, y, z last), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    return p


def field(shape: Scene | Node, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(distance (...), colour (..., 3), node id (...)) of ``shape`` at world ``points`` (..., 3), on the GPU."""
    from .gpu.field import shared_evaluator

    p = _points(points)
    scene = _scene_of(shape).validate()
    d, rgb, ids = shared_evaluator().evaluate(scene, p.reshape(-1, 3))
    lead = p.shape[:-1]
    return d.reshape(lead), rgb.reshape(*lead, 3), ids.reshape(lead)


def _scene_of(shape) -> Scene:
    if not isinstance(shape, (Scene, Node)):
        raise TypeError(f"expected a copper node or scene, got {type(shape).__name__}")
    return Scene.of(shape)


def frame_camera(shape: Scene | Node, size=(640, 480), camera: Camera | None = None) -> Camera:
    """Aim ``camera`` (the scene's own by default; changed in place and returned) at ``shape`` and move it
    so the shape fills a view of ``size`` (width, height) pixels; yaw, pitch and fov stay. Any scale. A
    plane in a union has no size: its bounded part is framed (a plane alone leaves the camera)."""
    from .sdf import finite_bounds

    scene = _scene_of(shape).validate()
    cam = scene.camera if camera is None else camera
    w, h = size
    return cam.fit(finite_bounds(scene), aspect=w / h)


def render(shape: Scene | Node, size=(640, 480), *, camera: Camera | None = None, selected=(),
           frame: bool = False, samples: int = 1) -> np.ndarray | Frame:
    """Render ``shape`` to an (H, W, 4) uint8 RGBA array (``size`` is (width, height) in pixels).

    ``samples``: samples a pixel, spread over it and averaged (anti-aliasing; 16 to 64 look smooth); the
    depth and ids are the pixel centre's. With ``frame=True`` the :class:`~copper.gpu.renderer.Frame` comes
    back instead, with its depth (distance along each ray, world units) and id (node id, floor 0,
    background -1) images too. Frame the camera on the shape with :func:`frame_camera`.
    """
    from .gpu.renderer import shared_renderer

    if camera is not None and not isinstance(camera, Camera):
        raise TypeError(f"render(): camera must be a copper.Camera or None, got {type(camera).__name__}")
    try:
        w, h = size
        size = (int(w), int(h))
        if (w, h) != size:
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f"render(): size must be (width, height) in whole pixels, got {size!r:.60}") from None
    scene = _scene_of(shape).validate()
    f = shared_renderer().render(scene, size, selected=frozenset(selected), camera=camera, samples=samples)
    type(f)._repr_png_ = _frame_png  # the Frame class lives in the GPU layer, which knows no PNG
    return f if frame else f.color


def mesh(shape: Scene | Node, resolution: int | None = 128, *, voxel: float | None = None, bounds=None,
         progress=None, cancel=None, max_error: float | None = None, target: int | None = None) -> trimesh.Trimesh:
    """The surface of ``shape`` as a ``trimesh.Trimesh`` (world units) with vertex colours, meshed on the GPU.

    ``resolution`` is voxels along the longest side of the bounds (or give ``voxel``, world units);
    ``bounds`` (x0, y0, z0, x1, y1, z1) default to the shape's node bounds; ``progress(fraction, stage)``
    returning False, or a set ``cancel`` event, stops it with ``copper.meshing.MeshCancelled``.
    Sharp edges and corners stay sharp (dual contouring); the mesh is welded, closed and outward.
    ``max_error`` (world units) simplifies it to the fewest triangles within that distance of the surface,
    ``target`` towards that many triangles; sharp features kept, still closed and two-manifold.
    """
    from .meshing import mesh as _mesh

    if voxel is not None:
        resolution = None
    return _mesh(shape, resolution, voxel=voxel, bounds=bounds, progress=progress, cancel=cancel,
                 max_error=max_error, target=target)


def export_mesh(shape: Scene | Node, path: str | Path, resolution: int | None = 128, *, up: str | None = None,
                **kw) -> trimesh.Trimesh:
    """Mesh ``shape`` (arguments as :func:`mesh`) and write it atomically to ``path`` (.stl, .obj, .ply, .glb,
    .3mf); returns the mesh in Copper's Y-up world units.

    ``up`` is the file's up axis, "y" or "z"; None takes the format's default (Z for STL, PLY and 3MF, Y for
    GLB and OBJ). 3MF is written in millimetres, one world unit a millimetre. ``max_error`` (world units)
    and ``target`` (triangles) simplify the mesh, as in :func:`mesh`.
    """
    from .meshing import export

    if kw.get("voxel") is not None:
        resolution = None
    return export(shape, path, resolution, up=up, **kw)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGBA image atomically as PNG."""
    import io

    from PIL import Image

    from .scene.files import write_atomic

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    path = Path(path)
    write_atomic(path, buf.getvalue())
    return path


def _png_bytes(image: np.ndarray) -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def _repr_png_(self) -> bytes:
    """A 480x320 image of the shape or scene, for notebooks (Jupyter shows it in place of the repr)."""
    return _png_bytes(render(self, (480, 320)))


def _frame_png(self) -> bytes:
    """The frame's colour image as PNG, for notebooks."""
    return _png_bytes(self.color)


Node._repr_png_ = _repr_png_  # type: ignore[attr-defined]
Scene._repr_png_ = _repr_png_  # type: ignore[attr-defined]


def demo() -> Scene:
    """The shipped demo scene."""
    from .examples import load_example

    return load_example("demo.copper.json")


__all__ = [
    "Box", "Camera", "Capsule", "Cone", "Cylinder", "Ellipsoid", "Group", "Light", "Node", "Primitive",
    "MeshShape", "RenderSettings", "RoundBox", "Scene", "SceneError", "Sphere", "Torus", "load", "save", "X", "Y", "Z",
    "sphere", "box", "rounded_box", "cylinder", "cone", "torus", "capsule", "ellipsoid", "mesh_shape", "group", "union",
    "Plane", "plane", "BoxFrame", "CappedCone", "HexPrism", "Link", "Octahedron", "Pyramid", "TriPrism",
    "capped_cone", "hex_prism", "tri_prism", "octahedron", "pyramid", "link", "box_frame",
    "subtract", "intersect", "distance", "field", "render", "frame_camera", "mesh", "export_mesh", "save_png", "demo",
]
__all__ += ["Circle", "Extrude", "Polygon", "Profile", "Rectangle", "Revolve", "circle", "rectangle", "polygon",
            "extrude", "revolve"]
# modifiers (node.rounded(r), .shell(t), .mirrored(X), .repeated(...), ... or node.modified(Round(r), ...))
__all__ += ["Bend", "Elongate", "Mirror", "Modifier", "Polar", "Repeat", "Round", "Shell", "Twist"]


# -- live modeling ---------------------------------------------------------------------------------------
def param(name: str, default, *, min: float | None = None, max: float | None = None, step: float | None = None):
    """A script parameter: under ``copper watch`` a slider in the Parameters panel, else ``default``.

    The kind follows ``default``: a float or int (``min``/``max`` bound the slider, ``step`` its drag speed),
    a bool (a checkbox) or three numbers 0..1 (a colour).
    """
    from .live.params import param as _param

    return _param(name, default, min=min, max=max, step=step)


def show(shape: Scene | Node) -> None:
    """Show ``shape`` in a Copper window without blocking: the first call opens one, later calls (from any
    Python session) replace the shape in it, keeping the camera. Under ``copper watch``: the shape shown."""
    from .live import params
    from .live.show import send

    if not isinstance(shape, (Scene, Node)):
        raise TypeError(f"copper.show(): expected a copper shape or Scene, got {type(shape).__name__}")
    if params.CONTEXT is not None:
        params.CONTEXT.shown = shape
        return
    send(Scene.of(shape).validate())


__all__ += ["param", "show"]
