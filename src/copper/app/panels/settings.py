"""Scene settings: floor, shadows, light, step limit, background, field of view."""

from __future__ import annotations

from imgui_bundle import imgui

from ...scene import SceneError


def _set(app, obj, name: str, value, label: str) -> None:
    app.begin_edit(label)
    try:
        setattr(obj, name, tuple(value) if isinstance(value, list) else value)
    except SceneError as e:
        app.report(str(e))
    app.request_draw(render=True)


def draw(app) -> None:
    _, h = app.logical_size()
    imgui.set_next_window_pos((10, h * 0.55), imgui.Cond_.first_use_ever)
    imgui.set_next_window_size((260, 0), imgui.Cond_.first_use_ever)
    opened, app.show["settings"] = imgui.begin("Scene settings", app.show["settings"])
    if opened:
        s, r, light = app.scene, app.scene.render, app.scene.light
        ch, v = imgui.checkbox("Floor", s.floor)
        if ch:
            app.edit("floor", lambda: setattr(s, "floor", v))
        ch, v = imgui.checkbox("Shadows", r.shadows)
        if ch:
            app.edit("shadows", lambda: setattr(r, "shadows", v))
        ch, v = imgui.drag_float("Softness", r.softness, 0.005, 0.001, 10.0)
        if ch:
            _set(app, r, "softness", max(v, 0.001), "softness")
        ch, v = imgui.drag_int("Step limit", r.max_steps, 1.0, 1, 10000)
        if ch:
            _set(app, r, "max_steps", int(v), "step limit")
        ch, v = imgui.drag_float3("Light position", list(light.position), 0.05)
        if ch:
            _set(app, light, "position", v, "light position")
        ch, v = imgui.color_edit3("Light colour", list(light.color))
        if ch:
            _set(app, light, "color", [min(max(c, 0.0), 1.0) for c in v], "light colour")
        ch, v = imgui.color_edit3("Sky top", list(r.background_top))
        if ch:
            _set(app, r, "background_top", [min(max(c, 0.0), 1.0) for c in v], "background")
        ch, v = imgui.color_edit3("Sky bottom", list(r.background_bottom))
        if ch:
            _set(app, r, "background_bottom", [min(max(c, 0.0), 1.0) for c in v], "background")
        ch, v = imgui.drag_float("Field of view", s.camera.fov, 0.2, 5.0, 150.0)
        if ch:
            try:
                s.camera.fov = v
            except SceneError as e:
                app.report(str(e))
            app.request_draw(render=True)
    imgui.end()
