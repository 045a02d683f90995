#!/usr/bin/env bash
# Builds the external test plant target/fmus/stiff_chain.fmu with pythonfmu (from
# plants/stiff_chain.py), its FMI 3.0 twin target/fmus/stiff_chain3.fmu with pythonfmu3 (from
# plants/stiff_chain3.py; both wrap plants/stiff_chain_model.py),
# target/fmus/external-stiff-chain.toml (the committed scenario with this machine's libpython in
# fmu.preload: pythonfmu binaries expect their host to provide it),
# target/fmus/external-stiff-chain3.toml (the same with the 3.0 plant) and the sweep
# sweeps/pareto-stiff-chain.toml beside them. Prints the first scenario's path.
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(scripts/python-env.sh)
mkdir -p target/fmus
"$(dirname "$python")/pythonfmu" build -f plants/stiff_chain.py plants/stiff_chain_model.py \
  -d target/fmus >&2
"$(dirname "$python")/pythonfmu3" build -f plants/stiff_chain3.py plants/stiff_chain_model.py \
  -d target/fmus >&2
libpython=$("$python" -c 'import sysconfig, os; print(os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY")))')
sed -e 's|^path = "../target/fmus/stiff_chain.fmu"|path = "stiff_chain.fmu"|' \
    -e "s|^preload = \[\]|preload = [\"$libpython\"]|" \
    scenarios/external-stiff-chain.toml > target/fmus/external-stiff-chain.toml
sed -e 's|^path = "stiff_chain.fmu"|path = "stiff_chain3.fmu"|' \
    -e 's|^name = "external-stiff-chain"|name = "external-stiff-chain3"|' \
    target/fmus/external-stiff-chain.toml > target/fmus/external-stiff-chain3.toml
cp sweeps/pareto-stiff-chain.toml target/fmus/  # its base is the scenario beside it
echo target/fmus/external-stiff-chain.toml
