"""Scenes that ship with Copper."""

from __future__ import annotations

from importlib import resources

from ..scene import Scene
from ..scene.files import parse_json, parse_original


def path(name: str):
    return resources.files(__package__).joinpath(name)


def names() -> list[str]:
    return sorted(p.name for p in resources.files(__package__).iterdir() if p.name.endswith((".copper", ".json")))


def load_example(name: str) -> Scene:
    text = path(name).read_text(encoding="utf-8")
    return parse_original(text, name) if name.endswith(".copper") else parse_json(text, name)
