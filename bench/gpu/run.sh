#!/usr/bin/env bash
# The whole GPU check in one device call (about 6 minutes on an H100): the benchmarks behind the
# issues' speed goals first, then every test binary, the Python tests that need a GPU, the one-GPU
# placement; the whole output is kept in $OUT/run.log. Prepared by bench/gpu/prepare.sh; run on
# the GPU machine from the repository root:
#   bash .device/run.sh            (the device tool's $OUT receives the logs)
#   SECTIONS="sph contact tests" bash .device/run.sh   (some of: sizes sph contact resources
#                                  tests fem protocol placement, the default all of them; or the
#                                  shorter sph-default (the default loops only), contact-ordered;
#                                  trace: the contact bench's kernel timeline, not in the default;
#                                  cut: the paper's 1 mm cut at CUT_ROWS (default 60 120 210) rows
#                                  through the launcher, GPU on both sides, not in the default;
#                                  loops-profile: the neighbour loops under Nsight Compute,
#                                  not in the default;
#                                  before-after: bench_sph and bench_sph_contact of the build
#                                  packed with BEFORE=DIR prepare.sh against this build's, in
#                                  turn, not in the default)
set -u
SECTIONS=" ${SECTIONS:-sizes sph contact resources tests fem protocol placement} "
want() { [[ "$SECTIONS" == *" $1 "* ]]; }
OUT=${OUT:-/tmp/cosim-gpu-check}
mkdir -p "$OUT/t"
python3 -c "import tarfile; tarfile.open('.device/bundle.tar.xz').extractall('.')"
source bundle/env.sh
export COSIM_SOURCE_DIR=$PWD COSIM_BIN=$PWD/bundle/bin OMP_NUM_THREADS=2 COSIM_MESH_CACHE=$PWD/bundle/m
exec > >(tee "$OUT/run.log") 2>&1  # the whole output comes back, not only the call's tail
date -u; nvidia-smi -L
export OMP_NUM_THREADS=16
echo "== SPH (issue 5: 150k double <= 150 us, 4k <= 30 us; the solver's default loops)"
if want sizes; then
timeout 150 bench_sph --backend cuda --particles 4000,6000,150000,600000,2400000 --precision double,float --steps 500 --cpu-steps 2 --cpu-max 600000 2>&1 | grep us/step | sed 's/  */ /g'
fi
if want sph || want sph-default; then
want sizes || timeout 60 bench_sph --backend cuda --particles 4000,150000 --precision double --steps 500 --cpu-steps 0 2>&1 | grep us/step | sed 's/  */ /g'
fi
if want sph; then
timeout 60 bench_sph --backend cuda --particles 4000,150000 --precision double --steps 500 --cpu-steps 0 --variant reference 2>&1 | grep us/step | sed 's/  */ /g'
echo "-- the same default loops with checks every 20 and 50 steps (the cost of a check)"
timeout 60 bench_sph --backend cuda --particles 4000,150000 --precision double --steps 500 --cpu-steps 0 --check-interval 20 2>&1 | grep us/step | sed 's/  */ /g'
timeout 60 bench_sph --backend cuda --particles 4000,150000 --precision double --steps 500 --cpu-steps 0 --check-interval 50 2>&1 | grep us/step | sed 's/  */ /g'
fi
if want before-after && [ -d bundle/before ]; then
echo "== before and after: the SPH step at 4k and 150k, the contact in the step (bundle/before = the packed earlier build)"
for round in 1 2; do for side in before after; do
  dir=bundle/bin; [ $side = before ] && dir=bundle/before
  echo "-- $side (round $round)"
  timeout 60 $dir/bench_sph --backend cuda --particles 4000,150000 --precision double --steps 500 --cpu-steps 0 2>&1 | grep us/step | sed 's/  */ /g'
  timeout 90 $dir/bench_sph_contact --backend cuda --particles 150000,4000 --steps 300 --precision double --history in_order --exchange-us 88.6 2>&1 | grep -E "^ +[0-9]" | sed 's/  */ /g'
