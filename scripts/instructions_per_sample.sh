#!/bin/sh
# Instructions per closed-loop sample (callgrind), the figure docs/hardening.md tracks: two soak
# runs of one scenario that differ only in length, (instructions of the long run − those of the
# short run) / (the samples between them). The set-up (robot, checks, design) cancels out.
# Usage: scripts/instructions_per_sample.sh [BUILD_DIR = build] [SCENARIO] [-- --set key=value ...]
#   BUILD_DIR holds bench/psmc_soak (a Release build: cmake --build BUILD_DIR --target psmc_soak).
#   SCENARIO defaults to the soak's own (compact4, PSMC, the default integrator).
set -eu
build=${1:-build}
scenario=${2:-}
[ $# -ge 2 ] && shift 2 || shift $#
[ "${1:-}" = "--" ] && shift
soak="$build/bench/psmc_soak"
command -v valgrind > /dev/null || { echo "instructions_per_sample: valgrind is not installed (Debian: valgrind)" >&2; exit 2; }
[ -x "$soak" ] || { echo "instructions_per_sample: no $soak (cmake --build $build --target psmc_soak)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# the soak's sample period is the scenario's T (1 ms by default): 3 s and 9 s of simulated time
count() {
  minutes=$1
  shift
  # the soak's own speed check fails under callgrind (~50x slower): its exit status is not used,
  # its value checks are
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$soak" $scenario --minutes "$minutes" "$@" \
    > "$tmp/log" 2>&1 || true
  grep -q 'checks: values PASS' "$tmp/log" && grep -q 'Collected : [0-9]' "$tmp/log" ||
    { cat "$tmp/log" >&2; echo "instructions_per_sample: the soak run failed" >&2; exit 1; }
  sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$tmp/log"
}
short_minutes=0.05
long_minutes=0.15
short=$(count $short_minutes "$@")
long=$(count $long_minutes "$@")
samples=6000
echo "instructions: $short (3 s), $long (9 s); per sample: $(( (long - short) / samples ))"
