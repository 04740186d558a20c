#!/usr/bin/env bash
# The GPU runs of 2026-12-24, third session (docs/performance.md). Pack the trees first, on this machine:
#   git archive HEAD src benchmarks > .gpu/head.tar        (main as it lands)
#   git archive ef0914f src benchmarks > .gpu/base.tar     (the session's start)
#   git archive 4f82530 src benchmarks > .gpu/old.tar      (before the viewport shading: issue 13's baseline)
#   git archive meshtex-buffer src benchmarks > .gpu/buffer.tar   (the mesh grid in a buffer: measuring only)
# then on the GPU machine, in three commands (each under the 10-minute limit):
#   source .gpu/env.sh; bash benchmarks/gpu_session.sh a      (then b, then c; d: see its comment)
# Part g is the fifth session's (e and f in one command). Parts e and f are the fourth session's (partial frames): pack head.tar from main as it lands and
#   git archive 6334da1 src benchmarks > .gpu/start.tar    (the fourth session's start)
set -u
PART=${1:-a}
O=$OUT/gpu3$PART; mkdir -p $O
R=${ROOT:-/tmp/gs}; rm -rf $R
for d in head base old buffer start start6 start7 start8 start9; do [ -f .gpu/$d.tar ] && mkdir -p $R/$d && tar xf .gpu/$d.tar -C $R/$d; done
cd $R/head; export PYTHONPATH=/tmp/site:$R/head/src
python3 -c "import wgpu; print(wgpu.gpu.request_adapter_sync(power_preference='high-performance').info)" > $O/adapter.txt 2>&1
nvidia-smi >> $O/adapter.txt 2>&1
S=${SIZE:-1920x1080}
B="python3 -m copper bench --size $S"
t() { local s=$1 n=$2; shift 2; echo "== $n" ; local t0=$SECONDS; timeout $s "$@" > $O/$n.txt 2>&1; echo "rc $? in $((SECONDS - t0)) s" >> $O/$n.txt; tail -${TAIL:-20} $O/$n.txt; }
at() { local w=$1; shift; (cd $R/$w && PYTHONPATH=/tmp/site:$R/$w/src t "$@"); }
clocks() { (nvidia-smi --query-gpu=timestamp,clocks.sm,clocks.mem,power.draw,utilization.gpu --format=csv -lms $1 > $O/clocks.csv 2>&1 &); sleep 1; }  # (the GPU's clocks beside a part, every $1 ms)
shade() { at $1 40 shade-$2 $B --frames ${F:-100} --scenes mixed --n 1000 --modes copper --floor on,off --no-edits --json $O/shade-$2.json; }
if [ $PART = e ]; then
  # 14: frames, edits and drags at 1000 and 10000, now (partial frames) and at the session's start, twice
  K="$B --frames ${F:-30} --scenes row,mixed,clustered --n 1000,10000 --floor on --modes copper"
  at head 150 scale-10k $K --json $O/scale-10k.json; at start 150 scale-10k-start $K --json $O/scale-10k-start.json
  at head 150 scale-10k-2 $K; at start 150 scale-10k-start-2 $K
elif [ $PART = g ]; then
  # the fifth session's one command (e and f cut to fit 10 minutes): 14's rows at 1000 and 10000, now and at
  # the fourth session's start, twice; mixed and clustered 100000 now (with the drag out of the scene);
  # the CPU side at 100000; 18's row against seed-compute and the narrowed pipeline against the kinds one
  K="$B --frames ${F:-30} --scenes row,mixed,clustered --n 1000,10000 --floor on --modes copper"
  at head 150 scale-10k $K --json $O/scale-10k.json; at start 150 scale-10k-start $K --json $O/scale-10k-start.json
  at head 150 scale-10k-2 $K; at start 150 scale-10k-start-2 $K
  at head 150 mc-100k $B --frames ${F:-20} --scenes mixed,clustered --n ${N:-100000} --floor on --modes copper --json $O/mc-100k.json
  at head 80 cpu python3 benchmarks/bench_edit_cpu.py --n ${N:-100000} --reps 3 --drag 10
  at head 80 spec-row $B --frames ${F:-30} --scenes row --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec-row.json
  at head 80 narrow python3 benchmarks/fixed_cost.py --sizes $S --cases row:1:off,row:20:off,row:50:off,row:20:on --modes copper,copper:generic,seed-compute --rounds 3 --frames ${F:-30}
