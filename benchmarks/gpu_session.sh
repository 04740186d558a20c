#!/usr/bin/env bash
# The GPU runs of 2026-12-24, second session (docs/performance.md): main packed as .gpu/head.tar, 941d35e (the
# start of the session) as .gpu/base.tar and 4f82530 (before the viewport shading) as .gpu/old.tar, with git
# archive (`git archive HEAD src benchmarks > .gpu/head.tar`, ...); then on the GPU machine, in two commands
# (each under the 10-minute limit): source .gpu/env.sh; bash benchmarks/gpu_session.sh a   (then b)
set -u
PART=${1:-a}
O=$OUT/gpu2$PART; mkdir -p $O
for d in head base old; do mkdir -p /tmp/$d && tar xf .gpu/$d.tar -C /tmp/$d; done
cd /tmp/head; export PYTHONPATH=/tmp/site:/tmp/head/src
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)" > $O/adapter.txt 2>&1
nvidia-smi >> $O/adapter.txt 2>&1
B="python3 -m copper bench --size ${SIZE:-1920x1080}"
S=${SIZE:-1920x1080}
t() { local s=$1 n=$2; shift 2; echo "== $n" ; timeout $s "$@" > $O/$n.txt 2>&1; echo "rc $?" >> $O/$n.txt; tail -25 $O/$n.txt; }
at() { local w=$1; shift; (cd /tmp/$w && PYTHONPATH=/tmp/site:/tmp/$w/src t "$@"); }
shade() { at $1 40 shade-$2 $B --frames ${F:-100} --scenes mixed --n 1000 --modes copper --floor on,off --no-edits --json $O/shade-$2.json; }
if [ $PART = a ]; then
  # 13: the shading's cost against 4f82530 (old), interleaved with the session's start (base) and now (head)
  shade head new; shade old old; shade base base; shade head new2; shade old old2
  at head 60 shading-parts python3 benchmarks/shading_parts.py --scene mixed --n 1000 --size $S --frames 100 --count
  at head 60 shading-parts-cells32 python3 benchmarks/shading_parts.py --scene mixed --n 1000 --size $S --frames 100 --count --cells 32
  # 18: the row against seed-compute, and the frame's fixed cost
  at head 70 spec-row $B --frames ${F:-30} --scenes row --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec-row.json
  at base 40 spec-row-base $B --frames ${F:-30} --scenes row --n 1,5,20 --floor off,on --modes copper --no-edits --json $O/spec-row-base.json
  at head 60 fixed-cost python3 benchmarks/fixed_cost.py --sizes $S --cases row:1:off,row:1:on,row:20:off,row:20:on,mixed:1000:on --frames ${F:-30}
else
  # 12: repetition at scale (head, then the session's start)
  at head 60 repeat python3 benchmarks/bench_repeat.py $S 30
  at base 60 repeat-base python3 benchmarks/bench_repeat.py $S 30
  # 15: mesh import and the mesh node's frames
  at head 60 mesh-import python3 benchmarks/bench_mesh_import.py --paths gpu,gpu-host --triangles ${TRI:-1000000} --resolution ${RES:-256} --render $S --around 1000 --frames ${F:-50}
  # 14: frames and edits at scale (head, then the session's start)
  at head 70 scale-10k $B --frames ${F:-30} --scenes mixed,clustered --n 1000,10000 --floor on --modes copper --json $O/scale-10k.json
  at base 70 scale-10k-base $B --frames ${F:-30} --scenes mixed,clustered --n 1000,10000 --floor on --modes copper --json $O/scale-10k-base.json
  at head 90 mixed-100k $B --frames ${F:-20} --scenes mixed --n 100000 --floor on --modes copper --json $O/mixed-100k.json
fi
cd $OUT && tar czf gpu2$PART.tgz gpu2$PART
