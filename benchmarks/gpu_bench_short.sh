#!/usr/bin/env bash
# A shorter GPU run (about 260 s) for when little device time is left: floor on only, no brute force above
# N = 200, mesh export up to 1024³. Usage on the GPU machine: source .gpu/env.sh; benchmarks/gpu_bench_short.sh OUTDIR
set -u
out=${1:-results}
mkdir -p "$out"
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)"
bench="python3 -m copper bench --seed-max-n 200 --frames 50 --floor on"
timeout 75 $bench --scenes row --n 20,200,1000 --json "$out/row.json" 2>&1 | tee "$out/row.txt"
timeout 25 $bench --scenes mixed --n 20,200 --modes brute --no-edits --json "$out/mixed-brute.json" 2>&1 | tee "$out/mixed-brute.txt"
for scene in mixed clustered row; do
  timeout 35 $bench --scenes $scene --n 20,1000,5000,10000 --modes copper --json "$out/$scene-copper.json" 2>&1 | tee "$out/$scene-copper.txt"
done
timeout 60 python3 benchmarks/bench_mesh.py --resolutions 128,256,512,1024 --max-seconds 20 \
  --json "$out/mesh.json" 2>&1 | tee "$out/mesh.txt"
