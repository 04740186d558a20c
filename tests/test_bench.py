"""copper bench: the seed baseline draws what Copper draws, the runner's rows carry measured numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from copper.bench import scenes
from copper.bench.report import ratios, table_row
from copper.bench.runner import Config, run
from copper.bench.seed import SeedRenderer, seed_source
from copper.bench.seed_code import sdf_source
from copper.bench.timing import plausible, time_frames
from copper.cli import main
from copper.gpu.renderer import Renderer

SIZE = (64, 36)
ROW_KEYS = {"scene", "n", "floor", "shadows", "mode", "size", "frames", "timing", "median_ms", "p95_ms",
            "wall_median_ms", "fps", "build_s", "edit_move_ms", "edit_add_ms", "edit_delete_ms", "rebuild_ms",
            "edit_partial", "drag_ms", "drag_max_ms", "drag_out_ms", "drag_out_max_ms", "still_ms", "orbit_ms",
            "evals_per_px", "pipeline", "skipped"}


@pytest.fixture(scope="module")
def copper_renderer():
    return Renderer()


# -- scenes ---------------------------------------------------------------------------------------------
def test_row_is_the_originals_test_scene():
    s = scenes.build("row", 7, floor=True, size=(1920, 1080))
    xs = sorted(n.position[0] for n in s.nodes())
    assert np.allclose(np.diff(xs), 2.0) and math.isclose(sum(xs), 0.0, abs_tol=1e-9)
    assert all(n.radius == 1.0 and n.op == "union" and n.k == 0 for n in s.nodes())
    assert np.allclose(s.camera.eye(), (0.0, 0.0, -10.0)) and np.allclose(s.camera.basis()[0], (0, 0, 1))
    # 90 degrees across the width: the frame's right edge at depth 10 is 10 units off the axis
    x, y, _ = s.camera.project((-10.0, 0.0, 0.0), 1920, 1080)  # Copper's right is -x when looking along +z
    assert math.isclose(x, 1920, abs_tol=1e-6) and math.isclose(y, 540, abs_tol=1e-6)
    assert s.floor and s.render.shadows and s.light.position == (0.0, 5.0, 0.0)


@pytest.mark.parametrize("kind", ["mixed", "clustered"])
def test_random_scenes_have_n_primitives_fixed_seed_and_steady_density(kind):
    a, b = scenes.build(kind, 57, False), scenes.build(kind, 57, False)
    assert scenes.primitive_count(a) == 57
    assert [n.position for n in a.nodes()] == [n.position for n in b.nodes()]
    ops = {(n.op, n.k > 0) for n in a.nodes()}
    assert ("union", True) in ops and any(op == "subtract" for op, _ in ops)
    # eight times the objects: twice the camera's reach (a cube of constant density)
    d1, d8 = scenes.build(kind, 200, False).camera.distance, scenes.build(kind, 1600, False).camera.distance
    assert 1.7 < (d8 - 3.0) / (d1 - 3.0) < 2.3


def test_clustered_scene_groups_twenty():
    s = scenes.build("clustered", 45, False)
    sizes = [sum(1 for n in g.walk() if n.kind != "group") for g in s.root.children]
    assert sizes == [20, 20, 5]


# -- the seed's generated shader ------------------------------------------------------------------------
def test_generated_sdf_bakes_every_object_in_as_a_literal_fold():
    s = scenes.build("row", 4, floor=False)
    code = sdf_source(s)
    assert code.count("result = op_union(result, DistanceColor(sd_sphere(pos - vec3f(") == 4
    assert "vec3f(-3.0, 0.0, 0.0)" in code and "floor_plane" not in code
    s.floor = True
    assert sdf_source(s).count("floor_plane(pos)") == 1
    full = seed_source(s, compute=False)
    assert "@fragment" in full and "MAX_MARCHING_STEPS: i32 = 1000" in full and "fn sdf(" in full
    # the original's own shader: shading inside the march loop, its shadow march to a penumbra of -1
    original = seed_source(s, original=True)
    march = original[original.index("fn ray_march("):original.index("struct VertexOutput")]
    assert "blinn_phong_lighting(" in march and "calculate_normal(p)" in march
    assert "res < -1.0" in original and "fn sdf(" in original
    with pytest.raises(ValueError):
        SeedRenderer(compute=True, original=True)


@pytest.mark.parametrize("kind", ["row", "mixed", "clustered"])
@pytest.mark.parametrize("floor", [False, True])
@pytest.mark.parametrize("variant", ["fragment", "compute", "original"])
def test_seed_draws_the_same_ids_as_copper(copper_renderer, kind, floor, variant):
    s = scenes.build(kind, 5 if kind == "row" else 20, floor, SIZE)
    ref = copper_renderer.render(s, SIZE)
    seed = SeedRenderer(compute=variant == "compute", original=variant == "original")
    assert seed.build(s, SIZE) > 0
    color, ids = seed.read()
    assert (ref.ids > 0).sum() > 30  # there are objects on screen
    assert ((ids > 0) != (ref.ids > 0)).sum() <= 3  # silhouette within a few pixels
    near = ~(ref.depth > 100)  # the original's floor ends 100 units out, Copper's 100 scene sizes out
    assert (ids != ref.ids)[near].sum() <= 4
    assert np.all(color[..., 3] == 255)
    if floor:
        assert (ids == 0)[near].sum() == (ref.ids == 0)[near].sum() > 0


# -- timing and rows ------------------------------------------------------------------------------------
def test_frame_times_are_positive_and_fit_the_wall_clock():
    seed = SeedRenderer(compute=True)
    seed.build(scenes.build("row", 3, True, SIZE), SIZE)
    for method in ("wall", "timestamp"):
        t = time_frames(seed.device, seed.encode, 4, method)
        assert t.ms.shape == (4,) and np.all(t.ms > 0) and t.p95 >= t.median > 0
        assert t.median <= 1.1 * t.wall_median + 0.1
    with pytest.raises(ValueError):
        time_frames(seed.device, seed.encode, 0)


def test_implausible_timestamps_are_recognised():
    assert plausible(95.0, 100.0) and plausible(0.05, 0.6)
    assert not plausible(0.01, 200.0) and not plausible(150.0, 100.0)


def test_run_rows_carry_the_fields_and_positive_numbers():
    config = Config(scenes=("row",), ns=(3, 6), modes=("copper", "brute", "seed", "seed-compute"), floors=(True,),
                    frames=2, size=(32, 18), seed_max_n=4, edit_reps=1)
    info: dict = {}
    rows = list(run(config, info=info))
    assert len(rows) == 8 and all(set(r) == ROW_KEYS for r in rows)
    assert set(info["pipeline_s"]) == {"copper", "brute"}
    done = [r for r in rows if not r["skipped"]]
    assert {(r["n"], r["mode"]) for r in done} == {(3, "copper"), (3, "brute"), (3, "seed"), (3, "seed-compute"),
                                                     (6, "copper"), (6, "brute")}
    for r in done:
        assert r["median_ms"] > 0 and r["p95_ms"] >= r["median_ms"] and r["build_s"] > 0
        assert math.isclose(r["fps"], 1e3 / r["median_ms"]) and r["size"] == "32x18"
    copper = [r for r in done if r["mode"] == "copper"]
    assert all(r[k] > 0 for r in copper for k in ("edit_move_ms", "edit_add_ms", "edit_delete_ms", "rebuild_ms",
                                                      "drag_ms", "still_ms", "orbit_ms"))
    assert all(r["drag_max_ms"] >= r["drag_ms"] > 0 and r["drag_out_max_ms"] >= r["drag_out_ms"] > 0 for r in copper)
    # the move of the middle sphere keeps the scene's box and the view: its frame is partial
    assert all(1 / 3 <= r["edit_partial"] <= 1 for r in copper)
    # settled: a specialised pipeline draws the timed frames (at least the kinds one: spheres only)
    assert all(r["pipeline"].split()[0] in ("kinds", "narrow", "unrolled", "straight") for r in copper)
    assert all(r["pipeline"] is None for r in done if r["mode"] != "copper")
    assert all(r["still_ms"] is None for r in done if r["mode"] != "copper")
    evals = {(r["n"], r["mode"]): r["evals_per_px"] for r in done if r["mode"] in ("copper", "brute")}
    assert all(v > 0 for v in evals.values())
    assert evals[(6, "copper")] < evals[(6, "brute")]  # the grid prunes: fewer primitives a pixel
    assert all(r["evals_per_px"] is None for r in done if r["mode"].startswith("seed"))
    skipped = [r for r in rows if r["skipped"]]
    assert {r["mode"] for r in skipped} == {"seed", "seed-compute"} and "N <= 4" in skipped[0]["skipped"]
    assert "skipped: seed modes capped" in table_row(skipped[0])
    assert len(ratios(rows)) == 1


def test_cli_bench_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    rc = main(["bench", "--size", "32x18", "--frames", "2", "--scenes", "row", "--n", "2", "--floor", "off",
               "--modes", "copper,seed", "--json", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "device:" in text and "copper" in text and "x the seed mode's FPS" in text
    doc = json.loads(out.read_text())
    assert doc["size"] == [32, 18] and doc["device"] and len(doc["rows"]) == 2
    assert all(set(r) == ROW_KEYS and r["median_ms"] > 0 for r in doc["rows"])


@pytest.mark.parametrize("argv, message", [
    (["bench", "--n", "0"], "--n"),
    (["bench", "--modes", "fast"], "unknown fast"),
    (["bench", "--floor", "maybe"], "--floor"),
    (["bench", "--size", "10"], "--size"),
    (["bench", "--plot", "x.jpg"], ".png"),
    (["bench", "--json", "/no/such/dir/b.json"], "does not exist"),
])
def test_cli_bench_errors_are_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_plot_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    from copper.bench.plot import plot

    rows = [{"scene": s, "n": n, "floor": f, "shadows": True, "mode": m, "median_ms": n * (2.0 if m == "seed" else 1.0)}
            for s in ("row", "mixed") for n in (20, 200) for f in (False, True) for m in ("copper", "seed")]
    path = plot(rows + [{"scene": "row", "n": 5000, "floor": True, "shadows": True, "mode": "seed",
                         "median_ms": None, "skipped": "capped"}], tmp_path / "b.png")
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    assert img.shape[1] > 500
    # four panels (two scene kinds, floor off and on), each with a copper line and a seed line
    for colour in ((255, 127, 14), (214, 39, 40)):  # tab:orange (copper), tab:red (seed)
        near = np.abs(img - colour).max(axis=-1) <= 12
        assert near.sum() > 400, colour
        h, w = img.shape[:2]
        quarters = [near[:h // 2, :w // 2], near[:h // 2, w // 2:], near[h // 2:, :w // 2], near[h // 2:, w // 2:]]
        assert all(q.sum() > 600 for q in quarters), colour  # a legend swatch alone is some 60
