#!/usr/bin/env bash
# The step cost of this checkout against a baseline, side by side in one run.
#
#   tools/profile/step_cost_vs_baseline.sh BASELINE [CURRENT_FMU]
#
# BASELINE: an .fmu, or a commit (built in a temporary git worktree with its own target dir,
# target/baseline-build). CURRENT_FMU: default dist/RoadAdhesionEstimator.fmu, built by
# `make fmu` first. Runs `cargo bench --bench step_cost_vs_baseline` on both unzipped FMUs
# (interleaved batches, wall and thread CPU, benches/step_cost_vs_baseline.rs), then counts
# instructions per step of each with callgrind (RAE_BENCH_COUNT; unaffected by the load).
# RAE_BENCH_ROUNDS sets the bench's rounds (default 200); RAE_NO_CALLGRIND=1 skips the count.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
base=${1:?usage: $0 BASELINE_FMU_OR_COMMIT [CURRENT_FMU]}
current=${2:-}
work=$(mktemp -d -t rae-step-cost.XXXXXX)
cleanup() {
  if [ -n "${tree:-}" ]; then git worktree remove --force "$tree" >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

if [ -f "$base" ]; then
  base_fmu=$(realpath "$base")
else
  tree="$work/tree"
  git worktree add --detach "$tree" "$base" >/dev/null
  (cd "$tree" && CARGO_TARGET_DIR="$root/target/baseline-build" cargo run --release -q -p build-fmu -- \
    --out "$work/baseline.fmu" --platforms linux64 >/dev/null)
  base_fmu="$work/baseline.fmu"
fi
if [ -z "$current" ]; then
  make -s fmu >/dev/null
  current=dist/RoadAdhesionEstimator.fmu
fi
mkdir -p "$work/baseline" "$work/current"
unzip -q "$base_fmu" -d "$work/baseline"
unzip -q "$current" -d "$work/current"
export RAE_BENCH_BASELINE="$work/baseline" RAE_BENCH_CURRENT="$work/current"
echo "baseline: $base ($base_fmu); current: $current; load average $(cut -d' ' -f1-3 /proc/loadavg)"
cargo bench -q --bench step_cost_vs_baseline 2>/dev/null | grep -v '^$'

if [ "${RAE_NO_CALLGRIND:-0}" = 1 ]; then exit 0; fi
bin=$(ls -t target/release/deps/step_cost_vs_baseline-* | grep -v '\.d$' | head -1)
count() { # label case steps -> instructions of the whole run
  RAE_BENCH_COUNT="$1:$2:$3" valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" "$bin" \
    >/dev/null 2>"$work/valgrind.log"
  callgrind_annotate "$work/cg.out" 2>/dev/null | awk '/PROGRAM TOTALS/ && !n++ {gsub(",", "", $1); print $1}'
}
for case in aukf rack; do
  line="$case instructions per step (setReal + fmi2DoStep + getReal, callgrind):"
  declare -A per
  for label in baseline current; do
    i1=$(count "$label" "$case" 1000)
    i2=$(count "$label" "$case" 6000)
    per[$label]=$(( (i2 - i1) / 5000 ))
    line="$line $label ${per[$label]}"
  done
  echo "$line, current / baseline $(awk -v c="${per[current]}" -v b="${per[baseline]}" 'BEGIN {printf "%.3f", c / b}')"
done
