"""Run one benchmark script against several source trees in turn (A, B, A, B, ...), so that load and clock
changes fall on all of them alike, and print each row's medians per tree with the ratio to the first.

    python benchmarks/interleave.py --rounds 3 /path/to/main /path/to/branch -- \\
        benchmarks/bench_mesh_import.py --paths cpu --triangles 20000 --resolution 64 --render 160x90

Each tree runs the script from its own ``benchmarks/`` with its own ``src`` first on PYTHONPATH. The rows
compared are the script's output lines holding ``median X ms``, named by the text before it.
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
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree / "src"), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, str(tree / script), *args], env=env, cwd=tree, check=True,
                         capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        m = ROW.match(line)
        if m:
            rows[m.group(1)] = float(m.group(2))
    return rows


def main() -> None:
    argv = sys.argv[1:]
    if "--" not in argv:
        sys.exit("usage: interleave.py [--rounds N] TREE [TREE ...] -- SCRIPT [ARGS ...]")
    cut = argv.index("--")
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("trees", nargs="+", type=Path, help="source trees (the first is the baseline)")
    args = ap.parse_args(argv[:cut])
    if not argv[cut + 1:]:
        sys.exit("interleave.py: name the script after --")
    args.script, args.args = argv[cut + 1], argv[cut + 2:]
    args.trees = [t.resolve() for t in args.trees]
    times: dict[str, dict[Path, list[float]]] = {}
    for r in range(args.rounds):
        for tree in args.trees:
            for row, ms in run(tree, args.script, args.args).items():
                times.setdefault(row, {}).setdefault(tree, []).append(ms)
            print(f"round {r + 1}/{args.rounds}: {tree} done", flush=True)
    base = args.trees[0]
    for row, per in times.items():
        cells = []
        for tree in args.trees:
            ms = per.get(tree, [])
            if not ms:
                continue
            ratios = [b / a for a, b in zip(per.get(base, []), ms)]
            spread = f", ratio to the first {min(ratios):.2f}..{max(ratios):.2f}" if tree != base and ratios else ""
            cells.append(f"{tree.name}: {statistics.median(ms):.2f} ms ({' '.join(f'{m:.2f}' for m in ms)}{spread})")
        print(f"{row}: " + "; ".join(cells))


if __name__ == "__main__":
    main()
