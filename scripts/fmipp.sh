#!/usr/bin/env bash
# Installs FMI++ (fmipp, from its pinned sdist on PyPI) into the venv $1, for the tests that hold
# the controller FMU to a master that caches FMUs by modelIdentifier. fmipp builds a SWIG
# extension against Boost.Filesystem; its SUNDIALS integrators (Model Exchange only) are left
# out, because fmipp 2.1.0 does not build against Debian's SUNDIALS 6. Installs swig and Boost
# with apt-get when they are missing and it may (root, or sudo without a password); otherwise
# says what to install.
set -euo pipefail
venv=$1
version=2.1.0
if "$venv/bin/python" -c "import fmipp" 2>/dev/null; then
  exit 0
fi
if ! command -v swig >/dev/null || [ ! -e /usr/include/boost/filesystem.hpp ]; then
  as_root=()
  if [ "$(id -u)" != 0 ] && command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    as_root=(sudo -n)
  fi
  if { [ "$(id -u)" = 0 ] || [ ${#as_root[@]} -gt 0 ]; } && command -v apt-get >/dev/null; then
    "${as_root[@]}" apt-get update -q >&2
    "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      swig g++ libboost-filesystem-dev libboost-system-dev >&2
  else
    echo "fmipp needs swig and Boost.Filesystem: apt-get install swig libboost-filesystem-dev libboost-system-dev" >&2
    exit 1
  fi
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/pip" download -q --disable-pip-version-check --no-deps --no-binary :all: \
  "fmipp==$version" -d "$work" >&2
tar xzf "$work/fmipp-$version.tar.gz" -C "$work"
setup="$work/fmipp-$version/setup.py"
sed -i "s/'-DUSE_SUNDIALS'//; /-lsundials_/d; s/( 'USE_SUNDIALS', None ),//" "$setup"
if grep -q "USE_SUNDIALS\|lsundials" "$setup"; then
  echo "scripts/fmipp.sh: fmipp $version's setup.py still names SUNDIALS; update the patch" >&2
  exit 1
fi
"$venv/bin/pip" install -q --disable-pip-version-check "$work/fmipp-$version" >&2
