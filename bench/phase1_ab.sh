#!/usr/bin/env bash
# Phase 1 side by side: alternates phase1_timing binaries (e.g. one built from an older commit)
# for ROUNDS rounds at one n and prints each binary's median of the per-run medians, so that
# the machine's drift falls on all of them alike.
# Usage: bench/phase1_ab.sh N ROUNDS BINARY...   (binaries of `--example phase1_timing`)
set -euo pipefail
n=$1 rounds=$2
shift 2
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  for b in "$@"; do
    echo "$b $("$b" "$n")" >> "$out"
  done
done
python3 - "$out" <<'PY'
import collections, json, statistics, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    binary, record = line.split(" ", 1)
    runs[binary].append(json.loads(record))
print(f"{'binary':40} {'all cores ms':>12} {'one thread ms':>13} {'rounds':>6}")
for binary, rs in runs.items():
    med = lambda key: statistics.median(r[key] for r in rs) * 1e3
    print(f"{binary:40} {med('all_cores_s'):12.2f} {med('one_thread_s'):13.2f} {len(rs):6}")
PY
