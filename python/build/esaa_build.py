"""The package's PEP 517 backend: maturin's, once the files the wheel carries beside the
extension are in esaa/bin. Those are the `esaa` binary (`esaa-controller` is its `controller`
subcommand) and the plant
and controller FMU libraries, built by cargo in the workspace (one release build for the CLI,
the tests and the wheel). A wheel built here installs where no Rust toolchain or C compiler is.

ESAA_PREBUILT=1 takes the libraries from target/release as they are, without running cargo
(scripts/test.sh, which has just built them).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import maturin
from maturin import *  # noqa: F401,F403  (every hook maturin offers, then ours over two)

PACKAGE = Path(__file__).resolve().parent.parent
ROOT = PACKAGE.parent
BUNDLED = ["esaa", "libesaa_plant.so", "libesaa_control.so", "libesaa_plant3.so",
           "libesaa_control3.so"]


def _bundle():
    if not os.environ.get("ESAA_PREBUILT"):
        subprocess.run(
            ["cargo", "build", "--release", "--locked", "-p", "esaa", "-p", "esaa-plant-fmu",
             "-p", "esaa-controller-fmu-library", "-p", "esaa-plant-fmu3",
             "-p", "esaa-controller-fmu-library3"],
            cwd=ROOT, check=True, stdout=sys.stderr)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release"
    bin_dir = PACKAGE / "esaa" / "bin"
    bin_dir.mkdir(exist_ok=True)
    strip = shutil.which("strip")
    for name in BUNDLED:
        src, out = target / name, bin_dir / name
        if not src.is_file():
            sys.exit(f"esaa_build: {src} is missing; build it with cargo build --release")
        partial = bin_dir / f".{name}.partial"
        # Line tables make the binaries ten times larger; the wheel carries them stripped.
        if strip:
            subprocess.run([strip, "--strip-debug", "-o", str(partial), str(src)], check=True)
        else:
            shutil.copyfile(src, partial)
        partial.chmod(0o755)
        os.replace(partial, out)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _bundle()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _bundle()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)
