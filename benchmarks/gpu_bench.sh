#!/usr/bin/env bash
# The benchmark run on a lent NVIDIA GPU (see ../shared/GPU.md): the original's row first (the headline
# ratios), then the mixed and clustered scenes, each in its own time box so one slow row cannot lose the rest.
# Usage on the GPU machine: source .gpu/env.sh; benchmarks/gpu_bench.sh OUTDIR
set -u
out=${1:-results}
mkdir -p "$out"
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)"
timeout 180 python3 -m copper bench --scenes row --n 20,50,100,200,1000 --floor off,on --frames 50 \
  --seed-max-n 200 --json "$out/row.json" 2>&1 | tee "$out/row.txt"
timeout 120 python3 -m copper bench --scenes clustered --n 20,200,1000,5000,10000 --floor on \
  --modes copper,brute,seed,seed-compute --frames 30 --seed-max-n 200 --json "$out/clustered.json" 2>&1 | tee "$out/clustered.txt"
timeout 100 python3 -m copper bench --scenes mixed --n 20,200,1000 --floor on \
  --modes copper,brute,seed,seed-compute --frames 30 --seed-max-n 200 --json "$out/mixed.json" 2>&1 | tee "$out/mixed.txt"
timeout 130 python3 benchmarks/bench_mesh.py --resolutions 128,256,512,1024 --max-seconds 60 \
  --json "$out/mesh.json" 2>&1 | tee "$out/mesh.txt"
