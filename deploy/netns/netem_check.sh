#!/usr/bin/env bash
# Kernel delay/jitter/loss on a veth link between two network namespaces (netem), where the
# kernel has it; the user-space alternative is the impairment shim (--impair, deploy/README.md).
#
#   deploy/netns/netem_check.sh [--delay 5ms] [--jitter 1ms] [--loss 0%] [--keep]
#
# As root: creates namespaces jn-a-PID and jn-b-PID joined by a veth pair addressed from the
# benchmarking range 198.18.0.0/15 (198.18.0.1/30 and 198.18.0.2/30, inside the namespaces only:
# nothing is added to the host's own interfaces or routes), adds `tc qdisc ... root netem delay
# D J loss L` on both ends, and checks with ping that the round trip grew by about 2 D. Everything
# it created is removed on exit (also on error or Ctrl-C) unless --keep is given (then it prints
# the names; remove them with `ip netns del`).
#
# Exit codes: 0 netem works (the measured RTT is printed); 77 skipped, with the reason on a line
# starting "SKIPPED:" (not root, no ip/tc/ping, namespaces not allowed, or the kernel has no
# netem: "Error: Specified qdisc kind is unknown." / "unknown qdisc"); 1 netem is there but the
# measured delay is not what was asked; 2 bad arguments.
#
# Not done yet: running the jointnet nodes across the two namespaces. That needs a separate DDS
# profile used only inside them (UDPv4 whitelisted to 198.18.0.1/198.18.0.2, unicast peers there),
# never the default; where netem is missing (this machine) there is nothing to run it on.
set -uo pipefail
delay=5ms; jitter=0ms; loss=0%; keep=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --delay) delay=${2:?}; shift 2 ;;
    --jitter) jitter=${2:?}; shift 2 ;;
    --loss) loss=${2:?}; shift 2 ;;
    --keep) keep=1; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "netem_check.sh: unknown argument '$1' (expected --delay, --jitter, --loss, --keep)" >&2; exit 2 ;;
  esac
done
for v in "$delay" "$jitter"; do
  [[ "$v" =~ ^[0-9]+(\.[0-9]+)?(us|ms|s)$ ]] || { echo "netem_check.sh: '$v': expected a duration like 5ms" >&2; exit 2; }
done
[[ "$loss" =~ ^[0-9]+(\.[0-9]+)?%$ ]] || { echo "netem_check.sh: --loss '$loss': expected a percentage like 1%" >&2; exit 2; }

skip() { echo "SKIPPED: $*"; exit 77; }
[[ $(id -u) -eq 0 ]] || skip "needs root (network namespaces and qdiscs); running as uid $(id -u)"
for tool in ip tc; do command -v "$tool" >/dev/null || skip "'$tool' is not installed (iproute2)"; done

a="jn-a-$$"; b="jn-b-$$"; va="jnva$$"; vb="jnvb$$"
va=${va:0:15}; vb=${vb:0:15}
created=()
cleanup() {
  [[ $keep -eq 1 ]] && { echo "kept: namespaces ${created[*]:-none} (remove with: ip netns del NAME)"; return; }
  for ns in "${created[@]}"; do ip netns del "$ns" 2>/dev/null; done  # the veth pair goes with them
}
trap cleanup EXIT
trap 'exit 130' INT TERM

err=$(ip netns add "$a" 2>&1) || skip "cannot create a network namespace: $err"
created+=("$a")
err=$(ip netns add "$b" 2>&1) || skip "cannot create a network namespace: $err"
created+=("$b")
err=$(ip link add "$va" netns "$a" type veth peer name "$vb" netns "$b" 2>&1) || skip "cannot create a veth pair: $err"
ip -n "$a" addr add 198.18.0.1/30 dev "$va" && ip -n "$b" addr add 198.18.0.2/30 dev "$vb" &&
  ip -n "$a" link set lo up && ip -n "$b" link set lo up &&
  ip -n "$a" link set "$va" up && ip -n "$b" link set "$vb" up || skip "cannot address/raise the veth pair"

rtt_ms() {  # average RTT (ms) of 10 pings from a to b
  ip netns exec "$a" ping -q -c 10 -i 0.05 -W 2 198.18.0.2 2>/dev/null |
    sed -n 's|.*= [0-9.]*/\([0-9.]*\)/.*|\1|p'
}
jit=(); [[ "$jitter" != 0ms ]] && jit=("$jitter")
for side in "$a:$va" "$b:$vb"; do
  ns=${side%%:*}; dev=${side##*:}
  if ! err=$(ip netns exec "$ns" tc qdisc add dev "$dev" root netem delay "$delay" "${jit[@]}" loss "$loss" 2>&1); then
    skip "the kernel has no netem qdisc (tc qdisc add dev $dev root netem delay $delay: ${err//$'\n'/ }); use the user-space shim instead: --impair delay=$delay (deploy/README.md)"
  fi
done
command -v ping >/dev/null || skip "netem was added on $va/$vb, but 'ping' (iputils-ping) is missing to measure it"
with=$(rtt_ms); base=0
echo "netem on $va/$vb (198.18.0.1 <-> 198.18.0.2): delay $delay jitter $jitter loss $loss each way; RTT ${with:-none} ms with netem"
want=$(awk -v d="$delay" 'BEGIN{x=d+0; if (d ~ /us$/) x/=1000; else if (d ~ /[^m]s$/) x*=1000; print 2*x}')
awk -v w="$with" -v b="$base" -v want="$want" 'BEGIN{exit !(w != "" && w - b >= 0.8*want && w - b <= 1.5*want + 2)}' ||
  { echo "netem_check.sh: RTT grew by $(awk -v w="${with:-0}" -v b="$base" 'BEGIN{print w-b}') ms, expected about $want ms"; exit 1; }
echo "OK: the RTT grew by about 2 x $delay as asked"
exit 0
