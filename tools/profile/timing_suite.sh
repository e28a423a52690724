#!/usr/bin/env bash
# Every wall-clock figure of docs/benchmarks.md in one run, logged with the machine load.
#
#   tools/profile/timing_suite.sh   (needs `make venv` and `make fmu`; ~10 min)
#
# Output: target/profile/timing.log. Wall-clock medians on a shared machine depend on the
# other jobs: the log records `uptime` before and after each part; the instruction counts
# (tools/profile/callgrind.sh, scaling_instructions.sh) are the load-independent figures.
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p target/profile
log=target/profile/timing.log
: > "$log"
part() { echo "== $1 ($(date -u +%H:%M:%S) UTC, load: $(cut -d' ' -f1-3 /proc/loadavg))" | tee -a "$log"; }
part "criterion: cargo bench --bench estimator"
cargo bench --bench estimator 2>/dev/null | grep -E "time:" | tee -a "$log"
part "scaling: cargo run --release --example scaling -- 5 5"
cargo run --release -q --example scaling -- 5 5 2>/dev/null | tee -a "$log"
part "peer: .venv/bin/python examples/peer_ukf_filterpy.py --repeats 5"
.venv/bin/python examples/peer_ukf_filterpy.py --repeats 5 | tee -a "$log"
part "fmpy: .venv/bin/python tools/profile/fmpy_scenario_time.py --repeats 3"
.venv/bin/python tools/profile/fmpy_scenario_time.py --repeats 3 | tee -a "$log"
part "done"
