#!/usr/bin/env bash
# A cut longer than one device call (10 minutes) on the GPU machine: `start` launches it in a
# session of its own (it outlives the call while the machine stays held), `wait` waits for it
# (up to WAIT_S seconds) and packs its results into $OUT like run.sh's cut section.
# usage (from the repository root there, after run.sh has unpacked the bundle):
#   ROWS=210 CUT_LENGTH=1e-3 bash bench/gpu/cut_background.sh start
#   WAIT_S=560 bash bench/gpu/cut_background.sh wait
set -u
source bundle/env.sh
export COSIM_SOURCE_DIR=$PWD COSIM_BIN=$PWD/bundle/bin COSIM_MESH_CACHE=$PWD/bundle/m OMP_NUM_THREADS=16
run=/tmp/cosim-cut-background
case "${1:-}" in
  start)
    rm -rf $run && mkdir -p $run
    setsid nohup env PYTHONUNBUFFERED=1 python3 bench/cut/bench_cut.py --rows ${ROWS:-210} \
      --cut-length ${CUT_LENGTH:-1e-3} --backend cuda --fem gpu --out $run/cut > $run/bench.log 2>&1 < /dev/null &
    echo "started the cut (rows ${ROWS:-210}, ${CUT_LENGTH:-1e-3} m) in the background: $run"
    ;;
  wait)
    end=$((SECONDS + ${WAIT_S:-560}))
    while pgrep -f bench_cut.py > /dev/null && [ $SECONDS -lt $end ]; do sleep 5; done
    tail -3 $run/cut/sph.log 2>/dev/null | cut -c1-200
    cat $run/bench.log
    grep -E "^cut of|^  |plots" $run/cut/launcher.log 2>/dev/null
    if [ -f $run/cut/sph/summary.json ]; then
      last=$(ls $run/cut/sph/particles_0*.vtu 2>/dev/null | tail -1)
      (cd $run && tar -cJf ${OUT:-/tmp}/cut-background.tar.xz --exclude='*.vtu' --exclude='*.pvd' cut)
      [ -n "$last" ] && xz -T0 -c "$last" > ${OUT:-/tmp}/cut-background-last-frame.vtu.xz
      [ -f ${OUT:-/tmp}/cut-background-last-frame.vtu.xz ] && [ $(stat -c %s ${OUT:-/tmp}/cut-background-last-frame.vtu.xz) -gt 16000000 ] && rm ${OUT:-/tmp}/cut-background-last-frame.vtu.xz
    fi
    pgrep -f bench_cut.py > /dev/null && echo "the cut is still running"
    ;;
  *) echo "usage: cut_background.sh start|wait" >&2; exit 2 ;;
esac
