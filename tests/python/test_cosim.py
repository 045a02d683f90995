"""The Python master (esaa.cosim: fmpy + eclipse-zenoh) against the Rust controller peer: the
same trace as the in-process loop."""

import subprocess

import numpy as np
import pytest

import esaa as pkg  # the package (`esaa` is the fixture of the binary)
from esaa import master as esaa_master
from conftest import ROOT, start_controller


@pytest.fixture
def controller(esaa):
    p, endpoint = start_controller(esaa, "--quiet")
    import threading
    # Drained, so that the controller never blocks on a full pipe.
    threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()
    yield endpoint
    p.kill()
    p.wait()


def read(path):
    return np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.mark.parametrize("case,noise", [("paper-case1", "false"), ("paper-case4", "false"),
                                        ("paper-case4", "true"), ("thermal", "true")])
def test_python_master_trace_equals_the_in_process_run(esaa, fmu, controller, tmp_path, case, noise):
    text = (ROOT / "scenarios" / f"{case}.toml").read_text()
    scenario = tmp_path / "s.toml"
    scenario.write_text(text.replace("duration = 30.0", "duration = 2.0").replace("noise = true", f"noise = {noise}"))
    esaa_master.run(str(scenario), fmu, [controller], str(tmp_path / "py"))
    subprocess.run([esaa, "run", "--in-process", scenario, "--out", tmp_path / "rs"], check=True,
                   capture_output=True)
    py, rs = read(tmp_path / "py" / "trace.csv"), read(tmp_path / "rs" / "trace.csv")
    assert py.shape == rs.shape == (2000, 5 + 3 * 10)
    assert np.max(np.abs(py - rs)) <= 1e-9
    # The package's face of the same master, and its in-process run, give the same again.
    trace = pkg.cosim(scenario, fmu=fmu, connect=controller, out=tmp_path / "pkg", progress=False)
    mine = pkg.run(scenario, in_process=True, progress=False).trace
    for j, name in enumerate(pkg._api.TRACE_HEAD):
        assert np.max(np.abs(trace[name] - rs[:, j])) <= 1e-9, name
        assert np.max(np.abs(mine[name] - rs[:, j])) == 0.0, name
    assert np.max(np.abs(trace["u"] - mine["u"])) <= 1e-9
    # The master's module (esaa.master) once shared the name of the function that calls it,
    # and the first call's import put the module in the function's place.
    assert callable(pkg.cosim) and pkg.cosim.__module__ == "esaa._api"


def test_python_master_reports_a_dead_controller(esaa, fmu, tmp_path):
    p, endpoint = start_controller(esaa)
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration = 30.0\n")
    import threading

    def kill_once_stepping():
        # Killed once the run steps, whenever that is (a timer raced the plan under load).
        for line in p.stderr:
            if line.rstrip().endswith(": stepping"):
                break
        p.kill()

    threading.Thread(target=kill_once_stepping, daemon=True).start()
    with pytest.raises(esaa_master.ControllerGone):
        esaa_master.run(str(scenario), fmu, [endpoint], str(tmp_path / "py"))
    p.wait()
    lines = (tmp_path / "py" / "trace.csv").read_text().splitlines()
    assert lines[0].startswith("t,y,y_ref") and len(lines) < 30001


def test_python_masters_share_a_busy_controller_in_turn(esaa, fmu, tmp_path):
    # Two masters at once on a controller of capacity 1: the second hears `busy` and must ask
    # again until the first run's place frees (it never asked again, and failed after 20 s).
    p, endpoint = start_controller(esaa, "--quiet", "--capacity", "1")
    import threading
    threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()
    scenario = tmp_path / "s.toml"
    scenario.write_text((ROOT / "scenarios" / "paper-case1.toml").read_text()
                        .replace("duration = 30.0", "duration = 2.0").replace("noise = true", "noise = false"))
    errors = []

    def one(tag):
        try:
            esaa_master.run(str(scenario), fmu, [endpoint], str(tmp_path / tag))
        except Exception as e:  # reported below, with the other master's
            errors.append(f"{tag}: {e!r}")

    masters = [threading.Thread(target=one, args=(tag,)) for tag in ("a", "b")]
    try:
        for m in masters:
            m.start()
        for m in masters:
            m.join()
    finally:
        p.kill()
        p.wait()
    assert not errors, errors
    subprocess.run([esaa, "run", "--in-process", scenario, "--out", tmp_path / "rs"], check=True,
                   capture_output=True)
    rs = read(tmp_path / "rs" / "trace.csv")
    for tag in ("a", "b"):
        assert np.max(np.abs(read(tmp_path / tag / "trace.csv") - rs)) <= 1e-9


@pytest.mark.parametrize("case", ["paper-case4", "thermal"])
def test_python_master_steps_the_fmi3_plant_to_the_fmi2_plants_trace(fmu, fmu3, controller,
                                                                      tmp_path, case):
    """esaa.master drives a plant of either FMI version (esaa.slave): the same bytes."""
    text = (ROOT / "scenarios" / f"{case}.toml").read_text()
    scenario = tmp_path / "s.toml"
    scenario.write_text(text.replace("duration = 30.0", "duration = 2.0"))
    for tag, plant in (("fmi2", fmu), ("fmi3", fmu3)):
        esaa_master.run(str(scenario), plant, [controller], str(tmp_path / tag))
    two, three = ((tmp_path / tag / "trace.csv").read_bytes() for tag in ("fmi2", "fmi3"))
    assert len(two.splitlines()) == 2001 and two == three


def test_python_master_resizes_the_fmi3_plant_to_the_scenarios_actuators(esaa, fmu3, controller,
                                                                         tmp_path):
    """The 3.0 plant made for 10 in a scenario of 4 actuators: its structural parameter set in
    configuration mode (esaa.slave), the trace of the 2.0 plant made for 4, to the byte."""
    scenario = tmp_path / "four.toml"
    scenario.write_text("name = \"four\"\nduration = 1.0\n[plant]\nactuators = 4\n")
    four = tmp_path / "four.fmu"
    subprocess.run([esaa, "fmu", "--actuators", "4", "--out", four], check=True,
                   capture_output=True)
    for tag, plant in (("fmi2", str(four)), ("fmi3", fmu3)):
        esaa_master.run(str(scenario), plant, [controller], str(tmp_path / tag))
    two, three = ((tmp_path / tag / "trace.csv").read_bytes() for tag in ("fmi2", "fmi3"))
    assert len(two.splitlines()) == 1001 and two == three
