"""The command line, called as a user would: files in, PNGs and one-line errors out."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from copper.cli import main
from copper.examples import path as example_path


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_render_demo_writes_a_png(tmp_path, capsys):
    out = tmp_path / "demo.png"
    code, stdout, err = _run(capsys, "render", "--demo", "-o", str(out), "--size", "64x40")
    assert code == 0, err
    assert str(out) in stdout
    img = np.asarray(Image.open(out))
    assert img.shape == (40, 64, 4)
    assert len(np.unique(img.reshape(-1, 4), axis=0)) > 50  # shaded, not a flat fill


def test_render_an_original_copper_file_with_options(tmp_path, capsys):
    out = tmp_path / "o.png"
    src = str(example_path("original.copper"))
    code, _, err = _run(capsys, "render", src, "-o", str(out), "--size", "48x32", "--camera", "0,10,12",
                        "--no-shadows", "--no-floor")
    assert code == 0, err
    img = np.asarray(Image.open(out))
    assert img.shape == (32, 48, 4)


def test_info_prints_the_tree(capsys):
    code, out, _ = _run(capsys, "info", str(example_path("original.copper")))
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("Scene [group")
    assert "Box 1 [box, id 1] union size=(1, 1, 1) at (0, 0, 0)" in out
    assert "subtract k=0.6" in out
    assert lines[-1].startswith("5 nodes")


@pytest.mark.parametrize("argv, message", [
    (["render", "--demo", "-o", "x.png", "--size", "10"], "expected WIDTHxHEIGHT"),
    (["render", "--demo", "-o", "x.png", "--camera", "1,2"], "YAW,PITCH,DISTANCE"),
    (["render", "--demo", "-o", "x.png", "--camera", "0,120,5"], "pitch must be in"),
    (["render", "--demo", "-o", "x.jpg"], "must be a .png"),
    (["render", "-o", "x.png"], "no scene given"),
    (["render", "missing.copper.json", "-o", "x.png"], "no such file"),
    (["render", "--demo"], "required: -o/--output"),
    (["info"], "no scene given"),
    (["render", "--demo", "--size", "0x10", "-o", "x.png"], "1 to 8192 pixels"),
    (["a.copper", "b.copper"], "expected at most one"),
])
def test_bad_arguments_give_one_line_and_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not list(tmp_path.glob("*.png"))


def test_bad_scene_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.copper"
    bad.write_text("# Copper Scene File v1.0\nobjects 2\nsphere 0 0 0 1 1 0 0 union 1\n")
    code, _, err = _run(capsys, "render", str(bad), "-o", str(tmp_path / "x.png"))
    assert code == 2 and "says 2 objects but holds 1" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_main_command_without_display_renders_the_demo(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-m", "copper"], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert str(tmp_path / "demo.png") in out.stdout
    assert Image.open(tmp_path / "demo.png").size == (1280, 720)
