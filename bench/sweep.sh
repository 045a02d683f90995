#!/usr/bin/env bash
# Aggregate lockstep throughput of `esaa sweep`: RUNS runs of paper case 4 (n = 10, dt = 1 ms,
# DURATION s each) with 1, 2, 4, 8, 16 in flight against one controller process, the same
# sweep in process beside it (the ceiling), and the controller's memory per concurrent run.
# Usage: bench/sweep.sh [RUNS] [DURATION] [CONTROLLER_SPIN_US]   (default 16 5 0)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-16} duration=${2:-5} spin=${3:-0}
cargo build -q --release -p esaa
esaa=target/release/esaa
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
echo "runs $runs x $duration s, $steps steps in all; controller spin $spin us"
printf '%-12s %10s %14s %12s %18s\n' "in flight" "wall s" "steps/s" "cpu s (all)" "ctl MiB/run"
for k in 1 2 4 8 16; do
  idle=$(rss)
  t0=$(date +%s.%N)
  "$esaa" sweep "$work/sweep.toml" --out "$work/out$k" --in-flight "$k" --connect "tcp/127.0.0.1:$port" > /dev/null 2>&1
  t1=$(date +%s.%N)
  peak=$(awk '/VmHWM/ {print $2}' /proc/$ctl/status)
  cpu=$(python3 -c "import json,glob; print(round(sum(json.load(open(f))['cpu_time_s'] for f in glob.glob('$work/out$k/runs/*/metrics.json')),2))")
  python3 -c "w=$t1-$t0; print(f'{$k:<12} {w:>10.2f} {$steps/w:>14.0f} {$cpu:>12} {($peak-$idle)/1024/$k:>18.2f}')"
done
t0=$(date +%s.%N)
"$esaa" sweep "$work/sweep.toml" --out "$work/inproc" --in-flight 2 --in-process > /dev/null 2>&1
t1=$(date +%s.%N)
python3 -c "w=$t1-$t0; print(f'{\"in process, 2\":<12} {w:>10.2f} {$steps/w:>14.0f}')"
