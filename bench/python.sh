#!/usr/bin/env bash
# esaa's CARE, tracker and Phase 1 called from Python, beside scipy and slycot, in one run
# (bench/python.py). Builds the wheel from the release build (scripts/wheel.sh) and installs it
# into the bench venv. Usage: bench/python.sh [--care n ...] [--phase1 n ...]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/venv.sh
source bench/venv.sh
cargo build -q --release
wheel=$(scripts/wheel.sh "$(scripts/python-env.sh)")
"$venv/bin/python" -m pip install -q --force-reinstall --no-deps "$wheel"
(cd bench && "../$venv/bin/python" python.py "$@")
