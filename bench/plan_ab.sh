#!/usr/bin/env bash
# The whole plan side by side: `esaa phase1 FILE --json` (Phase 1, Phase 2, trackers, Kalman
# gains, certificate) alternated between esaa binaries (e.g. one built from an older commit)
# for ROUNDS rounds; prints each binary's median wall time and whether its JSON is the first
# binary's to the byte.
# Usage: bench/plan_ab.sh ROUNDS FILE ESAA...
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=$1 file=$2
shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for r in $(seq "$rounds"); do
  for i in $(seq "$#"); do
    start=$(date +%s.%N)
    "${!i}" phase1 "$file" --json > "$work/$i.json"
    echo "$i $(echo "$(date +%s.%N) - $start" | bc)" >> "$work/times"
  done
done
python3 - "$work" "$file" "$@" <<'PY'
import statistics, sys
work, file, binaries = sys.argv[1], sys.argv[2], sys.argv[3:]
times = {}
for line in open(f"{work}/times"):
    i, t = line.split()
    times.setdefault(int(i), []).append(float(t))
first = open(f"{work}/1.json", "rb").read()
for i, b in enumerate(binaries, 1):
    same = open(f"{work}/{i}.json", "rb").read() == first
    print(f"{file}: {b}: median {statistics.median(times[i]):.2f} s of {len(times[i])}"
          + ("" if i == 1 else f", JSON {'the same to the byte' if same else 'DIFFERS'}"))
PY