elif [ $PART = h ]; then
  # small scenes' grid at least grid.MIN_CELLS cells (head) against 16 a primitive (base: a2d2ef3), twice
  K="$B --frames ${F:-50} --scenes row --n 1,5,20,50,200 --floor off,on --modes copper --no-edits"
  M="$B --frames ${F:-50} --scenes mixed,clustered --n 200,1000 --floor on --modes copper --no-edits"
  for i in 1 2; do for w in head base; do at $w 60 row-$w-$i $K; at $w 60 mc-$w-$i $M; done; done
elif [ $PART = j ]; then
  # the fifth session's end: main with the helpers' CPU work (head) at 10000 and 100000, the CPU side
  K="$B --frames ${F:-30} --scenes row,mixed,clustered --n 10000 --floor on --modes copper"
  at head 100 scale-10k $K; at head 100 scale-10k-2 $K
  at head 150 mc-100k $B --frames ${F:-20} --scenes mixed,clustered --n ${N:-100000} --floor on --modes copper
  at head 80 cpu python3 benchmarks/bench_edit_cpu.py --n 10000,${N:-100000} --reps 3 --drag 10
elif [ $PART = m ]; then
  # the sixth session's first: where an edit's latency goes (benchmarks/edit_breakdown.py), with the GPU's
  # clocks logged beside it; then the bench's rows at 100000 as they stand
  clocks 50
  at head 200 breakdown-100k python3 benchmarks/edit_breakdown.py --scene mixed --n ${N:-100000} --size $S --reps 5 --drag 20
  at head 120 breakdown-10k python3 benchmarks/edit_breakdown.py --scene mixed --n 10000 --size $S --reps 5 --drag 20
  at head 120 breakdown-clustered-10k python3 benchmarks/edit_breakdown.py --scene clustered --n 10000 --size $S --reps 5 --drag 20 --ways bench,busy
  pkill -f "nvidia-smi --query-gpu" || true
elif [ $PART = n ]; then
  # the sixth session's second: a grown cell list written after the table's end (head) against the tail
  # moved (base), edit by edit with the GPU as the bench leaves it and kept busy; then the bench's rows
  clocks 100
  for w in head base; do
    at $w 150 breakdown-100k-$w python3 benchmarks/edit_breakdown.py --scene mixed --n ${N:-100000} --size $S --reps 5 --drag 20 --ways bench,busy
    at $w 100 breakdown-clustered-10k-$w python3 benchmarks/edit_breakdown.py --scene clustered --n 10000 --size $S --reps 5 --drag 20 --ways bench,busy
  done
  at head 100 cpu python3 benchmarks/bench_edit_cpu.py --n 10000,${N:-100000} --reps 3 --drag 10
  at head 150 scale-10k $B --frames ${F:-30} --scenes row,mixed,clustered --n 10000 --floor on --modes copper
  pkill -f "nvidia-smi --query-gpu" || true
elif [ $PART = o ]; then
  # the sixth session's end: main (head) against the session's start (start6: git archive a7d624a), the
  # bench's rows at 10000 and mixed and clustered 100000, and the edits with the GPU busy at 100000
  K="$B --frames ${F:-30} --scenes row,mixed,clustered --n 10000 --floor on --modes copper"
  at head 100 scale-10k $K; at start6 100 scale-10k-start6 $K
  for w in head start6; do
    at $w 100 breakdown-100k-$w python3 $R/head/benchmarks/edit_breakdown.py --scene mixed --n ${N:-100000} --size $S --reps 5 --drag 20 --ways bench,busy
  done
  at head 170 mc-100k $B --frames ${F:-20} --scenes mixed,clustered --n ${N:-100000} --floor on --modes copper
