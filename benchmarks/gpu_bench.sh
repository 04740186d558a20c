#!/usr/bin/env bash
# The benchmark run on a lent NVIDIA GPU (see ../shared/GPU.md): the original's row first (the headline
# ratios), then the mixed and clustered scenes, each in its own time box so one slow row cannot lose the rest.
# The seed modes stop at N = 200 and brute force at N = 1000 (above that a frame takes seconds). About 400 s.
# Usage on the GPU machine: source .gpu/env.sh; benchmarks/gpu_bench.sh OUTDIR [mesh]
set -u
out=${1:-results}
mkdir -p "$out"
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)"
if [ "${2:-}" = mesh ]; then
  timeout 300 python3 benchmarks/bench_mesh.py --resolutions 128,256,512,1024 --max-seconds 60 \
    --json "$out/mesh.json" 2>&1 | tee "$out/mesh.txt"
  exit 0
fi
bench="python3 -m copper bench --seed-max-n 200 --frames 50"
timeout 120 $bench --scenes row --n 20,50,100,200,1000 --floor off,on --json "$out/row.json" 2>&1 | tee "$out/row.txt"
timeout 40 $bench --scenes row --n 5000,10000 --floor on --modes copper --json "$out/row-big.json" 2>&1 | tee "$out/row-big.txt"
for scene in mixed clustered; do
  # the seed modes take about 30 s to compile a scene of 200 here; the row holds the comparison with them
  timeout 45 $bench --scenes $scene --n 20,200 --floor on --modes brute --json "$out/$scene-brute.json" 2>&1 | tee "$out/$scene-brute.txt"
  timeout 60 $bench --scenes $scene --n 20,200,1000,5000,10000 --floor on --modes copper --json "$out/$scene.json" 2>&1 | tee "$out/$scene.txt"
done
