#!/usr/bin/env bash
# Builds the esaa wheel into target/wheels from the release build already made (ESAA_PREBUILT:
# the binary and FMU libraries as built, maturin adds the extension) with PYTHON's maturin, and
# prints the wheel's path. Usage: scripts/wheel.sh PYTHON (an absolute path).
set -euo pipefail
cd "$(dirname "$0")/.."
python=$1
rm -rf target/wheels
PATH="$(dirname "$python"):$PATH" ESAA_PREBUILT=1 \
  "$python" -m pip wheel -q --no-build-isolation --no-deps -w target/wheels ./python >&2
ls "$PWD"/target/wheels/esaa-*.whl