elif [ $PART = p ]; then
  # the seventh session's: the tiles' cones (head: git archive 01a8e1a) against the session's start
  # (start7: git archive dad1419), frames twice each, alternately; edits at 10000; clustered 10000's parts; 100000; small rows
  K="$B --frames ${F:-50} --scenes row,mixed,clustered --n 200,1000,${N:-10000} --floor on --modes copper --no-edits"
  for i in 1 2; do at head 100 frames-head-$i $K; at start7 100 frames-start7-$i $K; done
  R2="$B --frames ${F:-50} --scenes row --n 50,200 --floor off --modes copper,seed-compute --no-edits"
  at head 60 row-off-head $R2; at start7 60 row-off-start7 $R2
  E="$B --frames ${F:-30} --scenes mixed,clustered --n ${N:-10000} --floor on --modes copper"
  at head 120 edits-head $E; at start7 120 edits-start7 $E
  at head 100 parts-head python3 benchmarks/shading_parts.py --scene clustered --n ${N:-10000} --size $S --frames ${F:-50}
  M="$B --frames ${F:-20} --scenes mixed,clustered --n ${M:-100000} --floor on --modes copper --no-edits"
  at head 120 frames-100k-head $M; at start7 120 frames-100k-start7 $M
elif [ $PART = q ]; then
  # the cones' pass on its own against the frames with and without them (benchmarks/cones_cost.py, which
  # left with the cones: pack head.tar at 01a8e1a to run it again)
  at head 200 cones-cost python3 benchmarks/cones_cost.py --size $S --frames ${F:-50} --rounds 3
elif [ $PART = r ]; then
  # the seventh session's second: an edit's grid patch in fewer writes (incremental.GAP 16384 words: head)
  # against 64 (start7: dad1419); what a write costs here (benchmarks/bench_writes.py)
  at head 60 writes python3 benchmarks/bench_writes.py
  for w in head start7; do
    at $w 100 breakdown-clustered-10k-$w python3 $R/head/benchmarks/edit_breakdown.py --scene clustered --n ${N:-10000} --size $S --reps 5 --drag 20 --ways busy
  done
  for w in head start7; do
    at $w 150 breakdown-100k-$w python3 $R/head/benchmarks/edit_breakdown.py --scene mixed --n ${M:-100000} --size $S --reps 5 --drag 20 --ways busy
  done
  for w in head start7; do
    at $w 120 cpu-$w python3 $R/head/benchmarks/bench_edit_cpu.py --n ${N:-10000},${M:-100000} --reps 3 --drag 10
  done
  for w in head start7; do
    at $w 120 edits-$w $B --frames ${F:-30} --scenes row,mixed,clustered --n ${N:-10000} --floor on --modes copper
  done
elif [ $PART = s ]; then
  # where an edit's Renderer.update goes on the GPU's host (benchmarks/profile_update.py), frames on and off
  for f in on off; do
    at head 80 profile-clustered-move-$f python3 benchmarks/profile_update.py --scene clustered --n ${N:-10000} --size $S --edit move --frames $f
  done
  at head 80 profile-clustered-add python3 benchmarks/profile_update.py --scene clustered --n ${N:-10000} --size $S --edit add
  at head 150 profile-100k-add python3 benchmarks/profile_update.py --scene mixed --n ${M:-100000} --size $S --edit add
elif [ $PART = t ]; then
  # two more march and shadow variants against the interpreter as it is (benchmarks/gpu_variants.py), twice
  for i in 1 2; do
    at head 150 variants-$i python3 benchmarks/gpu_variants.py --size $S --frames ${F:-50} --cases mixed:1000,clustered:${N:-10000},mixed:${N:-10000} --variants current,relaxed,shadow-far
  done
elif [ $PART = u ]; then
  # the eighth session's: the view's rounded box and the grid's spare half cell (head: main as it lands)
  # against the session's start (start8: git archive 9674114); the bench's rows with edits at 10000 and
  # 100000, one process of each tree, alternately
  E="$B --frames ${F:-30} --scenes row,mixed,clustered --n ${N:-10000} --floor on --modes copper"
  at head 120 edits-10k-head $E; at start8 120 edits-10k-start8 $E
  M="$B --frames ${F:-20} --scenes mixed,clustered --n ${M:-100000} --floor on --modes copper"
  at head 150 edits-100k-head $M; at start8 150 edits-100k-start8 $M
