"""The importer held to the FMI standard's own reference models: the Modelica Reference-FMUs
(vendor/Reference-FMUs, v0.0.41), built here with the pinned CMake for FMI 2.0 and 3.0. Every
Co-Simulation model, through `esaa simulate`, writes the CSV fmpy writes of `simulate_fmu` with
the same step (compared to the byte, and as numbers); the error paths come back as clear errors.
`ESAA_REFERENCE_TABLE=FILE` writes the table of docs/fmi3.md from these runs."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import write_csv

from conftest import ROOT

SOURCE = ROOT / "vendor" / "Reference-FMUs"
MODELS = ["BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "StateSpace",
          "VanDerPol"]
# What is not simulated, and why.
NOT_CS = {"Clocks": "Scheduled Execution and clocks; esaa simulate refuses it (no clocks)",
          "Roberts": "a DAE (stop time 1e8 s at an internal step of 1 ms): it runs, for days; "
                     "esaa simulate stops it at its wall-time budget"}
TABLE = {}


@pytest.fixture(scope="session")
def reference_fmus(tmp_path_factory):
    """version -> folder of the built .fmu files."""
    cmake = shutil.which("cmake", path=str(Path(sys.executable).parent)) or shutil.which("cmake")
    assert cmake, "cmake (pinned in tests/python/requirements.txt) is needed"
    built = {}
    for version in ("2", "3"):
        build = tmp_path_factory.mktemp(f"reference-fmi{version}")
        # GCC 12 warns about a bounded strncpy in Resource (3.0); the sources build with -Werror.
        subprocess.run([cmake, "-S", SOURCE, "-B", build, f"-DFMI_VERSION={version}",
                        "-DCMAKE_BUILD_TYPE=Release",
                        "-DCMAKE_C_FLAGS=-Wno-error=stringop-truncation"],
                       check=True, capture_output=True)
        subprocess.run([cmake, "--build", build, "-j", "2"], check=True, capture_output=True)
        built[version] = build / "fmus"
    return built


def numbers(path):
    """The CSV's values as one array (array columns split, True/False as 1/0)."""
    rows = []
    for line in path.read_text().splitlines()[1:]:
        rows.append([1.0 if x == "True" else 0.0 if x == "False" else float(x)
                     for cell in line.split(",") for x in cell.split(" ")])
    return np.array(rows)


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("model", MODELS)
def test_esaa_simulate_gives_fmpys_outputs(esaa, reference_fmus, tmp_path, version, model):
    fmu = reference_fmus[version] / f"{model}.fmu"
    if not fmu.exists():
        assert (version, model) == ("2", "StateSpace")  # StateSpace is FMI 3.0 only
        return
    d = read_model_description(str(fmu)).defaultExperiment
    h = float(d.stepSize) if d.stepSize else (float(d.stopTime) - float(d.startTime or 0)) / 500
    mine, theirs = tmp_path / "esaa.csv", tmp_path / "fmpy.csv"
    p = subprocess.run([esaa, "simulate", fmu, "--step", repr(h), "--out", mine],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    write_csv(theirs, fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", step_size=h,
                                        output_interval=h))
    a, b = numbers(mine), numbers(theirs)
    assert mine.read_text().splitlines()[0] == theirs.read_text().splitlines()[0]
    assert a.shape == b.shape
    diff = float(np.max(np.abs(a - b)))
    assert diff <= 1e-9
    TABLE[model, version] = (a.shape[0], diff, mine.read_text() == theirs.read_text(),
                             p.stderr.strip().splitlines()[0] if p.stderr.strip() else "")
    assert mine.read_text() == theirs.read_text()


def rezipped(fmu, out, drop):
    with zipfile.ZipFile(fmu) as z, zipfile.ZipFile(out, "w") as w:
        for item in z.infolist():
            if not item.filename.startswith(drop):
                w.writestr(item, z.read(item.filename))
    return out


ERRORS = []


@pytest.mark.parametrize("version", ["2", "3"])
def test_the_reference_fmus_error_paths_are_clear(esaa, reference_fmus, fmu, tmp_path, version):
    built = reference_fmus[version]
    cases = [
        ("a missing resource file (Resource without resources/y.txt)",
         [rezipped(built / "Resource.fmu", tmp_path / "r.fmu", "resources")], 2,
         "Failed to open resource file"),
        ("a parameter set above its declared range (BouncingBall e, max 1)",
         [built / "BouncingBall.fmu", "--set", "e=2"], 2, "--set e=2: above its maximum 1"),
        ("a constant set (BouncingBall v_min)",
         [built / "BouncingBall.fmu", "--set", "v_min=1"], 2, "is constant and cannot be set"),
        ("a variable the FMU lacks", [built / "Dahlquist.fmu", "--set", "q=1"], 2,
         "--set q=1: the FMU has no such variable"),
        ("a step the model refuses (esaa's plant, a step of 10^4 s: fmi2Discard)",
         [fmu, "--step", "1e4", "--stop", "1e4"], 1, "returned fmi2Discard"),
    ]
    if version == "3":
        cases.append(("a model without Co-Simulation (Clocks)", [built / "Clocks.fmu"], 2,
                      "no CoSimulation interface"))
        # v0.0.41's StateSpace checks nValues after moving its index past the value, so it
        # refuses every structural size a master sets (configuration mode reached: the
        # refusal is its fmi3SetUInt64's).
        cases.append(("a structural parameter StateSpace refuses (n: its nValues check)",
                      [built / "StateSpace.fmu", "--set", "n=2"], 2,
                      "fmi3SetUInt64 returned fmi3Error"))
        cases.append(("a model too slow for its budget (Roberts)",
                      [built / "Roberts.fmu", "--timeout", "1", "--step", "1e-3", "--stop",
                       "1e4"], 1, "past its wall-time budget"))
    for what, args, code, message in cases:
        out = tmp_path / "x.csv"
        p = subprocess.run([esaa, "simulate", *args, "--out", out], capture_output=True,
                           text=True)
        assert p.returncode == code, (what, p.stderr)
        assert message in p.stderr, (what, p.stderr)
        assert not out.exists(), what
        said = p.stderr.strip().splitlines()[-1]
        ERRORS.append((version, what, code, said.split(".fmu: ", 1)[-1]))


def test_zz_write_the_table():
    """Writes the docs table when asked (ESAA_REFERENCE_TABLE), from the runs above."""
    path = os.environ.get("ESAA_REFERENCE_TABLE")
    if not path or len(TABLE) < 13:
        return
    lines = ["| model | FMI | rows | esaa simulate vs fmpy, max abs diff | CSV to the byte | note |",
             "|---|---|---|---|---|---|"]
    for (model, version), (rows, diff, same, note) in sorted(TABLE.items()):
        note = note if note.startswith(("not recorded", "the FMU ended")) else ""
        lines.append(f"| {model} | {version}.0 | {rows} | {diff:.1e} | {'yes' if same else 'no'} | {note} |")
    for model, why in NOT_CS.items():
        lines.append(f"| {model} | 3.0 | - | not simulated: {why} | - | |")
    lines += ["", "| FMI | error path | exit | message |", "|---|---|---|---|"]
    for version, what, code, message in ERRORS:
        lines.append(f"| {version}.0 | {what} | {code} | {message.replace('|', '/')} |")
    Path(path).write_text("\n".join(lines) + "\n")
