#!/usr/bin/env bash
# The plan's Phase 1 on every core and on one thread, for each n; scipy's greedy beside it on
# the same problems (only for the sizes after --scipy), in one run. Makes its own venv.
# Usage: bench/phase1_compare.sh [n ...] [--scipy n ...]   (default 10 25 50 100 --scipy 10 25)
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/venv.sh
source bench/venv.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=("${@:-10 25 50 100 --scipy 10 25}")
# shellcheck disable=SC2206
args=(${args[@]})
sizes=() scipy=() into=sizes
for a in "${args[@]}"; do
  if [ "$a" = --scipy ]; then into=scipy; continue; fi
  if [ $into = sizes ]; then sizes+=("$a"); else scipy+=("$a"); fi
done
cargo run -q --release -p esaa-controller --example phase1_timing -- --dump "$work" "${sizes[@]}" | tee "$work/rust.jsonl"
grep -E "\"n\":($(IFS='|'; echo "${scipy[*]}"))," "$work/rust.jsonl" > "$work/scipy.jsonl" || true
"$venv/bin/python" bench/phase1_compare.py "$work" "$work/scipy.jsonl"
