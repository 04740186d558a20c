"""Loads the WGSL sources in ``wgsl/``, with a small template step so that Python declares each fact once.

- ``#include "name.wgsl"`` expands a file once; ``#include "name.wgsl" NAME=value ...`` expands it once per
  set of arguments, which its own template lines read (one interpreter, two variants).
- ``{{ name }}`` is replaced by a generated declaration: the instruction codes and the primitives' switch
  (``copper.gpu.program``), structs and bindings (``copper.gpu.layout``), or an include argument.
- ``$$ if NAME`` / ``$$ else`` / ``$$ endif`` lines keep or drop the lines between them.
"""

from __future__ import annotations

import functools
import re
from importlib import resources

from . import layout, mesh_atlas, modifier_records, profile_buffer, program

_INCLUDE = re.compile(r'^[ \t]*#include\s+"([\w.]+)"((?:[ \t]+\w+=\w+)*)[ \t]*$', re.MULTILINE)
_VALUE = re.compile(r"\{\{\s*(\w+)\s*\}\}")
_STATEMENT = re.compile(r"\s*\$\$\s*(if|else|endif)\b\s*(\w*)\s*$")


# Where shaders are looked up, in order: this package's own, then folders that other layers add (the
# benchmark's reproduction of the original keeps its shaders beside its code).
_FOLDERS = [resources.files(__package__).joinpath("wgsl")]


def add_folder(package: str, folder: str = "wgsl") -> None:
    """Let :func:`source` and ``#include`` find shaders in ``package``'s ``folder`` too."""
    path = resources.files(package).joinpath(folder)
    if path not in _FOLDERS:
        _FOLDERS.append(path)
        _read.cache_clear()


@functools.cache
def _read(name: str) -> str:
    for folder in _FOLDERS:
        path = folder.joinpath(name)
        if path.is_file():
            return path.read_text(encoding="utf-8")
    raise FileNotFoundError(f"no shader {name!r} in {', '.join(map(str, _FOLDERS))}")


def definitions() -> dict[str, str]:
    """Every generated declaration the templates may name, by name."""
    return {**program.wgsl_definitions(), **mesh_atlas.wgsl_definitions(), **profile_buffer.wgsl_definitions(),
            **modifier_records.wgsl_definitions(),
            **{n: s.wgsl() for n, s in layout.STRUCTS.items()},
            **{n: b.wgsl() for n, b in layout.BINDINGS.items()},
            "straight": "false"}  # (render.wgsl's parts of a sample in one loop; copper.gpu.specialise unrolls)


def render(text: str, values: dict[str, str]) -> str:
    """``text`` with its ``$$`` lines applied and its ``{{ name }}`` values filled in from ``values``."""
    out, stack = [], []  # the condition of each open $$ if
    for line in text.splitlines(keepends=True):
        m = _STATEMENT.match(line)
        if m is None:
            if all(stack):
                out.append(_VALUE.sub(lambda v: _value(values, v.group(1)), line))
        elif m.group(1) == "if":
            stack.append(_value(values, m.group(2)) not in ("false", "0", ""))
        elif m.group(1) == "else":
            stack[-1] = not stack[-1]
        else:
            stack.pop()
    if stack:
        raise ValueError("a $$ if without its $$ endif")
    return "".join(out)


def _value(values: dict[str, str], name: str) -> str:
    if name not in values:
        raise KeyError(f"the shader names {{{{ {name} }}}}, which is not declared")
    return values[name]


def source(name: str, values: dict[str, str] | None = None, swap: dict[str, str] | None = None) -> str:
    """The full text of shader ``name`` with its includes expanded and its templates filled in; ``values``
    adds template values, ``swap`` includes one file in place of another (``copper.gpu.specialise`` puts
    its unrolled scene where the renderer includes the interpreter)."""
    seen: set[tuple[str, str]] = set()
    values = {**definitions(), **(values or {})}
    swap = swap or {}

    def expand(n: str, args: str = "") -> str:
        n = swap.get(n, n)
        if (n, args) in seen:
            return ""
        seen.add((n, args))
        text = render(_read(n), {**values, **dict(a.split("=") for a in args.split())})
        return _INCLUDE.sub(lambda m: expand(m.group(1), m.group(2)), text)

    return expand(name)


def module(device, name: str):
    """The compiled shader ``name`` (compiled again only when its generated text changes)."""
    return _module(device, name, source(name))


@functools.cache
def _module(device, name: str, code: str):
    return device.create_shader_module(label=name, code=code)
