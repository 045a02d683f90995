#!/usr/bin/env bash
# The warm start's evidence (bench/phase1_warm.py) on the plan's Phase 1 problem for each n.
# Usage: bench/phase1_warm.sh [n ...]   (default 10 25; makes its own venv)
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/venv.sh
source bench/venv.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sizes=("${@:-10 25}")
# shellcheck disable=SC2206
sizes=(${sizes[@]})
for n in "${sizes[@]}"; do
  cargo run -q --release -p esaa-controller --example phase1_timing -- --dump "$work" --dump-only "$n"
  "$venv/bin/python" bench/phase1_warm.py "$work/phase1_n$n.json"
done
