"""Run one benchmark script against several source trees in turn (A, B, A, B, ...), so that load and clock
changes fall on all of them alike, and print each row's medians per tree with the ratio to the first.

    python benchmarks/interleave.py --rounds 3 /path/to/main /path/to/branch -- \\
        benchmarks/bench_mesh_import.py --paths cpu --triangles 20000 --resolution 64 --render 160x90

Each tree runs the script from its own folder (so its own ``benchmarks/``) with its own ``src`` first on
PYTHONPATH; every output line is echoed, headed by the tree's name. The rows compared are the lines holding
``median X ms``, named by the text before it; ``--per ROW`` also divides each row by that row of the same
run, which the load of a shared machine changes less.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

ROW = re.compile(r"^(.*?): median ([0-9.]+) ms")


def run(tree: Path, script: str, args: list[str]) -> dict[str, float]:
    """The rows of one run of ``script`` in ``tree`` (its output echoed, each line headed by the tree)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree / "src"), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, str(tree / script), *args], env=env, cwd=tree, check=True,
                         capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        print(f"[{tree.name}] {line}", flush=True)
        m = ROW.match(line)
        if m:
            rows[m.group(1)] = float(m.group(2))
    return rows


def main() -> None:
    argv = sys.argv[1:]
    if "--" not in argv:
        sys.exit("usage: interleave.py [--rounds N] [--per ROW] TREE [TREE ...] -- SCRIPT [ARGS ...]")
    cut = argv.index("--")
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--per", help="also each row over this row of the same run (a ratio that load changes less)")
    ap.add_argument("trees", nargs="+", type=Path, help="source trees (the first is the baseline)")
    args = ap.parse_args(argv[:cut])
    if not argv[cut + 1:]:
        sys.exit("interleave.py: name the script after --")
    script, script_args = argv[cut + 1], argv[cut + 2:]
    trees = [t.resolve() for t in args.trees]
    runs: dict[Path, list[dict[str, float]]] = {t: [] for t in trees}
    for r in range(args.rounds):
        for tree in trees:
            runs[tree].append(run(tree, script, script_args))
            print(f"round {r + 1}/{args.rounds}: {tree} done", flush=True)
    print(f"summary: medians of {args.rounds} rounds, each run's figure in brackets")
    for row in dict.fromkeys(k for t in trees for rows in runs[t] for k in rows):
        summary(row, "ms", {t: [rows[row] for rows in runs[t] if row in rows] for t in trees})
        if args.per and row != args.per:
            summary(row, f"x {args.per}", {t: [rows[row] / rows[args.per] for rows in runs[t]
                                                if row in rows and args.per in rows] for t in trees})


def summary(row: str, unit: str, values: dict[Path, list[float]]) -> None:
    """One line: each tree's median of ``values`` and its runs, with the spread of its ratio to the first."""
    base, cells = next(iter(values.values())), []
    for tree, v in values.items():
        if v:
            ratios = [b / a for a, b in zip(base, v)]
            spread = f"; to the first {min(ratios):.2f}..{max(ratios):.2f}" if v is not base and ratios else ""
            cells.append(f"{tree.name} {statistics.median(v):.3f} [{' '.join(f'{x:.3f}' for x in v)}{spread}]")
    if cells:
        print(f"{row} ({unit}): " + ", ".join(cells))

if __name__ == "__main__":
    main()
