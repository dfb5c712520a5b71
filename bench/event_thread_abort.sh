#!/usr/bin/env bash
# How often a node aborts in Fast DDS 2.9's lease-check race (deploy/README.md, "Fast DDS's event
# thread"), with the event thread kept and lowered. Each round, for each way of WAYS (default
# "keep low"), runs three lockstep runs at once, as DesignerCli.LinkIntegratorReachesOneMilli-
# radianInLockstep does (the paper experiment, the paper experiment with the link integrator, an
# 8 s structured-H2 step), beside HOGS CPU-bound shell loops, and counts the runs in which a node
# aborted with the PDP.cpp assertion (`check_remote_participant_liveliness`).
#   bench/event_thread_abort.sh BUILD_DIR DOMAIN [ROUNDS] [HOGS] [OUT_DIR]
# Uses domains DOMAIN..DOMAIN+2. Prints one line per round and way, then the totals per way.
set -euo pipefail
build=${1:?build dir}; domain=${2:?domain}; rounds=${3:-8}; hogs=${4:-2}
out=${5:-$(mktemp -d /tmp/jointnet_event_thread_abort.XXXXXX)}
ways=${WAYS:-keep low}
mkdir -p "$out"
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g')" \
  "build=$build rounds=$rounds hogs=$hogs ways=[$ways] out=$out" >&2
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
for _ in $(seq 1 "$hogs"); do
  sh -c 'while :; do :; done' &
  pids+=($!)
done
link="--design-set integrator_on=link_position"
declare -A runs aborted
for w in $ways; do runs[$w]=0; aborted[$w]=0; done
for r in $(seq 1 "$rounds"); do
  for w in $ways; do
    dir="$out/r$r.$w"
    mkdir -p "$dir"
    i=0
    for args in "--experiment paper" "--experiment paper $link" \
      "--experiment step --duration 8 --design-method structured-h2 $link"; do
      # shellcheck disable=SC2086
      "$build/deploy/jointnet" run --mode lockstep --no-plots --quiet --domain $((domain + i)) \
        --dds-event-thread "$w" $args --out "$dir/run$i" >"$dir/run$i.txt" 2>&1 &
      i=$((i + 1))
    done
    wait_failed=0
    for job in $(jobs -pr); do
      [[ " ${pids[*]} " == *" $job "* ]] && continue
      wait "$job" || wait_failed=$((wait_failed + 1))
    done
    n=$( (grep -l "check_remote_participant_liveliness" "$dir"/run*.txt 2>/dev/null || true) | wc -l)
    runs[$w]=$((runs[$w] + 3)); aborted[$w]=$((aborted[$w] + n))
    echo "round $r way $w: runs failed $wait_failed of 3, with the PDP assertion $n" \
      "(load $(cut -d' ' -f1 /proc/loadavg))"
  done
done
for w in $ways; do
  echo "SUMMARY way=$w runs=${runs[$w]} aborted=${aborted[$w]} rounds=$rounds hogs=$hogs"
done
echo "raw outputs: $out" >&2
