"""Loads the WGSL sources in ``wgsl/``, resolving ``#include "name.wgsl"`` lines (each file once)."""

from __future__ import annotations

import functools
import re
from importlib import resources

_INCLUDE = re.compile(r'^\s*#include\s+"([\w.]+)"\s*$', re.MULTILINE)


@functools.cache
def _read(name: str) -> str:
    return resources.files(__package__).joinpath("wgsl", name).read_text(encoding="utf-8")


def source(name: str) -> str:
    """The full text of shader ``name`` with its includes expanded."""
    seen: set[str] = set()

    def expand(n: str) -> str:
        if n in seen:
            return ""
        seen.add(n)
        return _INCLUDE.sub(lambda m: expand(m.group(1)), _read(n))

    return expand(name)


@functools.cache
def module(device, name: str):
    return device.create_shader_module(label=name, code=source(name))
