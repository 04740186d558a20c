"""Loads the WGSL sources in ``wgsl/``: ``#include "name.wgsl"`` lines (each file once) and
``#if FLAG`` / ``#else`` / ``#endif`` blocks, where the flags say what the device can do."""

from __future__ import annotations

import functools
import re
from importlib import resources

_INCLUDE = re.compile(r'^\s*#include\s+"([\w.]+)"\s*$', re.MULTILINE)


@functools.cache
def _read(name: str) -> str:
    return resources.files(__package__).joinpath("wgsl", name).read_text(encoding="utf-8")


def _conditionals(text: str, flags: frozenset[str]) -> str:
    out, keep = [], [True]
    for line in text.splitlines():
        word = line.strip().split()
        if word and word[0] == "#if":
            keep.append(keep[-1] and word[1] in flags)
        elif word and word[0] == "#else":
            keep[-1] = not keep[-1] and keep[-2]
        elif word and word[0] == "#endif":
            keep.pop()
        elif keep[-1]:
            out.append(line)
    return "\n".join(out) + "\n"


def source(name: str, flags: frozenset[str] = frozenset()) -> str:
    """The full text of shader ``name`` with its includes expanded and its conditionals resolved."""
    seen: set[str] = set()

    def expand(n: str) -> str:
        if n in seen:
            return ""
        seen.add(n)
        return _INCLUDE.sub(lambda m: expand(m.group(1)), _read(n))

    return _conditionals(expand(name), flags)


@functools.cache
def _module(device, name: str, flags: frozenset[str]):
    return device.create_shader_module(label=name, code=source(name, flags))


def module(device, name: str):
    from .device import shader_flags

    return _module(device, name, shader_flags(device))
