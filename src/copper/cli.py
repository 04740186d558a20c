"""The command line: ``copper render``, ``copper export``, ``copper info``, ``copper bench``, and ``copper``
alone for the main job.

Every failure the user can cause (a bad argument, a bad file, no GPU) ends in one line on stderr and
exit code 2; Ctrl-C stops with exit code 130 and writes nothing; nothing leaves a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

from .scene import Group, Node, Scene, SceneError

GUI_HINT = "the modeler needs the GUI extra: pip install 'copper-sdf[gui]'"
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it


class CliError(Exception):
    """A problem to report in one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise CliError(f"{self.prog}: {message}")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"width and height must be 1 to 8192 pixels, got {text!r}")
    return w, h


def _camera(text: str) -> tuple[float, float, float]:
    try:
        yaw, pitch, dist = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected YAW,PITCH,DISTANCE (degrees, degrees, world units), "
                                         f"got {text!r}") from None
    return yaw, pitch, dist


def _point(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (world units), got {text!r:.60}") from None
    return x, y, z


def _samples(text: str) -> int:
    from .gpu.renderer import MAX_SAMPLES

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of samples, got {text!r:.40}") from None
    if not 1 <= n <= MAX_SAMPLES:
        raise argparse.ArgumentTypeError(f"must be in [1, {MAX_SAMPLES}], got {n}")
    return n


def _int_list(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected whole numbers separated by commas such as 20,200, "
                                         f"got {text!r}") from None
    if any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"every number must be at least 1, got {text!r}")
    return values


def _name_list(choices: tuple[str, ...]):
    def parse(text: str) -> tuple[str, ...]:
        names = tuple(v.strip() for v in text.split(",") if v.strip())
        bad = [v for v in names if v not in choices]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"unknown {', '.join(bad) or repr(text)}; choose from "
                                             f"{', '.join(choices)}")
        return names
    return parse


def _on_off_list(text: str) -> tuple[bool, ...]:
    words = [v.strip().lower() for v in text.split(",")]
    if not words or any(w not in ("on", "off") for w in words):
        raise argparse.ArgumentTypeError(f"expected on, off or on,off, got {text!r}")
    return tuple(dict.fromkeys(w == "on" for w in words))


def _load_scene(args) -> Scene:
    from . import demo, load

    if getattr(args, "demo", False):
        if args.scene:
            raise CliError("give either a SCENE file or --demo, not both")
        return demo()
    if not args.scene:
        raise CliError("no scene given: pass a .copper.json or .copper file, a .py script, or --demo")
    if str(args.scene).endswith(".py"):
        return _script_scene(Path(args.scene))
    return load(args.scene)


def _script_scene(script: Path) -> Scene:
    """The scene a Python script makes (its ``scene`` or ``shape``, or what it passes to copper.show), run
    as ``copper watch`` runs it, with its parameters at their defaults."""
    from .live.runner import run_script
    from .scene.files import from_dict

    if not script.is_file():
        raise CliError(f"{script}: no such file")
    result = run_script(script, {})
    if not result["ok"]:
        where = f"{result['file']}, line {result['line']}" if result.get("line") else result["file"]
        raise CliError(f"{where}: {result['message']}")
    return from_dict(result["scene"], str(script), base=script.resolve().parent)


def _ensure_png_path(path: str) -> Path:
    out = Path(path)
    if out.suffix.lower() != ".png":
        raise CliError(f"{out}: the output must be a .png file")
    return _ensure_writable(out)


def _ensure_writable(out: Path) -> Path:
    """``out`` if a file can be written there (tried, not guessed from the mode bits), else a CliError."""
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise CliError(f"{out}: folder {folder} does not exist")
    if out.is_dir():
        raise CliError(f"{out}: is a folder; give a file name")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".probe", dir=folder)
    except OSError as e:
        raise CliError(f"{out}: cannot write in {folder}: {e.strerror or e}") from None
    os.close(fd)
    os.unlink(probe)
    return out


