#!/usr/bin/env bash
# Co-simulation costs, in one run: raw Zenoh round trips with the protocol's payload sizes beside
# the lockstep per-step cost of the Rust master (case 4, 30 s at 1 kHz), both pinned to one core
# and spread by the scheduler; the Python master's per-step cost; peak memory of master and
# controller. Figures go to docs/benchmarks.md.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q --release -p esaa-link --example pingpong
cargo build -q --release
esaa=target/release/esaa
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
per_step() { python3 -c "import json,sys; m=json.load(open(sys.argv[1])); print(f'{m[\"wall_time_s\"]:.3f} s wall, {m[\"wall_time_s\"]/m[\"steps\"]*1e6:.1f} us per step, master CPU {m[\"cpu_time_s\"]:.2f} s, master peak RSS {m[\"peak_rss_mib\"]:.1f} MiB')" "$1"; }
bash docs/secure/make-certs.sh "$work/certs" 2> /dev/null
tls() { echo --tls-ca "$work/certs/ca.pem" --tls-cert "$work/certs/$1.pem" --tls-key "$work/certs/$1.key"; }
for placement in pinned spread; do
  if [ $placement = pinned ]; then run=(taskset -c 0); else run=(); fi
  echo "== $placement"
  # The raw round trip with zenoh's default threads, and with its I/O on one thread as
  # `esaa run` and a controller of capacity 1 have it (esaa_cosim::transport::one_io_thread).
  "${run[@]}" target/release/examples/pingpong 20000
  ONE_IO_THREAD=1 "${run[@]}" target/release/examples/pingpong 20000
  "${run[@]}" $esaa run scenarios/paper-case4.toml --out "$work/$placement" > /dev/null 2>&1
  echo "Rust master, case 4, TCP: $(per_step "$work/$placement/metrics.json")"
  "${run[@]}" target/release/examples/pingpong 20000 "$work/certs"
  ONE_IO_THREAD=1 "${run[@]}" target/release/examples/pingpong 20000 "$work/certs"
  port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
  "${run[@]}" $esaa controller --listen "tls/localhost:$port" $(tls controller) --runs 1 --capacity 1 --quiet &
  "${run[@]}" $esaa run scenarios/paper-case4.toml --connect "tls/localhost:$port" $(tls master) \
    --out "$work/$placement-tls" > /dev/null 2>&1
  wait
  echo "Rust master, case 4, mutual TLS: $(per_step "$work/$placement-tls/metrics.json")"
done
echo "== controller peak memory (case 4, spread)"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
$esaa controller --listen "tcp/127.0.0.1:$port" --runs 1 2> "$work/controller.log" &
$esaa run scenarios/paper-case4.toml --connect "tcp/127.0.0.1:$port" --out "$work/mem" > /dev/null 2>&1
wait
grep "finished" "$work/controller.log"
echo "master: $(per_step "$work/mem/metrics.json")"
python=$(scripts/python-env.sh)
$esaa fmu --out "$work/esaa_plant.fmu" 2> /dev/null
sed 's/^duration = 30.0/duration = 5.0/' scenarios/paper-case4.toml > "$work/case4-5s.toml"
for placement in pinned spread; do
  if [ $placement = pinned ]; then run=(taskset -c 0); else run=(); fi
  echo "== Python master (fmpy + eclipse-zenoh), case 4 shortened to 5 s, $placement"
  "${run[@]}" $esaa controller --listen "tcp/127.0.0.1:$port" --runs 1 --quiet &
  "${run[@]}" "$python" - "$work" "$port" <<'PY'
import sys, time
sys.path.insert(0, "python/esaa")  # master.py stands alone
import master as esaa_master
work, port = sys.argv[1], sys.argv[2]
t = time.perf_counter()
rows = esaa_master.run(f"{work}/case4-5s.toml", f"{work}/esaa_plant.fmu", [f"tcp/127.0.0.1:{port}"], f"{work}/py")
dt = time.perf_counter() - t
print(f"Python master: {dt:.2f} s for {len(rows)} steps (with planning and FMU load), {dt / len(rows) * 1e6:.1f} us per step")
PY
  wait
done
echo "== an honest run beside a heavy plan (120 actuators, minutes of Phase 1), spread"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
$esaa controller --listen "tcp/127.0.0.1:$port" --plan-budget 100 --quiet &
ctl=$!
$esaa run scenarios/paper-case4.toml --connect "tcp/127.0.0.1:$port" --out "$work/alone" > /dev/null 2>&1
echo "alone:        $(per_step "$work/alone/metrics.json")"
printf 'name = "heavy"\n[plant]\nactuators = 120\n' > "$work/heavy.toml"
$esaa run "$work/heavy.toml" --connect "tcp/127.0.0.1:$port" --out "$work/heavy" > /dev/null 2>&1 &
heavy=$!
sleep 3  # the heavy plan is under way (packaging its FMU takes a moment)
$esaa run scenarios/paper-case4.toml --connect "tcp/127.0.0.1:$port" --out "$work/beside" > /dev/null 2>&1
echo "beside heavy: $(per_step "$work/beside/metrics.json")"
kill $heavy $ctl 2> /dev/null; wait 2> /dev/null || true
