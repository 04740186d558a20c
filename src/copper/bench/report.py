"""The benchmark's output: a table for the terminal, the rows as JSON, and the copper/seed ratios."""

from __future__ import annotations

import json
from pathlib import Path

COLUMNS = (("scene", 9, "{}"), ("n", 6, "{}"), ("floor", 5, "{}"), ("shadow", 6, "{}"), ("mode", 12, "{}"),
           ("ms med", 9, "{:.2f}"), ("ms p95", 9, "{:.2f}"), ("clock", 5, "{}"), ("wall ms", 9, "{:.2f}"),
           ("fps", 8, "{:.1f}"), ("build s", 8, "{:.3f}"),
           ("move ms", 8, "{:.1f}"), ("add ms", 8, "{:.1f}"), ("del ms", 8, "{:.1f}"),
           ("rebuild", 8, "{:.1f}"), ("partial", 7, "{:.2f}"), ("drag ms", 8, "{:.1f}"), ("drag max", 8, "{:.1f}"),
           ("out ms", 8, "{:.1f}"), ("out max", 8, "{:.1f}"),
           ("still ms", 9, "{:.2f}"), ("orbit ms", 9, "{:.2f}"), ("evals/px", 9, "{:.0f}"), ("drawn by", 8, "{}"))
_KEYS = ("scene", "n", "floor", "shadows", "mode", "median_ms", "p95_ms", "clock", "wall_median_ms", "fps", "build_s",
         "edit_move_ms", "edit_add_ms", "edit_delete_ms", "rebuild_ms", "edit_partial", "drag_ms", "drag_max_ms",
         "drag_out_ms", "drag_out_max_ms", "still_ms",
         "orbit_ms", "evals_per_px", "pipeline")


def header_lines(head: dict, info: dict | None = None) -> list[str]:
    w, h = head["size"]
    how = ("GPU timestamp queries around each pass" if head["timing"] == "timestamp"
           else "wall time per frame, submit to queue sync")
    lines = [f"device: {head['device']}",
             f"size {w}x{h}, {head['frames']} frames per row; frame time: {how}"]
    if info and info.get("pipeline_s"):
        built = ", ".join(f"{k} {v:.3f} s" for k, v in info["pipeline_s"].items())
        lines.append(f"pipeline creation, once per process (no edit rebuilds it): {built}")
    lines.append("clock: gpu = timestamp queries, wall = submit to sync, wall* = wall because the timestamps "
                 "disagreed with the wall clock; wall ms: the same frames by the wall clock")
    lines.append("build s: original and seed modes: generated shader module + pipeline + first frame; copper "
                 "and brute: scene upload + first frame (copper's specialised pipeline is built after it)")
    lines.append("drawn by: copper's pipeline for the timed frames: interp (the interpreter), kinds (its switch cut "
                 "to the scene's kinds), narrow (kinds, its fold a minimum or its maps translations alone), "
                 "unrolled (the scene's fold as straight code) or straight (unrolled, each part of a sample in "
                 "a loop of its own) (copper.gpu.specialise)")
    return lines


def table_header() -> str:
    return "  ".join(f"{name:>{w}}" for name, w, _ in COLUMNS)


CLOCKS = {"timestamp": "gpu", "wall": "wall", "wall (timestamps implausible)": "wall*"}


def table_row(row: dict) -> str:
    row = {**row, "clock": CLOCKS.get(row.get("timing"), row.get("timing")) if row.get("median_ms") else None}
    cells = []
    for (_, w, fmt), key in zip(COLUMNS, _KEYS):
        v = row.get(key)
        if isinstance(v, bool):
            v = "on" if v else "off"
        if v is None:
            text = "-"
        else:
            text = fmt.format(v)
        cells.append(f"{text:>{w}}")
    line = "  ".join(cells)
    if row.get("skipped"):
        line = "  ".join(cells[:5]) + f"  skipped: {row['skipped']}"
    return line


def ratios(rows: list[dict], faster: str = "copper", slower: str = "seed") -> list[str]:
    """'copper is Nx the seed's FPS' for every scene, N, floor and shadows where both were measured."""
    key = lambda r: (r["scene"], r["n"], r["floor"], r["shadows"])  # noqa: E731
    slow = {key(r): r for r in rows if r["mode"] == slower and r.get("fps")}
    out = []
    for r in rows:
        s = slow.get(key(r))
        if r["mode"] == faster and r.get("fps") and s:
            out.append(f"{r['scene']:>9} n={r['n']:<6} floor {'on ' if r['floor'] else 'off'}: "
                       f"{faster} {r['fps'] / s['fps']:.2f}x the {slower} mode's FPS")
    return out


def write_json(path: str | Path, head: dict, rows: list[dict], info: dict | None = None) -> Path:
    path = Path(path)
    doc = {**head, **(info or {}), "rows": rows}
    path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    return path
