#!/usr/bin/env bash
# Runs every check CI runs: formatting, clippy with warnings as errors, the libraries' docs
# without a warning, the Rust tests (release profile, the build `esaa paper` uses) and the Python
# tests against the packaged FMU (fmpy, libcosim, the C header check) and of the Python package. Installs what the tests need: cargo fetches the crates, and
# scripts/python-env.sh makes the pinned venv in target/py.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets -- -D warnings
# The libraries' docs build without a warning (broken links, stray HTML in doc comments).
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --lib
# The plant's cdylib and the esaa binary, which the C ABI and Python tests load and run.
cargo build --release
cargo test --release --workspace
python=$(scripts/python-env.sh)
# The Python package: one wheel from the release build above, installed into the tests' venv.
"$python" -m pip install -q --force-reinstall --no-deps "$(scripts/wheel.sh "$python")"
(cd tests/python && "$python" -m pytest -q)