done; done
fi
if want contact || want contact-ordered; then
echo "== contact (issue 6: contact + exposed channel < 5% of the SPH step at 150k)"
sums=("" "--interface-sums atomic"); want contact-ordered && sums=("")
for o in "${sums[@]}"; do timeout 90 bench_sph_contact --backend cuda --particles 150000,4000 --steps 300 --precision double --history in_order --exchange-us 88.6 $o 2>&1 | grep -E "^ +[0-9]" | sed 's/  */ /g'; done
fi
if want trace; then
echo "== kernel timeline of the contact bench at 150k (bench/gpu/kernel_timeline.py)"
for o in "" "--interface-sums atomic"; do
  name=trace${o:+-atomic}
  CUDA_INJECTION64_PATH=$PWD/bundle/lib/libcosim_kernel_trace.so COSIM_KERNEL_TRACE=$OUT/$name.csv timeout 90 bench_sph_contact --backend cuda --particles 150000 --steps 300 --precision double --history in_order --exchange-us 88.6 $o 2>&1 | grep -E "^ +[0-9]|kernel_trace" | sed 's/  */ /g'
  python3 bench/gpu/kernel_timeline.py $OUT/$name.csv && xz -T0 $OUT/$name.csv
done
fi
if want resources; then
echo "== registers and stack of the neighbour loops and the contact body (cuobjdump)"
for b in bundle/bin/bench_sph bundle/lib/*.so; do [ -f "$b" ] && cuobjdump --dump-resource-usage "$b" 2>/dev/null; done | grep -A1 -E "update_positions|update_velocities|particle_contact" | grep -oE "REG:[0-9]+ STACK:[0-9]+ SHARED:[0-9]+ LOCAL:[0-9]+" | sort | uniq -c
fi
if want tests; then
echo "== tests"
export OMP_NUM_THREADS=2
for t in core_tests fem_tests fem_cli_tests sph_kernel_tests sph_physics_tests sph_backend_tests contact_tests contact_sph_tests io_tests; do
  ( timeout 150 $t > $OUT/t/$t.log 2>&1; echo "$t rc=$? $(grep -E '^\[  PASSED|^\[  FAILED  \] [0-9]' $OUT/t/$t.log | tr '\n' ' ')" ) &
done
( timeout 150 python3 tests/contact/test_coupled.py > $OUT/t/coupled.log 2>&1; echo "coupled rc=$? $(tail -1 $OUT/t/coupled.log)" ) &
( cd tests/launch && timeout 150 python3 -m unittest test_devices > $OUT/t/devices.log 2>&1; echo "devices rc=$? $(tail -1 $OUT/t/devices.log)" ) &
( timeout 150 python3 tests/reference/test_cross_check.py CrossCheck.test_gpu_against_reference > $OUT/t/cross.log 2>&1; echo "cross gpu rc=$? $(tail -1 $OUT/t/cross.log)" ) &
wait $(jobs -p)  # the test jobs only: a bare wait also waits for the tee above, forever
grep -h "^\[  FAILED" $OUT/t/*.log | head; grep -hE "^(FAIL|ERROR):" $OUT/t/*.log | head
grep -h "LoopContactRunIsTheHookRun\|relative difference" $OUT/t/contact_sph_tests.log $OUT/t/sph_backend_tests.log | sort | uniq -c | head -20
fi
export OMP_NUM_THREADS=16
if want fem; then
echo "== FEM (issue 4: explicit < 5 us, implicit < 50 us at 2,716 nodes)"
timeout 90 fem_bench --mesh-cache bundle/m --refinements 1 --solvers cg,dense --implicit-steps 400 --windows 50 2>&1 | grep -E "CN|Euler" | sed 's/  */ /g'
fi
want protocol && { echo "== protocol"; timeout 30 bench_protocol --nodes 286 2>&1 | tail -4; }
if want cut-trace; then
echo "== where the cut's GPU time goes: a kernel trace of ${TRACE_ROWS:-60} rows, ${TRACE_CUT:-0.05e-3} m of cut (bench/gpu/trace_summary.py)"
CUDA_INJECTION64_PATH=$PWD/bundle/lib/libcosim_kernel_trace.so COSIM_KERNEL_TRACE=$OUT/cut-trace-{pid}.csv PYTHONUNBUFFERED=1 \
  timeout 200 python3 bench/cut/bench_cut.py --rows ${TRACE_ROWS:-60} --cut-length ${TRACE_CUT:-0.05e-3} --backend cuda --fem gpu --out $OUT/trace-run
