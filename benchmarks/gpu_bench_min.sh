#!/usr/bin/env bash
# The smallest GPU run (about 120 s) for the last minutes of device time: the headline figures only.
# Usage on the GPU machine: source .gpu/env.sh; benchmarks/gpu_bench_min.sh OUTDIR
set -u
out=${1:-results}
mkdir -p "$out"
bench="python3 -m copper bench --seed-max-n 200 --frames 30 --floor on"
timeout 50 $bench --scenes row --n 20,200 --no-edits --json "$out/row.json" 2>&1 | tee "$out/row.txt"
timeout 30 $bench --scenes mixed --n 20,1000,10000 --modes copper --json "$out/mixed-copper.json" 2>&1 | tee "$out/mixed-copper.txt"
timeout 15 $bench --scenes clustered,row --n 1000 --modes copper --json "$out/clustered-copper.json" 2>&1 | tee "$out/clustered-copper.txt"
timeout 35 python3 benchmarks/bench_mesh.py --resolutions 512,1024 --max-seconds 15 \
  --json "$out/mesh.json" 2>&1 | tee "$out/mesh.txt"
