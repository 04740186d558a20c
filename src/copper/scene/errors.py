"""The one error type of the model and its files."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene value or a scene file is invalid; the message names the node or file, the field and the reason."""

    def __init__(self, message: str, *, field: str | None = None):
        super().__init__(message)
        self.field = field