elif [ $PART = v ]; then
  # the eighth session's second: u again after the view's box was rounded per axis (the row of 10000 drew
  # 10 times slower with a box rounded by the diagonal), twice each at 10000; where a clustered 100000
  # edit's time goes (benchmarks/edit_breakdown.py, the GPU kept busy)
  E="$B --frames ${F:-30} --scenes row,mixed,clustered --n ${N:-10000} --floor on --modes copper"
  for i in 1 2; do at head 120 edits-10k-head-$i $E; at start8 120 edits-10k-start8-$i $E; done
  C="$B --frames ${F:-20} --scenes clustered --n ${M:-100000} --floor on --modes copper"
  at head 120 edits-100k-head $C; at start8 120 edits-100k-start8 $C
  for w in head start8; do
    at $w 120 breakdown-c100k-$w python3 $R/head/benchmarks/edit_breakdown.py --scene clustered --n ${M:-100000} --size $S --reps 5 --drag 20 --ways busy
  done
elif [ $PART = w ]; then
  # the eighth session's third: clustered 100000's add and delete as the bench makes them (bench) and with
  # the GPU kept busy (busy), each edit's pass timed, main (head) against start8, the clocks logged beside
  clocks 50
  for w in head start8; do
    at $w 150 breakdown-c100k-bench-$w python3 $R/head/benchmarks/edit_breakdown.py --scene clustered --n ${M:-100000} --size $S --reps 5 --drag 5 --ways bench,busy
  done
  pkill -f "nvidia-smi --query-gpu" || true
elif [ $PART = x ]; then
  # the ninth session's first: is an edit's CPU side on a GPU host slower than on the 2-core machine for its
  # CPU or for its page faults (benchmarks/host_probe.py)? glibc told to keep freed memory (G) or not,
  # alternately: the CPU side alone, then the bench's rows with edits at 10000
  G="env MALLOC_MMAP_THRESHOLD_=1073741824 MALLOC_TRIM_THRESHOLD_=4294967295 MALLOC_TOP_PAD_=268435456"
  at head 60 probe python3 benchmarks/host_probe.py; at head 60 probe-g $G python3 benchmarks/host_probe.py
  C="python3 benchmarks/bench_edit_cpu.py --n 10000 --scenes mixed,clustered --reps 6 --drag 10"
  for i in 1 2; do at head 120 cpu-$i $C; at head 120 cpu-g-$i $G $C; done
  E="$B --frames ${F:-30} --scenes mixed,clustered --n ${N:-10000} --floor on --modes copper"
  for i in 1 2; do at head 120 edits-$i $E; at head 120 edits-g-$i $G $E; done
elif [ $PART = y ]; then
  # the ninth session's second: what the first sample's stores cost (benchmarks/frame_cost.py: the id, depth
  # and id, the mean, all three skipped) on issue 18's smallest rows against seed-compute, twice
  K="--sizes $S --cases row:1:off,row:5:off,row:1:on --modes copper,seed-compute,copper:fused --rounds 5 --frames ${F:-30}"
  for i in 1 2; do for v in current no-id no-depth-id no-mean colour-only; do
    at head 60 stores-$v-$i python3 benchmarks/frame_cost.py --variant $v -- $K
  done; done
elif [ $PART = z ]; then
  # the ninth session's third: the row of 1's other parts (frame_cost.py: a constant frame, no sRGB, no
  # shadow ray, no occlusion), three times (y's first pass ran at a fifth of the clock)
  K="--sizes $S --cases row:1:off,row:1:on --modes copper,seed-compute,copper:fused,copper:split --rounds 5 --frames ${F:-30}"
  for i in 1 2 3; do for v in current const no-srgb no-shadow no-ao colour-only; do
    at head 60 parts-$v-$i python3 benchmarks/frame_cost.py --variant $v -- $K
  done; done
