"""Where an edit's latency goes (issue 14): `copper bench`'s edit sequence (a full build, then a move, an add
and a delete of one object, `copper.bench.edits.edit_latency`) and a drag, each edit's frame split into
the CPU's ``Renderer.update``, the recording (``encode``, with the choice of pipeline), and the submit and
the wait, with the GPU's own time of the frame's pass (timestamps, where the adapter has them), whether
the frame was partial and how many bytes of the grid the patch uploaded.

Each sequence runs three ways: as the bench runs it (``bench``), with the GPU kept busy just before each
edit by a few frames of the unchanged view (``busy``: a GPU whose clock dropped while the CPU built the
scene would show here as the difference), and after a second of idling (``idle``).

    python benchmarks/edit_breakdown.py [--scene mixed] [--n 100000] [--size 1920x1080] [--reps 5]
        [--ways bench,busy,idle]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from copper.bench import scenes
from copper.bench.edits import drag_target, edit_steps
from copper.bench.timing import has_timestamps
from copper.gpu.device import sync
from copper.gpu.renderer import Renderer


class Frames:
    """Frames drawn one at a time, each timed in its parts."""

    def __init__(self, renderer: Renderer, frames: int):
        self.r = renderer
        self.stamps = has_timestamps(renderer.device)
        if self.stamps:
            self.queries = renderer.device.create_query_set(type="timestamp", count=2 * frames)
        self.used = 0
        self.rows: list[dict] = []

    def draw(self, scene, what: str, edit=None, selected=frozenset()) -> dict:
        r = self.r
        t0 = time.perf_counter()
        if edit is not None:
            edit()
        r.update(scene, selected)
        t1 = time.perf_counter()
        enc = r.device.create_command_encoder()
        writes = None
        if self.stamps:
            writes = {"query_set": self.queries, "beginning_of_pass_write_index": 2 * self.used,
                      "end_of_pass_write_index": 2 * self.used + 1}
        r.encode(enc, writes)
        t2 = time.perf_counter()
        r.device.queue.submit([enc.finish()])
        sync(r.device)
        t3 = time.perf_counter()
        row = {"what": what, "update": t1 - t0, "encode": t2 - t1, "wait": t3 - t2, "all": t3 - t0,
               "partial": bool(r.partial), "how": r.scene.last_update, "grid": r.scene.last_grid,
               "uploaded": r.scene.uploaded if r.scene.last_update != "cached" else 0, "slot": self.used}
        self.used += 1
        self.rows.append(row)
        return row

    def resolve(self) -> None:
        """The GPU times of the frames' passes, in seconds, into their rows."""
        if not self.stamps or not self.used:
            return
        dev = self.r.device
        buf = dev.create_buffer(size=16 * self.used, usage="QUERY_RESOLVE | COPY_SRC")
        enc = dev.create_command_encoder()
        enc.resolve_query_set(self.queries, 0, 2 * self.used, buf, 0)
        dev.queue.submit([enc.finish()])
        ticks = np.frombuffer(dev.queue.read_buffer(buf), np.uint64).reshape(-1, 2)
        for row in self.rows:
            a, b = ticks[row["slot"]]
            row["gpu"] = float(b - a) / 1e6 / 1e3  # seconds (timestamps are in ns)


def run(scene, renderer: Renderer, way: str, reps: int, drag: int) -> list[dict]:
    frames = Frames(renderer, reps * (4 + 3 * 8) + drag + 16)
    target = drag_target(scene)
    start = target.position

    def before():
        if way == "busy":
            for _ in range(8):
                frames.draw(scene, "busy")
        elif way == "idle":
            time.sleep(1.0)

    for kind, edit in edit_steps(renderer, scene, reps):
        if kind != "rebuild":
            before()
        frames.draw(scene, kind, edit)
    sel = frozenset({target.id})
    frames.draw(scene, "drag start", selected=sel)
    for i in range(drag):
        frames.draw(scene, "drag", lambda i=i: setattr(
            target, "position", (start[0] + 0.05 * (i + 1), start[1], start[2])), sel)
    target.position = start
    frames.draw(scene, "back")
    frames.resolve()
    return [row for row in frames.rows if row["what"] != "busy"]


def report(way: str, rows: list[dict]) -> None:
    kinds = []
    for row in rows:
        if row["what"] not in kinds:
            kinds.append(row["what"])
    print(f"  {way}: ms, median (slowest) of each part; gpu = the pass's own time")
    for k in kinds:
        rs = [row for row in rows if row["what"] == k]
        parts = []
        for p in ("all", "update", "encode", "wait", "gpu"):
            v = [row[p] * 1e3 for row in rs if p in row]
            if v:
                parts.append(f"{p} {np.median(v):7.2f} ({max(v):7.2f})")
        share = np.mean([row["partial"] for row in rs])
        up = np.median([row["uploaded"] for row in rs]) / 1e6
        hows = sorted({f"{row['how']}/{row['grid']}" for row in rs})
        print(f"    {k:>10} x{len(rs):<2} " + "  ".join(parts)
              + f"  partial {share:.2f}  upload {up:.2f} MB  {','.join(hows)}")
        worst = max(rs, key=lambda row: row["all"])
        if len(rs) > 1:  # (the slowest frame's own parts, and where it came in the sequence)
            print(f"    {'':>10} slowest, #{rs.index(worst)}: " + "  ".join(
                f"{p} {worst[p] * 1e3:.2f}" for p in ("all", "update", "encode", "wait", "gpu") if p in worst)
                + f"  partial {worst['partial']}  upload {worst['uploaded'] / 1e6:.2f} MB")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="mixed")
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--drag", type=int, default=20)
    ap.add_argument("--ways", default="bench,busy,idle")
    a = ap.parse_args()
    size = tuple(int(v) for v in a.size.split("x"))
    scene = scenes.build(a.scene, a.n, True, size)
    r = Renderer()
    r.resize(size)
    r.update(scene)
    r.settle()
    print(f"{a.scene} n={a.n} {a.size}, {r.device.adapter.info['device']}, drawn by {r.drawn_by()}")
    for way in a.ways.split(","):
        report(way, run(scene, r, way, a.reps, a.drag))


if __name__ == "__main__":
    main()
