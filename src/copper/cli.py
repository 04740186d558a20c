"""The command line: ``copper render``, ``copper info``, and ``copper`` alone for the main job.

Every failure the user can cause (a bad argument, a bad file, no GPU) ends in one line on stderr and
exit code 2; nothing else leaves a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from .scene import Group, Node, Scene, SceneError

EXIT_USAGE = 2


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


def _load_scene(args) -> Scene:
    from . import demo, load

    if getattr(args, "demo", False):
        if args.scene:
            raise CliError("give either a SCENE file or --demo, not both")
        return demo()
    if not args.scene:
        raise CliError("no scene given: pass a .copper.json or .copper file, or --demo")
    return load(args.scene)


def _ensure_png_path(path: str) -> Path:
    out = Path(path)
    if out.suffix.lower() != ".png":
        raise CliError(f"{out}: the output must be a .png file")
    if not out.parent.exists() and str(out.parent):
        raise CliError(f"{out}: folder {out.parent} does not exist")
    return out


def cmd_render(args) -> int:
    from . import render, save_png

    out = _ensure_png_path(args.output)
    scene = _load_scene(args)
    if args.camera:
        yaw, pitch, dist = args.camera
        try:
            scene.camera.yaw, scene.camera.pitch, scene.camera.distance = yaw, pitch, dist
        except SceneError as e:
            raise CliError(f"--camera: {e}") from None
    if args.no_shadows:
        scene.render.shadows = False
    if args.no_floor:
        scene.floor = False
    t0 = time.perf_counter()
    image = render(scene, size=args.size)
    elapsed = time.perf_counter() - t0
    save_png(image, out)
    print(f"wrote {out.resolve()} ({args.size[0]}x{args.size[1]}, {elapsed:.2f} s)")
    return 0


def _tree_lines(node: Node, depth: int, lines: list[str]) -> None:
    op = "" if depth == 0 else f" {node.op}" + (f" k={node.k:g}" if node.k else "")
    hidden = "" if node.visible else " (hidden)"
    if isinstance(node, Group):
        lines.append(f"{'  ' * depth}{node.name} [group, id {node.id}]{op}{hidden}")
        for c in node.children:
            _tree_lines(c, depth + 1, lines)
        return
    sizes = ", ".join(f"{k}={_fmt(v)}" for k, v in node.sizes().items())  # type: ignore[attr-defined]
    pos = _fmt(node.position)
    lines.append(f"{'  ' * depth}{node.name} [{node.kind}, id {node.id}]{op} {sizes} at {pos}{hidden}")


def _fmt(v) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:g}" for x in v) + ")"
    return f"{v:g}"


def cmd_info(args) -> int:
    scene = _load_scene(args)
    lines: list[str] = []
    _tree_lines(scene.root, 0, lines)
    count = sum(1 for _ in scene.nodes())
    lines.append(f"{count} nodes; floor {'on' if scene.floor else 'off'}, shadows "
                 f"{'on' if scene.render.shadows else 'off'}, light at {_fmt(scene.light.position)}")
    print("\n".join(lines))
    return 0


def cmd_main(args) -> int:
    """``copper [FILE]``: the modeler where a display is present, else the demo rendered to demo.png."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        try:
            from .app import run_app  # noqa: F401  (the window, where it exists)
        except ImportError:
            pass
        else:
            return run_app(args.scene)
    args.output = "demo.png"
    args.size = (1280, 720)
    args.camera = None
    args.no_shadows = args.no_floor = False
    args.demo = args.scene is None
    return cmd_render(args)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="copper", description="Model 3D shapes with signed distance functions. "
                "'copper [FILE]' opens the modeler (without a display: renders the demo to demo.png).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    r = sub.add_parser("render", help="render a scene to a PNG file")
    r.add_argument("scene", nargs="?", help="the scene file (.copper.json or .copper)")
    r.add_argument("-o", "--output", required=True, help="the PNG to write")
    r.add_argument("--demo", action="store_true", help="render the shipped demo scene")
    r.add_argument("--size", type=_size, default=(1280, 720), help="WIDTHxHEIGHT in pixels (1280x720)")
    r.add_argument("--camera", type=_camera, help="YAW,PITCH,DISTANCE of the orbit camera (degrees, world units)")
    r.add_argument("--no-shadows", action="store_true", help="turn soft shadows off")
    r.add_argument("--no-floor", action="store_true", help="turn the floor off")
    r.set_defaults(func=cmd_render)

    i = sub.add_parser("info", help="print a scene's node tree")
    i.add_argument("scene", nargs="?", help="the scene file")
    i.add_argument("--demo", action="store_true", help="the shipped demo scene")
    i.set_defaults(func=cmd_info)
    return p


def main(argv: list[str] | None = None) -> int:
    from .gpu.device import GPUUnavailable

    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    try:
        if argv and (argv[0] in commands or argv[0].startswith("-")):
            args = parser.parse_args(argv)
            if not hasattr(args, "func"):
                raise CliError(f"copper: no command given (one of {', '.join(commands)})")
            return args.func(args)
        # "copper [FILE]": the main job
        if len(argv) > 1:
            raise CliError(f"copper: expected at most one scene file or a command ({', '.join(commands)}), "
                           f"got {' '.join(argv)}")
        return cmd_main(argparse.Namespace(scene=argv[0] if argv else None))
    except CliError as e:
        print(f"copper: {e}" if not str(e).startswith("copper") else str(e), file=sys.stderr)
    except (SceneError, GPUUnavailable, ValueError) as e:
        print(f"copper: {e}", file=sys.stderr)
    except KeyboardInterrupt:
        print("copper: interrupted", file=sys.stderr)
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
