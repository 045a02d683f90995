"""`esaa simulate`, the importer's face to users: any FMI 2.0 or 3.0 Co-Simulation FMU alone,
its CSV the one `fmpy simulate` writes (fmpy.util.write_csv of simulate_fmu's result), and its
refusals clear (exit 2 naming the option) before anything is written."""

import subprocess

import fmpy
import pytest
from fmpy.util import write_csv


@pytest.mark.parametrize("which", ["fmu", "fmu3"])
def test_esaa_simulate_writes_fmpys_csv_to_the_byte(esaa, request, tmp_path, which):
    fmu = request.getfixturevalue(which)
    mine, theirs = tmp_path / "esaa.csv", tmp_path / "fmpy.csv"
    subprocess.run([esaa, "simulate", fmu, "--stop", "0.5", "--step", "0.001", "--set",
                    "seed=7", "--out", mine], check=True, capture_output=True)
    result = fmpy.simulate_fmu(fmu, stop_time=0.5, step_size=0.001, output_interval=0.001,
                               start_values={"seed": 7})
    write_csv(theirs, result)
    assert mine.read_text() == theirs.read_text()


@pytest.mark.parametrize("args, expected", [
    (["--set", "nope=1"], "--set nope=1: the FMU has no such variable"),
    (["--set", "seed=x"], "--set seed=x: not a 32-bit integer"),
    (["--set", "u[1]=1"], "u[1]=1"),
    (["--stop=-1"], "--stop -1"),
    (["--step", "0"], "--step 0"),
    (["--step", "1e-12", "--stop", "1e6"], "steps, at most"),
    (["--record", "nothing"], "--record nothing"),
])
def test_esaa_simulate_refuses_bad_options_naming_them(esaa, fmu3, tmp_path, args, expected):
    out = tmp_path / "x.csv"
    p = subprocess.run([esaa, "simulate", fmu3, *args, "--out", out], capture_output=True,
                       text=True)
    assert p.returncode == 2, p.stderr
    assert expected in p.stderr
    assert not out.exists()


def test_esaa_simulate_refuses_a_file_that_is_no_fmu(esaa, tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    p = subprocess.run([esaa, "simulate", junk], capture_output=True, text=True)
    assert p.returncode == 2 and "junk.fmu" in p.stderr and "not an FMU" in p.stderr
