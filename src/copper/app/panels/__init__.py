"""The ImGui panels of the modeler; each module draws one and edits the scene through the app."""

from __future__ import annotations

from . import dialogs, inspector, menu, outliner, settings, stats


def draw_all(app) -> None:
    menu.draw(app)
    if app.show["outliner"]:
        outliner.draw(app)
    if app.show["inspector"]:
        inspector.draw(app)
    if app.show["settings"]:
        settings.draw(app)
    if app.show["stats"]:
        stats.draw(app)
    dialogs.draw(app)
