#!/usr/bin/env bash
# The controller FMU's step inside libcosim and ECOS (plant FMU + controller FMU, local and
# remote mode) beside esaa's own master's lockstep step, all against one controller service
# (capacity 1, as esaa run's own child), rounds alternated; medians in us per step.
# Usage: bench/controller_fmu.sh [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(scripts/python-env.sh)
cargo build -q --release
"$python" bench/controller_fmu.py "${1:-5}"
