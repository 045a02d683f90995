#!/usr/bin/env bash
# Lockstep side by side: `esaa run scenarios/paper-case4.toml` (its own controller child, over
# Zenoh) alternated between esaa binaries (e.g. one built from an older commit) for ROUNDS
# rounds; prints each binary's median us per step and, against the first, the paired median
# ratio with a 95% bootstrap interval, so that the machine's drift falls on all of them alike.
# Usage: bench/lockstep_ab.sh ROUNDS ESAA...
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=$1
shift
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for r in $(seq "$rounds"); do
  for i in $(seq "$#"); do
    "${!i}" run scenarios/paper-case4.toml --out "$work/$i-$r" > /dev/null 2>&1
  done
done
python3 - "$work" "$rounds" "$@" <<'PY'
import json, random, statistics, sys
work, rounds, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def per_step(i, r):
    m = json.load(open(f"{work}/{i}-{r}/metrics.json"))
    return m["wall_time_s"] / m["steps"] * 1e6
us = {i: [per_step(i, r) for r in range(1, rounds + 1)] for i in range(1, len(binaries) + 1)}
random.seed(1)
for i, b in enumerate(binaries, 1):
    line = f"{b}: median {statistics.median(us[i]):.1f} us per step"
    if i > 1:
        ratios = [x / y for x, y in zip(us[i], us[1])]
        boots = sorted(statistics.median(random.choices(ratios, k=len(ratios))) for _ in range(2000))
        line += (f", paired median ratio to the first {statistics.median(ratios):.3f}"
                 f" (95% bootstrap {boots[50]:.3f}..{boots[1950]:.3f})")
    print(line)
PY
