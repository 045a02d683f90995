#!/usr/bin/env bash
# The plant FMU driven by fmpy: cost per step. Packages the FMU and uses the test venv.
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(scripts/python-env.sh)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build -q --release && target/release/esaa fmu --out "$work/esaa_plant.fmu"
"$python" bench/fmu_fmpy.py "$work/esaa_plant.fmu"