elif [ $PART = s2 ]; then
  # the ninth session's fourth: the unrolled pipeline's parts in loops of their own (straight) against the
  # phases' one loop (benchmarks/unrolled_loops.py, forced unrolled, one process), twice; then the whole
  # choice against seed-compute (fixed_cost.py) on issue 18's rows, twice
  U="python3 benchmarks/unrolled_loops.py $S row:1:off,row:5:off,row:20:off,row:50:off,row:1:on,row:5:on,row:20:on,row:50:on,mixed:5:on,mixed:20:on,mixed:50:on ${F:-30} 5"
  at head 150 loops-1 $U; at head 150 loops-2 $U
  K="--sizes $S --cases row:1:off,row:5:off,row:20:off,row:50:off,row:1:on,row:5:on,row:20:on,row:50:on --modes copper,seed-compute --rounds 5 --frames ${F:-30}"
  at head 100 row-1 python3 benchmarks/fixed_cost.py $K; at start9 100 row-start9-1 python3 benchmarks/fixed_cost.py $K
  at head 100 row-2 python3 benchmarks/fixed_cost.py $K; at start9 100 row-start9-2 python3 benchmarks/fixed_cost.py $K
elif [ $PART = s3 ]; then
  # the ninth session's last: issue 18's rows and the mixed scene against seed-compute with the straight
  # pipeline raced in (head) and without (start9: be33797, the session's start), twice; the race's
  # choice on the row of 1 in five processes; the large scenes' frames, both trees
  K="--sizes $S --cases row:1:off,row:5:off,row:20:off,row:50:off,row:200:off,row:1:on,row:5:on,row:20:on,row:50:on,row:200:on --modes copper,seed-compute --rounds 5 --frames ${F:-30}"
  for i in 1 2; do at head 100 row-$i python3 benchmarks/fixed_cost.py $K; at start9 100 row-start9-$i python3 benchmarks/fixed_cost.py $K; done
  for i in 1 2 3 4 5; do at head 60 race-$i python3 benchmarks/fixed_cost.py --sizes $S --cases row:1:off,row:5:on,mixed:5:off --modes copper,seed-compute --rounds 3 --frames ${F:-30}; done
  at head 150 spec $B --frames ${F:-30} --scenes row,mixed --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec.json
  L="$B --frames ${F:-30} --scenes mixed,clustered --n 1000,10000 --floor on --modes copper --no-edits"
  at head 150 large $L; at start9 150 large-start9 $L
elif [ $PART = s4 ]; then
  # the ninth session's race at the frame's own size (a GPU's small frames): the row of 1 and 5 and the
  # mixed scene of 5 against seed-compute in eight processes (s3's race picked the slower pipeline in 3 of 8)
  for i in 1 2 3 4 5 6 7 8; do at head 60 race-$i python3 benchmarks/fixed_cost.py --sizes $S --cases row:1:off,row:5:off,row:1:on,row:5:on,mixed:5:off --modes copper,seed-compute --rounds 3 --frames ${F:-30}; done
  at head 150 spec $B --frames ${F:-30} --scenes row,mixed --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec.json
elif [ $PART = f ]; then
  # 14: 100000 objects, now and at the session's start; then the CPU side alone on this host
  at head 150 mixed-100k $B --frames ${F:-20} --scenes mixed --n ${N:-100000} --floor on --modes copper --json $O/mixed-100k.json
  at start 150 mixed-100k-start $B --frames ${F:-20} --scenes mixed --n ${N:-100000} --floor on --modes copper
  at head 200 rc-100k $B --frames ${F:-20} --scenes row,clustered --n ${N:-100000} --floor on --modes copper --json $O/rc-100k.json
  at head 100 cpu python3 benchmarks/bench_edit_cpu.py --n 10000,${N:-100000} --reps 5 --drag 10
  at start 100 cpu-start python3 benchmarks/bench_edit_cpu.py --n 10000,${N:-100000} --reps 5 --drag 10
  # 18: the row against seed-compute, and the narrowed kinds pipeline against the kinds one (generic)
  at head 80 spec-row $B --frames ${F:-30} --scenes row --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec-row.json
  at head 120 narrow python3 benchmarks/fixed_cost.py --sizes $S --cases row:20:off,row:50:off,row:200:off,row:20:on,row:50:on,row:200:on --modes copper,copper:generic,seed-compute --rounds 5 --frames ${F:-30}
