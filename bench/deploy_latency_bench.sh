#!/usr/bin/env bash
# Latency across the deployment boundary (issue 11): `jointnet bench latency` on loopback (UDP,
# profile udp_only), on the netns placement and on the containers placement, ROUNDS interleaved
# rounds (loopback, netns, containers, loopback, ...) of DURATION s each, every row beside its
# own same-run ping-pong floor between the same two namespaces / Pods; then one Markdown table of
# the medians over the rounds (the bench/RESULTS.md "Across the deployment boundary" rows).
#   bench/deploy_latency_bench.sh BUILD_DIR [DURATION_S (10)] [ROUNDS (3)] [OUT_DIR] [IMAGE]
# Root; the containers rows need podman and the image (IMAGE, default localhost/jointnet:latest,
# `make image`). Domains: 44 loopback, 45 netns, 88 containers. Every deployment is brought up
# and down by each run. Outputs (latency.json, logs) under OUT_DIR/<placement>_<round>.
# BENCH_LOCK=FILE: each run holds `flock FILE` (a lock shared with other DDS runs on the machine).
# BENCH_ARGS="...": more options for every run, e.g. BENCH_ARGS="--rt-priority 80" (SCHED_FIFO;
# refused inside this machine's containers, bench/RESULTS.md says why).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/.." && pwd)
build=$(cd "${1:?build dir}" && pwd); dur=${2:-10}; rounds=${3:-3}
out=${4:-$(mktemp -d /tmp/jointnet_deploy_latency.XXXXXX)}
image=${5:-localhost/jointnet:latest}
export CONTAINERS_CONF="$src/deploy/containers/containers.conf"
mkdir -p "$out"
# The shipped containers placement with the image and the manifest's absolute path.
sed -e "s|^image: .*|image: $image|" -e "s|^manifest: .*|manifest: $src/deploy/k8s/jointnet.yaml|" \
  "$src/deploy/placements/containers.yaml" >"$out/containers.yaml"
echo "# $(date -u +%FT%TZ) nproc=$(nproc) $(lscpu | grep 'Model name' | sed 's/  */ /g') build=$build duration=${dur}s rounds=$rounds image=$image out=$out args=${BENCH_ARGS:-}" >&2
jn="$build/deploy/jointnet"
for r in $(seq 1 "$rounds"); do
  for p in loopback netns containers; do
    d="$out/${p}_$r"
    case $p in
      loopback) args=(--transport udp --domain 44) ;;
      netns) args=(--deploy "$src/deploy/placements/netns.yaml" --domain 45) ;;
      containers) args=(--deploy "$out/containers.yaml" --domain 88) ;;
    esac
    echo "## $p round $r: load before $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$d.load" >&2
    lock=(); [ -z "${BENCH_LOCK:-}" ] || lock=(flock "$BENCH_LOCK")
    # shellcheck disable=SC2086
    "${lock[@]}" "$jn" bench latency "${args[@]}" ${BENCH_ARGS:-} --duration "$dur" --out "$d" --no-plots --quiet >"$d.txt" 2>&1 ||
      echo "FAILED: $p round $r (see $d.txt)" >&2
    echo "load after $(cut -d' ' -f1-3 /proc/loadavg)" >>"$d.load"
  done
done
/usr/bin/python3 - "$out" "$rounds" <<'PY'
import json, os, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
def med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")
print("| placement | runs | loop p50 | loop p99 | ping-pong p50 (p99) | loop/floor p50 | vs loopback loop p50 "
      "| missed ticks | load (1 min) |")
print("|---|---|---|---|---|---|---|---|---|")
rows = {}
for p in ("loopback", "netns", "containers"):
    js, loads = [], []
    for r in range(1, rounds + 1):
        d = f"{out}/{p}_{r}"
        try:
            js.append(json.load(open(f"{d}/latency.json")))
        except Exception:
            continue
        w = open(f"{d}.load").read().split()
        loads += [float(w[w.index("before") + 1]), float(w[w.index("after") + 1])]
    if not js:
        print(f"| {p} | 0 | FAILED: see {out}/{p}_*.txt |")
        continue
    L = lambda k: med([j["analysis"]["all_joints"]["loop_us"][k] for j in js])
    pp = lambda k: med([j["pingpong"]["rtt_us"][k] for j in js])
    ratio = med([j["loop_over_floor_p50"] for j in js])
    missed = med([j["analysis"]["missed_ticks"] for j in js])
    rows[p] = L("p50")
    vs = L("p50") / rows["loopback"] if "loopback" in rows else float("nan")
    print(f"| {p} | {len(js)} | {L('p50'):.0f} | {L('p99'):.0f} | {pp('p50'):.0f} ({pp('p99'):.0f}) "
          f"| **{ratio:.2f}** (goal ≤ 1.3: {'met' if ratio <= 1.3 else 'not met'}) | {vs:.2f} "
          f"| {missed:.0f} | {min(loads):.1f}-{max(loads):.1f} |")
PY
