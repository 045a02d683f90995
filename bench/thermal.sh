#!/usr/bin/env bash
# The thermal mode at scale: scenarios/thermal.toml on N actuators for S seconds with a
# reweight_period of P s, run in process and over Zenoh (esaa's master, its own controller
# child); prints both wall times and the largest difference of the
# two traces (the tests ask 1e-9).
# Usage: bench/thermal.sh N:P:S...    e.g. bench/thermal.sh 100:0.5:5 200:2.5:10
set -euo pipefail
cd "$(dirname "$0")/.."
esaa=${ESAA:-target/release/esaa}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for spec in "$@"; do
  IFS=: read -r n period seconds <<< "$spec"
  file="$work/thermal-$n.toml"
  sed -e "s/^actuators = .*/actuators = $n/" -e "s/^duration = .*/duration = $seconds/" \
      -e "s/^reweight_period = [0-9.]*/reweight_period = $period/" scenarios/thermal.toml > "$file"
  for how in in-process zenoh; do
    flag=$([ "$how" = in-process ] && echo --in-process || true)
    start=$(date +%s.%N)
    "$esaa" run $flag "$file" --out "$work/$how-$n" > /dev/null
    echo "n $n period $period s run $seconds s, $how: $(echo "$(date +%s.%N) - $start" | bc) s"
  done
  python3 - "$work/in-process-$n/trace.csv" "$work/zenoh-$n/trace.csv" <<'PY'
import csv, sys
a, b = (list(csv.reader(open(f))) for f in sys.argv[1:3])
assert a[0] == b[0] and len(a) == len(b), "the traces differ in shape"
d = max(abs(float(x) - float(y)) for ra, rb in zip(a[1:], b[1:]) for x, y in zip(ra, rb))
print(f"  {len(a) - 1} steps, largest difference in process / over Zenoh: {d:.3g}")
PY
done
