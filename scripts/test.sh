#!/usr/bin/env bash
# Runs every check CI runs: formatting, clippy with warnings as errors, all tests (release
# profile, the same build `esaa paper` uses). Installs nothing beyond what cargo fetches.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets -- -D warnings
cargo test --release --workspace
