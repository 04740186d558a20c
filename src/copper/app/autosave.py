"""The recovery file: the unsaved scene written every minute, offered back at the next start."""

from __future__ import annotations

import os
import time
from pathlib import Path

from ..scene import Scene, SceneError, load, save

INTERVAL_S = 60.0


def default_path() -> Path:
    base = os.environ.get("COPPER_RECOVERY_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "copper")
    return Path(base) / "recovery.copper.json"


class Autosave:
    """Writes ``path`` at most every ``interval`` seconds while the scene has unsaved changes."""

    def __init__(self, path: Path | None = None, interval: float = INTERVAL_S):
        self.path = Path(path) if path else default_path()
        self.interval = interval
        self.last = time.monotonic()
        self.error: str | None = None

    def exists(self) -> bool:
        return self.path.is_file()

    def tick(self, scene: Scene, unsaved: bool, now: float | None = None) -> bool:
        """Write the recovery file if it is due; True when written."""
        now = time.monotonic() if now is None else now
        if not unsaved or now - self.last < self.interval:
            return False
        self.last = now
        return self.write(scene)

    def write(self, scene: Scene) -> bool:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            save(scene, self.path)
        except (SceneError, OSError) as e:
            self.error = str(e)
            return False
        self.error = None
        return True

    def load(self) -> Scene:
        return load(self.path)

    def discard(self) -> None:
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        except OSError as e:
            self.error = str(e)
