"""The interactive modeler: ``run_app(path)`` opens the window; :class:`App` runs on any rendercanvas canvas."""

from __future__ import annotations


def run_app(path: str | None = None) -> int:
    """Open the modeler on ``path`` (or the demo scene); returns the exit code when the window closes."""
    from .app import run_app as _run

    return _run(path)


def __getattr__(name: str):
    if name == "App":
        from .app import App

        return App
    raise AttributeError(name)
