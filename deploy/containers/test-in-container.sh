#!/usr/bin/env bash
# `make test-in-container`: the whole test suite (`make test`) in a Debian 12 container, from a
# clean clone of this repository's HEAD commit (uncommitted changes are not in it).
#
#   deploy/containers/test-in-container.sh [--base-image IMG] [--rebuild-base] [--jobs N]
#                                          [--lock FILE] [--out DIR] [--mirror URL]
#                                          [--build-nice N] [--test-nice N]
#
# 1. The base image (default localhost/jointnet-test-base:bookworm; made once, then reused,
#    --rebuild-base makes it again): a Debian 12 root file system made by mmdebstrap from Debian's
#    own archive (--mirror, default http://deb.debian.org/debian, and its security archive) with
#    every package of deploy/install-deps.sh (--list), imported with `podman import`. No registry.
# 2. `git clone` of HEAD into OUT/src.
# 3. `make build` in a container of that image, then `make test` (which then only runs ctest).
#    The container has its own network namespace with nothing but loopback (--network none) and
#    its own /dev/shm, so its DDS participants never meet the host's; it runs unprivileged (the
#    tests that need network namespaces or podman skip, with the reason). --lock FILE: the test
#    phase holds `flock FILE` (e.g. a lock shared with other test runs on the same machine).
#    Packages install-deps.sh lists that an older base image lacks are added to it as one layer
#    (apt-get download on this host, dpkg -i offline in the container; not a rebuild).
# The build runs under nice 19 (--build-nice N) so that it yields to the machine's other work;
# the test phase runs at normal priority (--test-nice N): its realtime tests and wall-time
# limits starve beside any normal-priority process when niced (a niced run beside a build had a
# 3 s design hit its 60 s limit). Logs and the wall times: OUT/build.log, OUT/test.log,
# OUT/timings.txt (default OUT: a new /tmp/jointnet-test-in-container.XXXXXX). The container is
# removed at the end, also on failure or Ctrl-C; the base image is kept for the next run
# (`podman rmi IMG` removes it). Needs root (mmdebstrap's root mode, rootful podman), mmdebstrap,
# podman and runc (deploy/install-deps.sh). Exit status: that of the failing step, or 0.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
export CONTAINERS_CONF="$here/containers.conf"

base=localhost/jointnet-test-base:bookworm
rebuild=0
jobs=$(nproc)
lock=""
out=""
build_nice=19
test_nice=0
mirror=http://deb.debian.org/debian
security=http://deb.debian.org/debian-security
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d;s/^# \{0,1\}//' >&2; exit "$1"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --base-image) base=${2:?--base-image needs a value}; shift 2 ;;
    --rebuild-base) rebuild=1; shift ;;
    --jobs) jobs=${2:?--jobs needs a value}; shift 2 ;;
    --lock) lock=${2:?--lock needs a value}; shift 2 ;;
    --out) out=${2:?--out needs a value}; shift 2 ;;
    --mirror) mirror=${2:?--mirror needs a value}; shift 2 ;;
    --build-nice) build_nice=${2:?--build-nice needs a value}; shift 2 ;;
    --test-nice) test_nice=${2:?--test-nice needs a value}; shift 2 ;;
    -h|--help) usage 0 ;;
    *) echo "test-in-container: unknown option '$1'" >&2; usage 64 ;;
  esac
done
case "$jobs" in ''|*[!0-9]*|0) echo "test-in-container: --jobs '$jobs': expected a positive integer" >&2; exit 64 ;; esac
for v in "$build_nice" "$test_nice"; do
  case "$v" in ''|*[!0-9]*) echo "test-in-container: niceness '$v': expected 0..19" >&2; exit 64 ;; esac
  [ "$v" -le 19 ] || { echo "test-in-container: niceness '$v': expected 0..19" >&2; exit 64; }
done
if [ -n "$lock" ] && ! : >>"$lock"; then
  echo "test-in-container: --lock '$lock': cannot open the lock file" >&2; exit 1
fi
for tool in podman mmdebstrap git; do
  command -v "$tool" >/dev/null || { echo "test-in-container: $tool not found (deploy/install-deps.sh)" >&2; exit 1; }
done
[ "$(id -u)" -eq 0 ] || { echo "test-in-container: needs root (mmdebstrap's root mode, rootful podman)" >&2; exit 1; }

