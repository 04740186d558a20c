"""Modal questions and messages: unsaved changes, errors, the recovery offer; File > Export and its progress."""

from __future__ import annotations

from imgui_bundle import imgui


def _modal(name: str) -> bool:
    if not imgui.is_popup_open(name):
        imgui.open_popup(name)
    w, h = imgui.get_io().display_size
    imgui.set_next_window_pos((w / 2, h / 2), imgui.Cond_.appearing, (0.5, 0.5))
    return imgui.begin_popup_modal(name, None, imgui.WindowFlags_.always_auto_resize)[0]


EXPORTING = "Exporting mesh"


def draw(app) -> None:
    if app.export_dialog:
        _export_window(app)
    showing_progress = app.export_job is not None and not (app.errors or app.confirm or app.offer_recovery)
    # the export ended, or a question comes first: close its window (a popup not drawn stays open)
    if (not showing_progress and imgui.is_popup_open(EXPORTING)
            and imgui.begin_popup_modal(EXPORTING, None, imgui.WindowFlags_.always_auto_resize)[0]):
        imgui.close_current_popup()
        imgui.end_popup()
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
    if showing_progress:
        _export_progress(app)


def _export_window(app) -> None:
    """File > Export: the output path (typed or browsed), the resolution and the Export button."""
    from ..app import EXPORT_RESOLUTION

    w, h = app.logical_size()
    imgui.set_next_window_pos((w / 2, h / 3), imgui.Cond_.appearing, (0.5, 0.5))
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse
    opened, app.export_dialog = imgui.begin("Export mesh###export", app.export_dialog, flags)
    if opened:
        imgui.set_next_item_width(320)
        _, app.export_path = imgui.input_text("##export_path", app.export_path)
        imgui.same_line()
        if imgui.button("Browse...") and not app.exporting():
            app.browse_export()
        imgui.text_disabled(".glb, .obj, .ply or .stl")
        lo, hi = EXPORT_RESOLUTION
        imgui.set_next_item_width(120)
        _, res = imgui.input_int("Resolution", app.export_resolution, 16, 64)
        app.export_resolution = min(max(int(res), lo), hi)
        imgui.same_line()
        imgui.text_disabled(f"voxels along the longest side ({lo} to {hi})")
        imgui.begin_disabled(app.exporting())
        if imgui.button("Export", (120, 0)):
            app.start_export()
        imgui.end_disabled()
        imgui.same_line()
        if imgui.button("Close", (120, 0)):
            app.export_dialog = False
    imgui.end()


def _export_progress(app) -> None:
    """The running export: a bar with its stage and a Cancel button (modal: the scene waits meanwhile)."""
    job = app.export_job
    if _modal(EXPORTING):
        imgui.text(f"{job.path.name} at resolution {job.resolution}")
        imgui.progress_bar(job.fraction, (320, 0), f"{job.stage} {100 * job.fraction:.0f}%")
        cancelling = job.cancel.is_set()
        imgui.begin_disabled(cancelling)
        if imgui.button("Cancelling..." if cancelling else "Cancel", (120, 0)):
            app.cancel_export()
        imgui.end_disabled()
        imgui.end_popup()
