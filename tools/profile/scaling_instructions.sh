#!/usr/bin/env bash
# Instructions per simulated second of the FMU (setReal all inputs + fmi2DoStep + getReal
# all Real outputs per communication step) against the communication step h, counted by
# callgrind: load-independent, so linearity can be read off exactly.
#
#   tools/profile/scaling_instructions.sh [SIM_SECONDS]   (default 2)
#
# For each h: Ir(run SIM_SECONDS) - Ir(run 0 s), divided by SIM_SECONDS (instantiation,
# table loading and the observer design cancel). Columns: default internalStepSize (1 ms)
# and internalStepSize = h (allowed for 0.1-10 ms).
set -euo pipefail
cd "$(dirname "$0")/../.."
sim=${1:-2}
cargo build --release --example scaling -q
bin=target/release/examples/scaling
count() { # h internal seconds -> instructions
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" one "$1" "$2" "$3" 2>&1 >/dev/null \
    | awk '/Collected/ {print $4}'
}
printf "%8s %10s %24s %24s %14s\n" "h [ms]" "calls/s" "Ir/sim s (internal 1ms)" "Ir/sim s (internal=h)" "Ir per call"
for h in 0.0001 0.0002 0.0005 0.001 0.002 0.005 0.01 0.02 0.05; do
  base=$(count "$h" 0 0)
  fixed=$(( ($(count "$h" 0 "$sim") - base) / sim ))
  if awk "BEGIN {exit !($h <= 0.01)}"; then
    base_f=$(count "$h" "$h" 0)
    follow=$(( ($(count "$h" "$h" "$sim") - base_f) / sim ))
  else
    follow="n/a"
  fi
  calls=$(awk "BEGIN {printf \"%d\", 1/$h + 0.5}")
  printf "%8s %10s %24s %24s %14s\n" "$(awk "BEGIN {print $h*1000}")" "$calls" "$fixed" "$follow" "$(( fixed / calls ))"
done
