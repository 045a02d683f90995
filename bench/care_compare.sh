#!/usr/bin/env bash
# esaa's CARE beside scipy and slycot on the same problems, in one run. Makes its own venv.
# Usage: bench/care_compare.sh [n ...]   (default 10 25 50 100)
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=bench/venv.sh
source bench/venv.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sizes=("${@:-10 25 50 100}")
# shellcheck disable=SC2068
cargo run -q --release -p esaa-controller --example care_timing -- --dump "$work" ${sizes[@]} > "$work/rust.jsonl"
"$venv/bin/python" bench/care_compare.py "$work" "$work/rust.jsonl"