def _interruptible(fn, *args, tick=None, **kw):
    """``fn(*args, **kw)`` in a worker thread, so that Ctrl-C stops the command at once even while the GPU
    works (a signal that arrives inside the driver's wait is otherwise lost); ``tick(seconds)`` is called
    about ten times a second while it runs."""
    result: dict = {}

    def work():
        try:
            result["value"] = fn(*args, **kw)
        except BaseException as e:  # handed to the main thread
            result["error"] = e

    worker = threading.Thread(target=work, daemon=True, name="copper-work")
    worker.start()
    t0 = time.perf_counter()
    try:
        while worker.is_alive():
            worker.join(0.1)
            if tick is not None and worker.is_alive():
                tick(time.perf_counter() - t0)
    except KeyboardInterrupt:
        print("copper: interrupted", file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(EXIT_INTERRUPTED)  # the worker is inside the GPU driver: leave without finalising it
    if "error" in result:
        raise result["error"]
    return result["value"]


def cmd_render(args) -> int:
    import copper

    from . import save_png

    out = _ensure_png_path(args.output)
    scene = _load_scene(args)
    if args.camera:
        yaw, pitch, dist = args.camera
        try:
            scene.camera.yaw, scene.camera.pitch, scene.camera.distance = yaw, pitch, dist
        except SceneError as e:
            raise CliError(f"--camera: {e}") from None
    if args.frame:
        copper.frame_camera(scene, args.size)
    if args.target:
        try:
            scene.camera.target = args.target
        except SceneError as e:
            raise CliError(f"--target: {e}") from None
    if args.no_shadows:
        scene.render.shadows = False
    if args.no_floor:
        scene.floor = False
    t0 = time.perf_counter()
    w, h = args.size
    what = "the demo" if getattr(args, "demo", False) else args.scene
    tty = sys.stderr.isatty()
    if not tty:
        print(f"rendering {what} at {w}x{h} to {out}", file=sys.stderr, flush=True)

    def tick(seconds: float) -> None:  # the GPU renders a frame in one go: the time it has taken so far
        if tty and seconds >= 1.0:
            sys.stderr.write(f"\rrendering {w}x{h}: {seconds:.0f} s")
            sys.stderr.flush()

    try:
        image = _interruptible(copper.render, scene, size=args.size, samples=args.samples, tick=tick)
    finally:
        if tty and time.perf_counter() - t0 >= 1.0:
            sys.stderr.write("\r" + " " * 40 + "\r")
            sys.stderr.flush()
    elapsed = time.perf_counter() - t0
    save_png(image, out)
    spp = f", {args.samples} samples a pixel" if args.samples > 1 else ""
    print(f"wrote {out.resolve()} ({args.size[0]}x{args.size[1]}{spp}, {elapsed:.2f} s)")
    return 0


def cmd_bench(args) -> int:
    from .bench import report, runner
    from .bench.runner import Config, header

    if args.plot:
        _ensure_png_path(args.plot)
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise CliError("--plot needs matplotlib (pip install matplotlib)") from None
    if args.json:
        _ensure_writable(Path(args.json))
    if args.frames < 1:
        raise CliError(f"--frames must be at least 1, got {args.frames}")
    config = Config(scenes=args.scenes, ns=args.n, modes=args.modes, floors=args.floor, shadows=args.shadows,
                    frames=args.frames, size=args.size, seed_max_n=args.seed_max_n,
                    timing=None if args.timing == "auto" else args.timing, edits=not args.no_edits)
    try:
        head = header(config)
    except ValueError as e:
        raise CliError(f"--timing: {e}") from None
    info: dict = {}
    rows: list[dict] = []
    it = runner.run(config, info=info)
    first = next(it, None)  # builds the modes, so the header can name their pipeline times
    print("\n".join(report.header_lines(head, info)))
    print(report.table_header(), flush=True)
    for row in ([first] if first else []):
        rows.append(row)
        print(report.table_row(row), flush=True)
    for row in it:
        rows.append(row)
        print(report.table_row(row), flush=True)
    if not args.no_edits and "copper" in config.modes:
        print("move/add/del ms: copper mode, from the edit of the scene through update and render to the "
              "finished frame; partial: the share of those frames drawn partially (only what the edit changed)")
        print("drag ms/max: the middle object moved every frame, selected, the camera still (median, slowest "
              "frame); out ms/max: the same for a sphere dragged up out of the scene's box")
        print("still/orbit ms: copper mode, update and render to the finished frame with the camera still, and "
              "turning every frame (interleaved)")
    print("evals/px: copper and brute modes, primitives evaluated per pixel in one frame (march, normal, "
          "shadow and colour), from a counting build of the shader")
    lines = report.ratios(rows, slower="original") + report.ratios(rows)
    if lines:
        print("\n".join(lines))
    if args.json:
        print(f"wrote {report.write_json(args.json, head, rows, info).resolve()}")
    if args.plot:
        from .bench.plot import plot

        print(f"wrote {plot(rows, args.plot, head['device']).resolve()}")
    return 0


def _bounds(text: str) -> tuple[float, ...]:
    try:
        b = tuple(float(v) for v in text.split(","))
    except ValueError:
        b = ()
    if len(b) != 6:
        raise argparse.ArgumentTypeError(f"expected six numbers X0,Y0,Z0,X1,Y1,Z1 (world units), got {text!r}")
    return b


def _resolution(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of voxels, got {text!r}") from None
    return n


def _triangles(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 4:
        raise argparse.ArgumentTypeError(f"expected a whole number of triangles, at least 4, got {text!r}")
    return n


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive size in world units, got {text!r}")
    return v


def cmd_export(args) -> int:
    from .meshing import MeshCancelled, TerminalBar, check_path, mesh, shape_name, write

    out, _ = check_path(args.output)
    _ensure_writable(out)
    if args.resolution is not None and args.voxel is not None:
        raise CliError("give either --resolution or --voxel, not both")
    scene = _load_scene(args)
    bar = TerminalBar(sys.stderr)
    t0 = time.perf_counter()
    try:
        m = _interruptible(mesh, scene, args.resolution if args.voxel is None else None, voxel=args.voxel,
                           bounds=args.bounds, progress=bar, max_error=args.max_error, target=args.target)
    except MeshCancelled as e:
        raise CliError(str(e)) from None
    finally:
        bar.close()
    write(m, out, shape_name(scene), args.up)
    elapsed = time.perf_counter() - t0
    print(f"wrote {out.resolve()} ({len(m.vertices)} vertices, {len(m.faces)} triangles, {elapsed:.2f} s)")
    return 0


def printable(text: str) -> str:
    """``text`` with control characters (escape sequences, newlines) and lone surrogates written as escapes,
    so a name in a file can neither drive the terminal nor break a line nor fail to encode."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def _tree_lines(node: Node, depth: int, lines: list[str]) -> None:
    op = "" if depth == 0 else f" {node.op}" + (f" k={node.k:g}" if node.k else "")
    hidden = "" if node.visible else " (hidden)"
    if node.modifiers:  # (in the order they apply: the first to the shape first)
        hidden += "; " + ", then ".join(m.describe() for m in node.modifiers)
    name = printable(node.name)
    if isinstance(node, Group):
        lines.append(f"{'  ' * depth}{name} [group, id {node.id}]{op}{hidden}")
        for c in node.children:
            _tree_lines(c, depth + 1, lines)
        return
    # (a slot is the GPU layer's, in a mesh and a profile solid; a profile is data beside the sizes)
    sizes = ",".join(f" {k}={_fmt(v)}" for k, v in node.sizes().items() if k != "slot")  # type: ignore[attr-defined]
    if "profile" in node.FIELDS:
        sizes += f", profile {printable(node.profile.describe())}"  # type: ignore[attr-defined]
    pos = _fmt(node.position)
    lines.append(f"{'  ' * depth}{name} [{node.kind}, id {node.id}]{op}{sizes} at {pos}{hidden}")


def _fmt(v) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:g}" for x in v) + ")"
    return f"{v:g}"


def cmd_info(args) -> int:
    scene = _load_scene(args)
    lines: list[str] = []
    _tree_lines(scene.root, 0, lines)
    count = sum(1 for _ in scene.nodes())
    light = "placed from the bounds" if scene.light.position is None else f"at {_fmt(scene.light.position)}"
    lines.append(f"{count} nodes; floor {'on' if scene.floor else 'off'}, shadows "
                 f"{'on' if scene.render.shadows else 'off'}, light {light}")
    print("\n".join(lines))
    return 0


def cmd_main(args) -> int:
    """``copper [FILE]``: the modeler where a display is present, else FILE (or the demo) rendered to a PNG in
    the current folder named after it, never over an existing file."""
    what = f"{args.scene}" if args.scene else "the demo"
    out = _fresh_png(Path(Path(args.scene).name.split(".")[0] or "scene") if args.scene else Path("demo"))
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        missing = _missing_gui()
        if missing:
            print(f"copper: {GUI_HINT} ({', '.join(missing)} not installed); rendering {what} to {out} instead",
                  file=sys.stderr)
        else:
            from .app import run_app

            if _display_works():
                return run_app(args.scene)
            shown = os.environ.get("WAYLAND_DISPLAY") or os.environ.get("DISPLAY")
            print(f"copper: cannot open the display {shown!r} (no X or Wayland server answers), so no window; "
                  f"rendering {what} to {out} instead", file=sys.stderr)
    else:
        print(f"copper: no display (DISPLAY is not set), so no window; rendering {what} to {out} instead "
              "(copper render SCENE -o out.png renders with options)", file=sys.stderr)
    args.output = str(out)
    args.size = (1280, 720)
    args.camera = args.target = None
    args.frame, args.samples = False, 1
    args.no_shadows = args.no_floor = False
    args.demo = args.scene is None
    return cmd_render(args)


def cmd_watch(args) -> int:
    """``copper watch SCRIPT``: the modeler on the shape the script builds, run again on every save."""
    script = Path(args.script)
    if not script.is_file():
        raise CliError(f"{script}: no such script" if not script.exists() else f"{script}: is not a file")
    if not (args.timeout > 0):
        raise CliError(f"--timeout must be more than 0 seconds, got {args.timeout:g}")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or not _display_works():
        raise CliError("watch needs a window, and no display answers (DISPLAY is not set or its X server is "
                       "gone); 'copper render' renders a scene without one")
    from .live.window import run_watch

    return run_watch(script, timeout=args.timeout)


def _missing_gui() -> list[str]:
    """The modeler's packages (the ``gui`` extra) that are not installed."""
    import importlib.util

    missing = []
    for name in ("imgui_bundle", "glfw", "rendercanvas"):
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):  # a module set to None in sys.modules, a broken install
            found = False
        if not found:
            missing.append(name)
    return missing


def _fresh_png(stem: Path) -> Path:
    """``stem.png``, or ``stem-2.png``, ``stem-3.png``, ... where that exists: the main command never
    overwrites a file."""
    out = stem.with_name(stem.name + ".png")
    n = 2
    while out.exists() or out.is_symlink():
        out = stem.with_name(f"{stem.name}-{n}.png")
        n += 1
    return out


def _display_works() -> bool:
    """Whether GLFW can reach the display (rendercanvas fails inside with a ZeroDivisionError when not)."""
    try:
        import glfw
    except Exception:  # no GLFW library: let the app report it
        return True
    reporting, glfw.ERROR_REPORTING = glfw.ERROR_REPORTING, "ignore"
    try:
        ok = bool(glfw.init())
        if ok:
            ok = glfw.get_primary_monitor() is not None
        glfw.terminate()
        return ok
    except Exception:
        return False
    finally:
        glfw.ERROR_REPORTING = reporting


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="copper", usage="copper [FILE]\n       copper [--version] [--help] COMMAND ...",
                description="Model 3D shapes with signed distance functions. 'copper [FILE]' opens FILE (a "
                ".copper.json or .copper scene; none: the demo) in the modeler; without a display it renders "
                "it to FILE's name .png in the current folder (demo.png), never over an existing file.")
    from .version import __version__

    p.add_argument("--version", action="version", version=f"copper {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    r = sub.add_parser("render", help="render a scene to a PNG file")
    r.add_argument("scene", nargs="?", help="the scene file (.copper.json or .copper) or a Python script")
    r.add_argument("-o", "--output", required=True, help="the PNG to write")
    r.add_argument("--demo", action="store_true", help="render the shipped demo scene")
    r.add_argument("--size", type=_size, default=(1280, 720), help="WIDTHxHEIGHT in pixels (1280x720)")
    r.add_argument("--camera", type=_camera, help="YAW,PITCH,DISTANCE of the orbit camera (degrees, world units)")
    r.add_argument("--target", type=_point, help="X,Y,Z: the point the camera looks at (world units)")
    r.add_argument("--frame", action="store_true", help="aim the camera at the shape and move it to fill "
                   "the view (keeps yaw, pitch and fov; before --target)")
    r.add_argument("--samples", type=_samples, default=1,
                   help="samples a pixel, accumulated for anti-aliasing (1; 16 to 64 look smooth)")
    r.add_argument("--no-shadows", action="store_true", help="turn soft shadows off")
    r.add_argument("--no-floor", action="store_true", help="turn the floor off")
    r.set_defaults(func=cmd_render)

    from .bench.modes import MODES
    from .bench.runner import DEFAULT_N
    from .bench.scenes import SCENES

    b = sub.add_parser("bench", help="time Copper's renderer against brute force and the original's method")
    b.add_argument("--scenes", type=_name_list(tuple(SCENES)), default=tuple(SCENES),
                   help=f"scene kinds, comma separated ({','.join(SCENES)})")
    b.add_argument("--n", type=_int_list, default=DEFAULT_N,
                   help=f"primitive counts, comma separated ({','.join(map(str, DEFAULT_N))})")
    b.add_argument("--modes", type=_name_list(MODES), default=MODES, help=f"renderers to time ({','.join(MODES)})")
    b.add_argument("--floor", type=_on_off_list, default=(False, True), help="floor settings (off,on)")
    b.add_argument("--shadows", type=_on_off_list, default=(True,), help="shadow settings (on)")
    b.add_argument("--frames", type=int, default=50, help="frames timed per row (50)")
    b.add_argument("--size", type=_size, default=(1920, 1080), help="WIDTHxHEIGHT in pixels (1920x1080)")
    b.add_argument("--seed-max-n", type=int, default=1000, help="largest N for the seed modes (1000)")
    b.add_argument("--timing", choices=("auto", "timestamp", "wall"), default="auto",
                   help="GPU timestamp queries or wall time (auto: timestamps where the adapter has them)")
    b.add_argument("--no-edits", action="store_true", help="skip copper's edit- and orbit-latency measurements")
    b.add_argument("--json", help="write the rows to this JSON file")
    b.add_argument("--plot", help="write frame time against N to this PNG (needs matplotlib)")
    b.set_defaults(func=cmd_bench)

    e = sub.add_parser("export", help="export a scene's surface as a mesh (STL, OBJ, PLY, GLB, 3MF)")
    e.add_argument("scene", nargs="?", help="the scene file (.copper.json or .copper) or a Python script")
    e.add_argument("-o", "--output", required=True, help="the mesh to write: .stl, .obj, .ply, .glb or .3mf")
    e.add_argument("--demo", action="store_true", help="export the shipped demo scene")
    e.add_argument("--resolution", type=_resolution, help="voxels along the longest side of the bounds (128)")
    e.add_argument("--voxel", type=_positive, help="voxel size in world units (instead of --resolution)")
    e.add_argument("--bounds", type=_bounds, help="X0,Y0,Z0,X1,Y1,Z1: the box to mesh (world units; "
                   "default the scene's bounds); the shape is closed where the box cuts it")
    e.add_argument("--up", choices=("y", "z"), help="the file's up axis (default: z for STL, PLY and 3MF, as "
                   "slicers and CAD tools read them; y for GLB and OBJ, as glTF and Blender's OBJ importer do)")
    e.add_argument("--max-error", type=_positive, help="simplify to the fewest triangles within this distance "
                   "of the surface (world units), sharp edges kept")
    e.add_argument("--target", type=_triangles, help="simplify towards this many triangles (with --max-error: "
                   "no fewer)")
    e.set_defaults(func=cmd_export)

    w = sub.add_parser("watch", help="open the modeler on the shape a Python script builds, again on every save")
    w.add_argument("script", help="the script: it defines `scene` or `shape`, or calls copper.show(shape)")
    w.add_argument("--timeout", type=float, default=10.0, help="seconds a run may take before it is stopped (10)")
    w.set_defaults(func=cmd_watch)

    i = sub.add_parser("info", help="print a scene's node tree")
    i.add_argument("scene", nargs="?", help="the scene file or a Python script")
    i.add_argument("--demo", action="store_true", help="the shipped demo scene")
    i.set_defaults(func=cmd_info)
    return p


def _join_negative_values(argv: list[str], parser: argparse.ArgumentParser) -> list[str]:
    """``--camera -30,20,8`` as ``--camera=-30,20,8``: argparse takes a value starting with '-' for an option,
    so each option that takes a value is joined with the next word when that word is no option itself."""
    takes_value, options = set(), set()
    for p in [parser, *parser._subparsers._group_actions[0].choices.values()]:  # type: ignore[union-attr]
        for action in p._actions:
            options.update(action.option_strings)
            if action.option_strings and action.nargs is None:
                takes_value.update(action.option_strings)
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if (a in takes_value and i + 1 < len(argv) and argv[i + 1].startswith("-")
                and argv[i + 1] not in options and argv[i + 1] != "--"):
            out.append(f"{a}={argv[i + 1]}" if a.startswith("--") else f"{a}{argv[i + 1]}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    from .gpu.device import GPUUnavailable

    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    argv = sys.argv[1:] if argv is None else argv
    for stream in (sys.stdout, sys.stderr):  # names the terminal cannot show come out as escapes
        if hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, OSError):
                pass
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    try:
        if argv and (argv[0] in commands or argv[0].startswith("-")):
            args = parser.parse_args(_join_negative_values(argv, parser))
            if not hasattr(args, "func"):
                raise CliError(f"copper: no command given (one of {', '.join(commands)})")
            return args.func(args)
        # "copper [FILE]": the main job
        if len(argv) > 1:
            raise CliError(f"copper: expected at most one scene file or a command ({', '.join(commands)}), "
                           f"got {' '.join(argv)}")
        return cmd_main(argparse.Namespace(scene=argv[0] if argv else None))
    except CliError as e:
        print(printable(f"copper: {e}" if not str(e).startswith("copper") else str(e)), file=sys.stderr)
    except (SceneError, GPUUnavailable, ValueError, TypeError) as e:
        print(printable(f"copper: {e}"), file=sys.stderr)
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        print(printable(f"copper: {where}{e.strerror or e}"), file=sys.stderr)
    except KeyboardInterrupt:
        print("copper: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # a bug: one line all the same, naming what went wrong
        print(printable(f"copper: internal error ({type(e).__name__}: {e}); please report it"), file=sys.stderr)
        return 1
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
