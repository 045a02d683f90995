#!/usr/bin/env bash
# Builds the external test plant target/fmus/stiff_chain.fmu with pythonfmu (from
# plants/stiff_chain.py), target/fmus/external-stiff-chain.toml (the committed scenario with
# this machine's libpython in fmu.preload: pythonfmu binaries expect their host to provide it) and
# the sweep sweeps/pareto-stiff-chain.toml beside it.
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(scripts/python-env.sh)
mkdir -p target/fmus
"$(dirname "$python")/pythonfmu" build -f plants/stiff_chain.py -d target/fmus >&2
libpython=$("$python" -c 'import sysconfig, os; print(os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY")))')
sed -e 's|^path = "../target/fmus/stiff_chain.fmu"|path = "stiff_chain.fmu"|' \
    -e "s|^preload = \[\]|preload = [\"$libpython\"]|" \
    scenarios/external-stiff-chain.toml > target/fmus/external-stiff-chain.toml
cp sweeps/pareto-stiff-chain.toml target/fmus/  # its base is the scenario beside it
echo target/fmus/external-stiff-chain.toml
