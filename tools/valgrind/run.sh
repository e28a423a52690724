#!/usr/bin/env bash
# Valgrind memcheck over N instantiate/step/serialize/free cycles of the packaged FMU
# (issue 5). Passes with 0 bytes definitely lost and 0 memcheck errors.
#   usage: tools/valgrind/run.sh [FMU] [CYCLES]     (defaults: dist/RoadAdhesionEstimator.fmu 1000)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
fmu="$(realpath "${1:-$here/../../dist/RoadAdhesionEstimator.fmu}")"
cycles="${2:-1000}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
(cd "$work" && unzip -q "$fmu")
guid="$(grep -o 'guid="[^"]*"' "$work/modelDescription.xml" | head -1 | cut -d'"' -f2)"
gcc -O1 -g -Wall -Wextra -o "$work/driver" "$here/driver.c" -ldl -lm
# Rust's std keeps a few process-lifetime allocations ("still reachable"); only
# definitely/indirectly lost blocks and invalid accesses count as errors.
valgrind --quiet --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
  --error-exitcode=99 --log-file="$work/memcheck.log" \
  "$work/driver" "$work/binaries/linux64/RoadAdhesionEstimator.so" "file://$work/resources" "$guid" "$cycles" \
  || { cat "$work/memcheck.log"; exit 1; }
cat "$work/memcheck.log"
# --quiet prints nothing on success; say what passed.
echo "memcheck: $cycles cycles, 0 errors, 0 bytes definitely or indirectly lost"