elif [ $PART = a ]; then
  # 13: the shading's cost against 4f82530 (old), interleaved with now (head)
  shade head new; shade old old; shade head new2; shade old old2
  at head 60 shading-parts python3 benchmarks/shading_parts.py --scene mixed --n 1000 --size $S --frames 100 --count
  # 18: the row against seed-compute (the fused pass), and the frame's fixed cost
  at head 90 fixed-cost python3 benchmarks/fixed_cost.py --sizes $S --cases row:1:off,row:5:off,row:20:off,row:50:off,row:1:on,row:5:on,row:20:on,row:50:on --modes copper,seed-compute,copper:split,copper:fused --rounds 5 --frames ${F:-30}
  at head 80 spec-row $B --frames ${F:-30} --scenes row --n 1,5,20,50,200 --floor off,on --modes copper,seed-compute --seed-max-n 200 --no-edits --json $O/spec-row.json
  # 15: the mesh node's frame at 200000 triangles: the session's start, now (texture), the buffer variant
  at head 300 mesh-render-200k python3 benchmarks/interleave.py --rounds 2 --per "render $S: the primitive by the kinds pipeline" $R/base $R/head $R/buffer -- benchmarks/bench_mesh_import.py --paths gpu --triangles ${TRI:-200000} --resolution ${RES:-256} --render $S --around 1000 --frames ${F:-50}
elif [ $PART = b ]; then
  # 15: the import at a million triangles and the mesh node's frame: the session's start, now (texture), the
  # buffer variant, three rounds (the first may run while the GPU clocks up)
  at head 400 mesh-render python3 benchmarks/interleave.py --rounds 3 --per "render $S: the primitive by the kinds pipeline" $R/base $R/head $R/buffer -- benchmarks/bench_mesh_import.py --paths gpu --triangles ${TRI:-1000000} --resolution ${RES:-256} --render $S --around 1000 --frames ${F:-50}
  # 14: frames and edits at 1000 and 10000 (now)
  at head 100 scale-10k $B --frames ${F:-30} --scenes mixed,clustered --n 1000,10000 --floor on --modes copper --json $O/scale-10k.json
elif [ $PART = d ]; then
  # 14: edits at 100000 with and without the GPU's shift of the grid's tail (pack head.tar at 9458b33's
  # successor, base.tar at af29796), interleaved; then the CPU side alone on the GPU machine's CPU
  E="$B --frames ${F:-20} --scenes mixed --n ${N:-100000} --floor on --modes copper"
  at base 120 edits-base $E; at head 120 edits-shift $E; at base 120 edits-base2 $E; at head 120 edits-shift2 $E
  at base 120 cpu-base python3 benchmarks/bench_edit_cpu.py --n ${N:-100000} --reps 5 --drag 10
  at head 120 cpu-shift python3 benchmarks/bench_edit_cpu.py --n ${N:-100000} --reps 5 --drag 10
else
  # 14: mixed 100000 now and at the session's start (the grid's cells), and its parts
  at head 150 mixed-100k $B --frames ${F:-20} --scenes mixed --n 100000 --floor on --modes copper --json $O/mixed-100k.json
  at base 150 mixed-100k-base $B --frames ${F:-20} --scenes mixed --n 100000 --floor on --modes copper --json $O/mixed-100k-base.json
  at head 100 parts-100k python3 benchmarks/shading_parts.py --scene mixed --n 100000 --size $S --frames 30 --count
  # 15: the mesh node's frame again, 200 frames a row (its clocks varied between rounds of b)
  at head 300 mesh-render-long python3 benchmarks/interleave.py --rounds 2 --per "render $S: the primitive by the kinds pipeline" $R/base $R/head $R/buffer -- benchmarks/bench_mesh_import.py --paths gpu --triangles ${TRI:-200000} --resolution ${RES:-256} --render $S --around 1000 --frames ${F:-200}
fi
cd $OUT && tar czf gpu3$PART.tgz gpu3$PART
