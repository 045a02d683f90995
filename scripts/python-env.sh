#!/usr/bin/env bash
# Makes (or reuses) the Python venv of the tests in target/py from tests/python/requirements.txt
# and prints its interpreter. Rebuilt whenever the pinned requirements change.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/py
req=tests/python/requirements.txt
stamp="$venv/.requirements"
if [ ! -x "$venv/bin/python" ] || ! cmp -s "$req" "$stamp"; then
  rm -rf "$venv"
  python3 -m venv "$venv" >&2
  "$venv/bin/pip" install -q --disable-pip-version-check -r "$req" >&2
  cp "$req" "$stamp"
fi
# FMI++ builds from its sdist with a patch (scripts/fmipp.sh), beside the pinned wheels.
scripts/fmipp.sh "$venv"
echo "$PWD/$venv/bin/python"
