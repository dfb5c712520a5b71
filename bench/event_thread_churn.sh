#!/usr/bin/env bash
# Fast DDS 2.9's lease-check race (deploy/README.md, "Fast DDS's event thread") under churn: how
# often a node aborts when peers leave, with its event thread kept and lowered. For each way of
# WAYS (default "keep low"), for SECONDS: VICTIMS jointnet-agent processes (joints 1..VICTIMS,
# `--dds-event-thread WAY`, no plant: they only wait) stay up beside HOGS CPU-bound shell loops,
# while CHURN jointnet-pingpong --role both processes (two participants each) start, run 3000-8000
# round trips and leave, one after the other in each of CHURN slots (about 4 s each beside 2 hogs,
# longer than the 1 s lease period; without hogs they are far shorter and prove little). A victim that ends is counted (with the
# PDP.cpp assertion in its log, or otherwise) and started again.
#   bench/event_thread_churn.sh BUILD_DIR DOMAIN [SECONDS] [VICTIMS] [CHURN] [HOGS] [OUT_DIR]
# Uses domain DOMAIN only. Prints one line per way: departures, victim aborts with the assertion.
set -euo pipefail
build=${1:?build dir}; domain=${2:?domain}; seconds=${3:-300}; victims=${4:-4}; churn=${5:-3}
hogs=${6:-2}; out=${7:-$(mktemp -d /tmp/jointnet_event_thread_churn.XXXXXX)}
ways=${WAYS:-keep low}
mkdir -p "$out"
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g')" \
  "build=$build seconds=$seconds victims=$victims churn=$churn hogs=$hogs ways=[$ways] out=$out" >&2
bg=()
cleanup() {
  for p in "${bg[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 1 "$hogs"); do
  sh -c 'while :; do :; done' &
  bg+=($!)
done
for w in $ways; do
  end=$((SECONDS + seconds))
  declare -A vpid=() vlog=()
  starts=0
  start_victim() {  # start_victim J
    starts=$((starts + 1))
    vlog[$1]="$out/$w.victim$1.$starts.log"
    "$build/agents/jointnet-agent" --joint "$1" --domain "$domain" --dds-event-thread "$w" \
      --quiet 2>"${vlog[$1]}" >/dev/null &
    vpid[$1]=$!
  }
  for j in $(seq 1 "$victims"); do start_victim "$j"; done
  churners=()
  for c in $(seq 1 "$churn"); do
    (
      n=0
      while [[ $SECONDS -lt $end ]]; do
        # 3000-8000 round trips (about 4 s beside 2 hogs): longer than the 1 s lease period, so
        # that each victim's lease check of the churner has run at least once before it leaves.
        "$build/deploy/jointnet-pingpong" --role both --domain "$domain" \
          --count $((3000 + RANDOM % 5000)) --warmup 100 --quiet >/dev/null 2>&1 || true
        n=$((n + 1))
      done
      echo "$n" >"$out/$w.churn$c.count"
    ) &
    churners+=($!)
  done
  other=0  # victims that ended without the assertion (those with it are counted from the logs)
  while [[ $SECONDS -lt $end ]]; do
    for j in "${!vpid[@]}"; do
      if ! kill -0 "${vpid[$j]}" 2>/dev/null; then
        wait "${vpid[$j]}" || true
        grep -q "check_remote_participant_liveliness" "${vlog[$j]}" || other=$((other + 1))
        start_victim "$j"
      fi
    done
    sleep 0.2
  done
  for p in "${churners[@]}"; do wait "$p" || true; done
  for j in "${!vpid[@]}"; do kill "${vpid[$j]}" 2>/dev/null || true; wait "${vpid[$j]}" || true; done
  departures=0
  for c in $(seq 1 "$churn"); do departures=$((departures + $(cat "$out/$w.churn$c.count"))); done
  asserted=$(grep -l "check_remote_participant_liveliness" "$out/$w".victim*.log 2>/dev/null | wc -l || true)
  echo "SUMMARY way=$w seconds=$seconds victims=$victims pingpong_runs=$departures" \
    "(participants left: $((2 * departures))) victim_logs_with_the_assertion=$asserted" \
    "victims_ended_otherwise=$other load=$(cut -d' ' -f1 /proc/loadavg)"
  unset vpid vlog
done
echo "raw outputs: $out" >&2
