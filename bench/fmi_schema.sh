#!/usr/bin/env bash
# esaa-fmi's description parser beside rust-fmi's fmi-schema (issue 36): what each makes of the
# Reference-FMUs' descriptions, of esaa's own at n = 10 and 200, and of hostile ones, and how
# long a parse takes (medians). fmi-schema is built here only, never into esaa.
# Usage: bench/fmi_schema.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q --release -p esaa
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for n in 10 200; do
    for v in 2 3; do
        target/release/esaa fmu --actuators "$n" --fmi "$v" --description "$work/esaa-plant-n$n-fmi$v.xml" >/dev/null
    done
done
target/release/esaa fmu --controller --fmi 3 --description "$work/esaa-controller-fmi3.xml" >/dev/null
CARGO_TARGET_DIR=target/fmi-schema-compare cargo run -q --release \
    --manifest-path bench/fmi_schema/Cargo.toml -- \
    vendor/Reference-FMUs/*/FMI[23].xml "$work"/*.xml
