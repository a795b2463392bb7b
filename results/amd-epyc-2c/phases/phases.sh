#!/usr/bin/env bash
# Phase timers (phase-timers.patch on the commit named below), dragon, 1 warm-up + 1 timed build
# a process; the timed build's marks (ms since sbvh::build was entered) are printed.
set -euo pipefail
B=/work/scratch-build/base
echo "# commit $(git -C /work/main rev-parse --short HEAD) + phase-timers.patch, $(date -u +%FT%TZ), $(nproc) CPUs"
for i in $(seq 1 ${1:-6}); do
  for arm in "NoOpenMP 1" "FutureParallelTopSerialBottom 2"; do
    set -- $arm
    $B/sbvh-$1 build /work/shared/scenes/dragon.glb --threads $2 --warmup 1 --json /tmp/ph.json 2>&1 >/dev/null | grep PHASE | tail -11 |
      awk -v v="$1 t$2" '{p[$2]=$3; o[NR]=$2} END{printf "%s", v; for(i=1;i<=NR;i++) printf " %s=%s", o[i], p[o[i]]; printf "\n"}'
    python3 -c "import json;j=json.load(open('/tmp/ph.json'));u=j['rep_usage'][-1];print('  build_ms', round(j['build_ms'][-1],1), 'cpu_ms', round(u['cpu_ms']), 'steal_ms', u['steal_ms'])"
  done
done