grep -E '"(neighbour_builds|near_list_refreshes|near_list_fallbacks|lanes_per_particle|time_per_step_s|steps)"' $OUT/trace-run/sph/summary.json | tr -d '\n'; echo
for t in $OUT/cut-trace-*.csv; do echo "-- $t"; python3 bench/gpu/trace_summary.py $t; done
rm -rf $OUT/trace-run $OUT/cut-trace-*.csv
echo "== the SPH alone at the cut's sizes (bench_sph, double)"
timeout 120 bench_sph --backend cuda --particles 14700,59400,182700 --precision double --steps 300 --cpu-steps 0 2>&1 | grep us/step | sed 's/  */ /g'
fi
if want loops-profile; then
echo "== the two neighbour loops at the cut's size under Nsight Compute (stall reasons, memory, occupancy)"
ncu=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
if [ -n "$ncu" ]; then
  timeout 240 "$ncu" --kernel-name-base demangled --kernel-name "regex:position_loop|force_loop" --launch-skip 40 --launch-count 4 \
    --section SpeedOfLight --section MemoryWorkloadAnalysis --section MemoryWorkloadAnalysis_Tables --section WarpStateStats --section Occupancy --section LaunchStats --section SchedulerStats \
    --metrics $(for r in long_scoreboard short_scoreboard wait math_pipe_throttle mio_throttle lg_throttle tex_throttle not_selected selected no_instruction dispatch_stall branch_resolving barrier; do printf "smsp__average_warps_issue_stalled_%s_per_issue_active.ratio," $r; done | sed 's/,$//') \
    bench_sph --backend cuda --particles ${PROFILE_PARTICLES:-182700} --precision double --steps 40 --cpu-steps 0 > $OUT/loops-profile.txt 2>&1
  echo "ncu rc=$?"; sed -E 's/.*(position_loop|force_loop).*/-- \1/' $OUT/loops-profile.txt | grep -E "^-- |Duration|Memory Throughput|L1/TEX Hit|L2 Hit|Achieved Occupancy|Registers Per|Stall|Warp Cycles Per Issued|Issued Warp|Eligible|DRAM Throughput|L1/TEX Cache Throughput|L2 Cache Throughput|Compute \(SM\)|issue_stalled" | sed 's/  */ /g' | cut -c1-160 | head -150
else echo "no ncu on this machine"; fi
fi
if want cut; then
echo "== the cut (issue 17: the coupled 1.44 um cut <= 150 us per step, the 1 mm cut under 10 minutes)"
export PYTHONUNBUFFERED=1
for rows in ${CUT_ROWS:-60 120 210}; do
  run=$OUT/cut-$rows
  timeout ${CUT_TIMEOUT:-500} python3 bench/cut/bench_cut.py --rows $rows --cut-length ${CUT_LENGTH:-1e-3} --backend cuda --fem gpu --out $run
  grep -E "^cut of|^  |plots" $run/launcher.log
  # Back: the CSVs, summaries, plots and scene; the last frame where it fits (16 MiB a file).
  last=$(ls $run/sph/particles_0*.vtu 2>/dev/null | tail -1)
  (cd $OUT && tar -cJf cut-$rows.tar.xz --exclude='*.vtu' --exclude='*.pvd' cut-$rows)
  [ -n "$last" ] && xz -T0 -c "$last" > $OUT/cut-$rows-last-frame.vtu.xz
  [ -f $OUT/cut-$rows-last-frame.vtu.xz ] && [ $(stat -c %s $OUT/cut-$rows-last-frame.vtu.xz) -gt 16000000 ] && rm $OUT/cut-$rows-last-frame.vtu.xz
  rm -rf $run
done
fi
if want placement; then
echo "== placement (one GPU)"
timeout 100 python3 bench/placement/placement.py --end 1.5e-3 --repeat-shared --scene-dir bundle/placement-scenes --bin bundle/bin --out $OUT/placement 2>&1 | tail -10
fi
cd $OUT && tar -czf tests.tar.gz t placement 2>/dev/null; rm -rf t placement; date -u
