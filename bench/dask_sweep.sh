#!/usr/bin/env bash
# A sweep by `esaa sweep` and on a Dask LocalCluster, alternating (bench/dask_sweep.py): wall
# times and their ratio. Uses the tests' venv (Dask is pinned there) with the wheel installed.
# Usage: bench/dask_sweep.sh [rounds]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q --release
python=$(scripts/python-env.sh)
"$python" -m pip install -q --force-reinstall --no-deps "$(scripts/wheel.sh "$python")"
"$python" bench/dask_sweep.py "$PWD/target/release/esaa" "$@"
