#!/usr/bin/env bash
# The benchmark run on a lent NVIDIA GPU (see ../shared/GPU.md): the original's row first (the headline
# ratios), then the mixed and clustered scenes, then mesh export, each in its own time box so one slow part
# cannot lose the rest (about 400 s in all). The seed modes run on the row only (they take about 30 s to
# compile a mixed scene of 200), brute force up to N = 1000.
# Usage on the GPU machine: source .gpu/env.sh; benchmarks/gpu_bench.sh OUTDIR
set -u
out=${1:-results}
mkdir -p "$out"
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)"
bench="python3 -m copper bench --seed-max-n 200 --frames 50"
timeout 100 $bench --scenes row --n 20,200,1000 --floor off,on --json "$out/row.json" 2>&1 | tee "$out/row.txt"
timeout 30 $bench --scenes row --n 5000,10000 --floor on --modes copper --json "$out/row-big.json" 2>&1 | tee "$out/row-big.txt"
for scene in mixed clustered; do
  timeout 30 $bench --scenes $scene --n 20,200 --floor on --modes brute --json "$out/$scene-brute.json" 2>&1 | tee "$out/$scene-brute.txt"
  timeout 50 $bench --scenes $scene --n 20,200,1000,5000,10000 --floor on --modes copper --json "$out/$scene.json" 2>&1 | tee "$out/$scene.txt"
done
timeout 100 python3 benchmarks/bench_mesh.py --resolutions 128,256,512,1024 --max-seconds 30 \
  --json "$out/mesh.json" 2>&1 | tee "$out/mesh.txt"