if [ -z "$out" ]; then out=$(mktemp -d /tmp/jointnet-test-in-container.XXXXXX); fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
name="jointnet-test-in-container-$$"
cleanup() { podman rm -f --ignore "$name" >/dev/null 2>&1 || true; rm -f "$out/base.tar"; }
trap cleanup EXIT
trap 'exit 130' INT TERM

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.0f", b - a }'; }
timings="$out/timings.txt"
{
  echo "commit $(git -C "$src" rev-parse HEAD)"
  echo "started $(date -u +%FT%TZ) nproc $(nproc) jobs $jobs build_nice $build_nice test_nice $test_nice load $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$timings"
t_all=$(now)

# 1. The base image.
if [ "$rebuild" -eq 1 ] || ! podman image exists "$base"; then
  t=$(now)
  pkgs=$(bash "$src/deploy/install-deps.sh" --list | paste -sd, -)
  echo "test-in-container: mmdebstrap bookworm with: $pkgs"
  nice -n 19 mmdebstrap --mode=root --variant=apt --include="$pkgs" bookworm "$out/base.tar" \
    "deb $mirror bookworm main" "deb $mirror bookworm-updates main" \
    "deb $security bookworm-security main" >"$out/mmdebstrap.log" 2>&1 ||
    { echo "test-in-container: mmdebstrap failed (log: $out/mmdebstrap.log)" >&2; tail -20 "$out/mmdebstrap.log" >&2; exit 1; }
  podman import --quiet --change 'CMD ["/bin/bash"]' "$out/base.tar" "$base" >/dev/null
  rm -f "$out/base.tar"
  echo "base_image_s $(elapsed "$t" "$(now)") ($base, $(podman image inspect --format '{{.Size}}' "$base") bytes)" >>"$timings"
else
  echo "base_image_s 0 (reused $base)" >>"$timings"
fi

# 1b. Packages install-deps.sh lists now but the base image lacks (it was made before they were
# added): their .debs and those of their missing dependencies, resolved and downloaded on this
# host by apt (Debian's archive, the host's own sources), installed offline into one new layer
# committed under the same name. The base is not made again.
pkgs=$(bash "$src/deploy/install-deps.sh" --list | paste -sd' ' -)
missing_in_base() {  # the packages of "$@" not installed in the base image
  podman run --rm --network none "$base" sh -c \
    'for p; do dpkg-query -W -f="\${db:Status-Status}" "$p" 2>/dev/null | grep -q "^installed" || echo "$p"; done' \
    sh "$@"
}
# shellcheck disable=SC2086
lacking=$(missing_in_base $pkgs | paste -sd' ' -)
if [ -n "$lacking" ]; then
  t=$(now)
  # shellcheck disable=SC2086
  closure=$(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
    --no-replaces --no-enhances $lacking | grep -v '^ ' | grep -v '<' | sort -u)
  # shellcheck disable=SC2086
  wanted=$(missing_in_base $closure | paste -sd' ' -)
  debs="$out/debs"
  rm -rf "$debs"; mkdir -p "$debs"
  # shellcheck disable=SC2086
  (cd "$debs" && apt-get download $wanted >"$out/debs.log" 2>&1) ||
    { echo "test-in-container: apt-get download $wanted failed (log: $out/debs.log)" >&2; exit 1; }
  layer="$name-layer"
  podman run --name "$layer" --network none -v "$debs:/debs:ro" "$base" \
    sh -c 'dpkg -i /debs/*.deb && apt-get clean' >>"$out/debs.log" 2>&1 ||
    { podman rm -f --ignore "$layer" >/dev/null; echo "test-in-container: dpkg -i failed (log: $out/debs.log)" >&2; exit 1; }
  podman commit --quiet "$layer" "$base" >/dev/null
  podman rm -f --ignore "$layer" >/dev/null
  rm -rf "$debs"
  echo "base_layer_s $(elapsed "$t" "$(now)") (added to $base: $wanted)" >>"$timings"
fi

# 2. A clean clone of HEAD.
rm -rf "$out/src"
git clone --quiet --no-local --no-checkout "$src" "$out/src"
git -C "$out/src" checkout --quiet --detach "$(git -C "$src" rev-parse HEAD)"

# 3. make build, then make test, in the container.
in_container() {  # in_container NICE LOG CMD...: one container run of CMD in the clone, logged
  local niceness=$1 log=$2; shift 2
  nice -n "$niceness" podman run --rm --name "$name" --network none --ulimit host --shm-size 2g \
    -v "$out/src:/src" -w /src "$base" nice -n "$niceness" "$@" >"$log" 2>&1
}
t=$(now)
in_container "$build_nice" "$out/build.log" make build JOBS="$jobs" ||
  { echo "test-in-container: make build failed (log: $out/build.log)" >&2; tail -30 "$out/build.log" >&2; exit 1; }
echo "build_s $(elapsed "$t" "$(now)")" >>"$timings"

t=$(now)
status=0
if [ -n "$lock" ]; then
  (
    flock 9
    echo "test_lock_wait_s $(elapsed "$t" "$(now)")" >>"$timings"
    in_container "$test_nice" "$out/test.log" make test JOBS="$jobs"
  ) 9>>"$lock" || status=$?
else
  in_container "$test_nice" "$out/test.log" make test JOBS="$jobs" || status=$?
fi
echo "test_s $(elapsed "$t" "$(now)") (exit $status)" >>"$timings"
echo "total_s $(elapsed "$t_all" "$(now)") finished $(date -u +%FT%TZ) load $(cut -d' ' -f1-3 /proc/loadavg)" >>"$timings"
grep -E 'tests passed|tests failed|Total Test time' "$out/test.log" >>"$timings" || true
cat "$timings"
echo "test-in-container: logs in $out"
exit "$status"
