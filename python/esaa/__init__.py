"""esaa: control of an array of electromagnetic soft actuators, from Python.

The same Rust crates as the ``esaa`` command (which the package also installs): scenarios,
in-process and FMU + Zenoh co-simulated runs with numpy traces, the certified plan (Phase 1,
Phase 2), a controller for your own loop, the CARE and the other numerics on plain arrays, the
plant and controller FMUs, sweeps (here, sharded, or on a Dask cluster), and the Python
protocol master (:func:`cosim`). Errors in input raise :class:`BadInput` (a ``ValueError``)
naming the field; failed runs :class:`RunFailed` (a ``RuntimeError``).
"""

from importlib.metadata import PackageNotFoundError, version

from ._api import (
    Command,
    Controller,
    Result,
    Scenario,
    care,
    cosim,
    coupling,
    fmu,
    kalman,
    paper,
    phase1,
    phase2,
    plan,
    run,
    table,
    tracker,
)
from ._command import binary, use_bundled_libraries
from ._native import BadInput, RunFailed
from ._sweep import Swept, merge, paper_sweep, sweep

use_bundled_libraries()

try:
    __version__ = version("esaa")
except PackageNotFoundError:  # not installed (a source tree on sys.path)
    __version__ = "0+unknown"

__all__ = [
    "BadInput",
    "Command",
    "Controller",
    "Result",
    "RunFailed",
    "Scenario",
    "Swept",
    "binary",
    "care",
    "cosim",
    "coupling",
    "fmu",
    "kalman",
    "merge",
    "paper",
    "paper_sweep",
    "phase1",
    "phase2",
    "plan",
    "run",
    "sweep",
    "table",
    "tracker",
]
