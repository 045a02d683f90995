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


def test_esaa_simulate_sets_a_structural_parameter_in_configuration_mode(esaa, fmu3, tmp_path):
    """`--set actuators=3` re-sizes the 3.0 plant (made for 10) in configuration mode, which
    fmpy's simulate_fmu does not do: its CSV is fmpy's of the plant made for 3, to the byte,
    and so are the recorded locals esaa reads of both."""
    made = tmp_path / "three.fmu"
    subprocess.run([esaa, "fmu", "--fmi", "3", "--actuators", "3", "--out", made], check=True,
                   capture_output=True)
    run = ["--stop", "0.2", "--step", "0.001", "--set", "seed=3"]
    resized, packaged, theirs = (tmp_path / f"{n}.csv" for n in ("resized", "packaged", "fmpy"))
    subprocess.run([esaa, "simulate", fmu3, *run, "--set", "actuators=3", "--out", resized],
                   check=True, capture_output=True)
    write_csv(theirs, fmpy.simulate_fmu(str(made), stop_time=0.2, step_size=0.001,
                                        output_interval=0.001, start_values={"seed": 3}))
    assert resized.read_text() == theirs.read_text()
    for fmu, out, extra in ((fmu3, resized, ["--set", "actuators=3"]), (made, packaged, [])):
        subprocess.run([esaa, "simulate", fmu, *run, *extra, "--record", "x", "--out", out],
                       check=True, capture_output=True)
    assert resized.read_text() == packaged.read_text()
    for size, code, said in (("0", 2, "actuators = 0, must be 1..=200"),
                             ("-1", 2, "--set actuators=-1: a structural parameter")):
        p = subprocess.run([esaa, "simulate", fmu3, "--set", f"actuators={size}", "--out",
                            tmp_path / "no.csv"], capture_output=True, text=True)
        assert p.returncode == code and said in p.stderr, p.stderr
        assert not (tmp_path / "no.csv").exists()


def test_esaa_simulate_refuses_a_file_that_is_no_fmu(esaa, tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    p = subprocess.run([esaa, "simulate", junk], capture_output=True, text=True)
    assert p.returncode == 2 and "junk.fmu" in p.stderr and "not an FMU" in p.stderr
