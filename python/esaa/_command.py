"""The `esaa` and `esaa-controller` commands of the wheel: the `esaa` binary it carries, run as
it is (its plant and controller libraries lie beside it, where it looks first)."""

import os
import sys
from pathlib import Path

BIN = Path(__file__).resolve().parent / "bin"


def binary(name="esaa"):
    """The path of a binary the package carries (`esaa`, `esaa-controller`, the FMU libraries)."""
    path = BIN / name
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: missing from this installation of esaa (a wheel carries it; from a clone, "
            f"install with `pip install ./python`)")
    return path


def use_bundled_libraries():
    """Points the Rust side at the FMU libraries the package carries (unless the environment
    names others): what it packages into FMUs when a run or `fmu()` needs one."""
    for variable, name in [("ESAA_PLANT_LIBRARY", "libesaa_plant.so"),
                           ("ESAA_CONTROLLER_LIBRARY", "libesaa_control.so"),
                           ("ESAA_PLANT3_LIBRARY", "libesaa_plant3.so"),
                           ("ESAA_CONTROLLER3_LIBRARY", "libesaa_control3.so")]:
        if (BIN / name).is_file():
            os.environ.setdefault(variable, str(BIN / name))


def _exec(name):
    path = binary(name)
    os.execv(path, [str(path), *sys.argv[1:]])


def main():
    _exec("esaa")


def controller():
    path = binary("esaa")
    os.execv(path, [str(path), "controller", *sys.argv[1:]])
