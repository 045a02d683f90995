#!/usr/bin/env bash
# Aggregate lockstep throughput of `esaa sweep`: RUNS runs of paper case 4 (n = 10, dt = 1 ms,
# DURATION s each) with 1, 2, 4, 8, 16 in flight against one controller process, then 8 and 16
# in flight with the sweep's own default (two local controller children), and the same sweep
# in process beside them (the ceiling); the controller's memory per concurrent run.
# "command steps/s" counts the whole command (plans, FMU loading, results and plots written);
# "lockstep steps/s" only the loops: in flight x steps / sum of the runs' loop wall times;
# "cpu s" the user + system time of the sweep command (with its local controllers, not the
# separate one).
# Usage: bench/sweep.sh [RUNS] [DURATION] [CONTROLLER_SPIN_US]   (default 16 5 0)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-16} duration=${2:-5} spin=${3:-0}
cargo build -q --release -p esaa
esaa=${ESAA:-target/release/esaa}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
cat > "$work/sweep.toml" <<TOML
base = "paper-case4"
seeds = $runs
[axes]
duration = [$duration]
TOML
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$esaa" controller --listen "tcp/127.0.0.1:$port" --capacity 64 --spin-us "$spin" --quiet &
ctl=$!
steps=$(python3 -c "print(int($runs * $duration / 0.001))")
rss() { awk '/VmRSS/ {print $2}' /proc/$ctl/status; }
# wall, in flight, output folder, cpu s -> the table's figures from the runs' metrics.json
figures() {
  python3 - "$@" "$steps" <<'PY'
import json, glob, sys
wall, k, out, cpu, n = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3], float(sys.argv[4]), int(sys.argv[5])
ms = [json.load(open(f)) for f in glob.glob(out + '/runs/*/metrics.json')]
loops = sum(m['wall_time_s'] for m in ms)
print(f'{n / wall:>14.0f} {k * n / loops:>16.0f} {cpu:>12.2f}', end='')
PY
}
echo "runs $runs x $duration s, $steps steps in all; controller spin $spin us"
printf '%-22s %8s %14s %16s %12s %12s\n' "in flight" "wall s" "command st/s" "lockstep st/s" "cpu s" "ctl MiB/run"
one() { # label, in flight, extra sweep args...
  local label=$1 k=$2; shift 2
  local out="$work/out-$label-$k"
  t0=$(date +%s.%N)
  python3 - "$work/time" "$esaa" sweep "$work/sweep.toml" --out "$out" --in-flight "$k" "$@" <<'PY'
import resource, subprocess, sys
subprocess.run(sys.argv[2:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
open(sys.argv[1], "w").write(f"{r.ru_utime} {r.ru_stime}\n")
PY
  t1=$(date +%s.%N)
  wall=$(python3 -c "print($t1 - $t0)")
  cpu=$(awk '{print $1 + $2}' "$work/time")
  printf '%-22s %8.2f ' "$k ($label)" "$wall"
  figures "$wall" "$k" "$out" "$cpu"
}
for k in 1 2 4 8 16; do
  idle=$(rss)
  one "one controller" "$k" --connect "tcp/127.0.0.1:$port"
  peak=$(awk '/VmHWM/ {print $2}' /proc/$ctl/status)
  python3 -c "print(f' {($peak-$idle)/1024/$k:>12.2f}')"
done
for k in 8 16; do
  one "local default" "$k"
  echo
done
t0=$(date +%s.%N)
"$esaa" sweep "$work/sweep.toml" --out "$work/inproc" --in-flight 2 --in-process > /dev/null 2>&1
t1=$(date +%s.%N)
python3 -c "w=$t1-$t0; print(f'{\"in process, 2\":<22} {w:>8.2f} {$steps/w:>14.0f}')"
