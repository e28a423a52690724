#!/usr/bin/env bash
# Instructions per Estimator::step, counted by callgrind (stable on a noisy, shared machine).
#
#   tools/profile/callgrind.sh [DELTA_RAD] [FILTER_TYPE] [NOISE] [TIRE_MODEL]   (defaults 0.04 1 0.1 0)
#
# Runs examples/step_profile twice, with N1 and N2 steps, and prints
# (Ir(N2) - Ir(N1)) / (N2 - N1): set-up, warm-up and process start cancel out.
# The N2 run's callgrind.out is kept in target/profile/ for callgrind_annotate.
set -euo pipefail
cd "$(dirname "$0")/../.."
delta=${1:-0.04}
filter=${2:-1}
noise=${3:-0.1}
tire=${4:-0}
n1=1000
n2=6000
out=target/profile
mkdir -p "$out"
cargo build --release --example step_profile -q
bin=target/release/examples/step_profile
count() { # steps -> total instructions of the run
  local file="$out/callgrind.out.$1.$delta.$filter.$noise.$tire"
  valgrind --tool=callgrind --callgrind-out-file="$file" "$bin" "$1" "$delta" "$filter" "$noise" "$tire" >/dev/null 2>"$out/valgrind.log"
  callgrind_annotate "$file" 2>/dev/null | awk '/PROGRAM TOTALS/ && !n++ {gsub(",", "", $1); print $1}'
}
i1=$(count $n1)
i2=$(count $n2)
"$bin" 1000 "$delta" "$filter" "$noise" "$tire" | cut -c1-110
echo "delta=$delta filterType=$filter noise=$noise tireModel=$tire: $(( (i2 - i1) / (n2 - n1) )) instructions per step (Ir $n1 steps: $i1, $n2 steps: $i2)"
echo "profile: callgrind_annotate $out/callgrind.out.$n2.$delta.$filter.$noise.$tire | head -40"
