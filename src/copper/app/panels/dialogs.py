"""Modal questions and messages: unsaved changes, errors, the recovery offer."""

from __future__ import annotations

from imgui_bundle import imgui


def _modal(name: str) -> bool:
    if not imgui.is_popup_open(name):
        imgui.open_popup(name)
    w, h = imgui.get_io().display_size
    imgui.set_next_window_pos((w / 2, h / 2), imgui.Cond_.appearing, (0.5, 0.5))
    return imgui.begin_popup_modal(name, None, imgui.WindowFlags_.always_auto_resize)[0]


def draw(app) -> None:
    if app.errors:
        if _modal("Error"):
            for e in app.errors[-3:]:
                imgui.text_colored((1.0, 0.45, 0.4, 1.0), e)
            if imgui.button("OK", (120, 0)):
                app.errors.clear()
                imgui.close_current_popup()
            imgui.end_popup()
        return
    if app.confirm:
        question, action = app.confirm
        if _modal("Unsaved changes"):
            imgui.text(f"The scene has unsaved changes. {question}")
            if imgui.button("Save", (100, 0)):
                app.confirm = None
                imgui.close_current_popup()
                if app.save_file():
                    action()
            imgui.same_line()
            if imgui.button("Discard", (100, 0)):
                app.confirm = None
                imgui.close_current_popup()
                action()
            imgui.same_line()
            if imgui.button("Cancel", (100, 0)):
                app.confirm = None
                imgui.close_current_popup()
            imgui.end_popup()
        return
    if app.offer_recovery:
        if _modal("Restore unsaved work?"):
            imgui.text(f"A recovery file from an earlier session exists:\n{app.autosave.path}")
            if imgui.button("Restore", (120, 0)):
                imgui.close_current_popup()
                app.restore_recovery()
            imgui.same_line()
            if imgui.button("Discard", (120, 0)):
                app.offer_recovery = False
                app.autosave.discard()
                imgui.close_current_popup()
            imgui.end_popup()
