"""The esaa package (python/, installed from the wheel scripts/test.sh builds): the same numbers
as the command line, errors as Python exceptions naming the field, and a wheel that works where
there is no Rust toolchain or C compiler."""

import os
import subprocess
import sys
import venv
from pathlib import Path

import fmpy
import numpy as np
import pytest

import esaa as pkg  # the package (`esaa` is the fixture of the binary)
from conftest import ROOT

CASES = [f"paper-case{i}" for i in range(1, 6)] + ["thermal"]


def cli_trace(esaa, scenario, out):
    subprocess.run([esaa, "run", scenario, "--in-process", "--out", out], check=True,
                   capture_output=True)
    with open(out / "trace.csv") as f:
        header = f.readline().strip().split(",")
        rows = [[float(v) for v in line.split(",")] for line in f]
    return header, np.array(rows)


@pytest.mark.parametrize("case", CASES)
def test_an_in_process_run_is_the_cli_trace_bit_for_bit(esaa, tmp_path, case):
    file = ROOT / "scenarios" / f"{case}.toml"
    header, rows = cli_trace(esaa, file, tmp_path / "cli")
    r = pkg.run(pkg.Scenario.load(file), in_process=True, progress=False)
    n = r.trace["u"].shape[1]
    mine = np.column_stack([r.trace[k] for k in pkg._api.TRACE_HEAD]
                           + [r.trace["u"], r.trace["g"].astype(float), r.trace["T"]])
    assert mine.shape == rows.shape and header[5 + n] == "g1"
    # Bit for bit: the CSV holds each float's shortest round-trip form.
    assert np.array_equal(mine.view(np.uint64), rows.view(np.uint64))
    assert r.plan["kstar"] >= 1 and r.metrics["steps"] == rows.shape[0]
    # The frame has trace.csv's columns.
    frame = r.frame()
    assert list(frame.columns) == header


def test_a_run_into_a_folder_writes_what_esaa_run_writes(esaa, tmp_path):
    s = pkg.Scenario("paper-case4", duration=0.5)
    r = pkg.run(s, in_process=True, out=tmp_path / "py", progress=False)
    (tmp_path / "s.toml").write_text(s.to_toml())
    subprocess.run([esaa, "run", tmp_path / "s.toml", "--in-process", "--out", tmp_path / "cli"],
                   check=True, capture_output=True)
    names = sorted(p.name for p in (tmp_path / "py").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert "done.json" in names and "tracking.png" in names
    assert (tmp_path / "py" / "trace.csv").read_bytes() == (tmp_path / "cli" / "trace.csv").read_bytes()
    assert r.out == tmp_path / "py"


def test_a_co_simulated_run_equals_the_in_process_one(tmp_path):
    s = pkg.Scenario("paper-case4", duration=1.0)
    cosim = pkg.run(s, progress=False)
    inproc = pkg.run(s, in_process=True, progress=False)
    for k in ["y", "y_hat", "y_ref", "u", "T"]:
        assert np.max(np.abs(cosim.trace[k] - inproc.trace[k])) <= 1e-9, k


def test_co_simulated_runs_one_after_another_share_the_controller_child():
    # Each call runs on a thread of its own that ends with it; the controller child the first
    # starts must outlive that thread (it once died with it: PR_SET_PDEATHSIG is per thread).
    for case in ["paper-case1", "paper-case2", "paper-case1"]:
        s = pkg.Scenario(case, duration=0.5)
        cosim = pkg.run(s, progress=False)
        inproc = pkg.run(s, in_process=True, progress=False)
        assert np.max(np.abs(cosim.trace["u"] - inproc.trace["u"])) <= 1e-9, case


def test_scenarios_from_text_dicts_and_keywords_are_the_same_scenario(tmp_path):
    case4 = pkg.Scenario("paper-case4")
    assert pkg.Scenario(case4.to_toml()) == case4
    assert pkg.Scenario(case4.to_dict()) == case4
    assert pkg.Scenario(**case4.to_dict()) == case4
    file = tmp_path / "c.toml"
    file.write_text(case4.to_toml())
    assert pkg.Scenario(file) == case4 == pkg.Scenario.load(str(file))
    changed = case4.replace(plant={"seed": 7}, **{"controller.R": 0.1})
    assert changed.to_dict()["plant"]["seed"] == 7 and changed.to_dict()["controller"]["R"] == 0.1
    assert changed.to_dict()["plant"]["actuators"] == 10  # the rest of the section stays


@pytest.mark.parametrize("make,field", [
    (lambda: pkg.Scenario("paper-case4", plant={"actuators": "ten"}), "plant.actuators"),
    (lambda: pkg.Scenario("paper-case4", plant={"colour": 1}), "plant.colour"),
    (lambda: pkg.Scenario("paper-case4", **{"controller.R": -1.0}), "controller.R"),
    (lambda: pkg.Scenario("paper-case4", duration=float("nan")), "duration"),
    (lambda: pkg.Scenario("paper-case4", plant={"actuators": 2**70}), "plant.actuators"),
    (lambda: pkg.Scenario("paper-case4", plant={"seed": object()}), "plant.seed"),
    (lambda: pkg.Scenario("paper-case9"), "paper-case9"),
    (lambda: pkg.care(np.eye(3), np.ones((3, 1)), np.eye(3), [[np.inf]]), "R"),
    (lambda: pkg.care(np.ones((3, 2)), np.ones((3, 1)), np.eye(3), np.eye(1)), "A"),
    (lambda: pkg.care(np.eye(3), np.ones((2, 1)), np.eye(3), np.eye(1)), "B"),
    (lambda: pkg.care(np.eye(3), np.ones((3, 1)), np.eye(2), np.eye(1)), "Q"),
    (lambda: pkg.care("abc", np.ones((3, 1)), np.eye(3), np.eye(1)), "A"),
    (lambda: pkg.care(np.ones(3), np.ones((3, 1)), np.eye(3), np.eye(1)), "A"),
    (lambda: pkg.tracker("paper-case4", [0]), "set"),
    (lambda: pkg.tracker("paper-case4", [1, 1]), "set"),
    (lambda: pkg.fmu("/nonexistent-dir/x.fmu", actuators=0), "actuators"),
    (lambda: pkg.Controller("paper-case4").tick("high"), "y"),
    (lambda: pkg.Controller("paper-case4").tick(float("nan")), "not finite"),
    (lambda: pkg.Controller("paper-case4").restore("{}"), "state"),
    (lambda: pkg.run("paper-case4", in_process=True, input_delay=10**6), "input_delay"),
    (lambda: pkg.sweep({"base": "paper-case4", "axes": {"plant.seed": "1"}}, "/tmp/x"), "axes"),
])
def test_bad_input_raises_a_value_error_naming_the_field(make, field):
    with pytest.raises(pkg.BadInput) as e:
        make()
    assert isinstance(e.value, ValueError)
    assert field in str(e.value), str(e.value)


def test_a_panic_in_rust_is_a_python_exception():
    with pytest.raises(BaseException) as e:
        pkg._native._panic()
    assert type(e.value).__name__ == "PanicException"
    # The interpreter and the package go on.
    assert pkg.care(-np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1)).residual < 1e-12


def test_care_matches_scipy_free_known_answer():
    # Scalar: a = 1, b = 1, q = 1, r = 1: x = 1 + sqrt(2).
    sol = pkg.care([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    assert abs(sol.X[0, 0] - (1 + np.sqrt(2))) < 1e-12
    assert abs(sol.K[0, 0] - (1 + np.sqrt(2))) < 1e-12


def test_the_controller_steps_a_loop_of_ones_own_like_the_run(tmp_path):
    s = pkg.Scenario("paper-case4", duration=0.3, plant={"noise": False})
    r = pkg.run(s, in_process=True, progress=False)
    c = pkg.Controller(s)
    assert c.plan["kstar"] == r.plan["kstar"]
    saved = None
    for k, y in enumerate(r.trace["y"]):
        if k == 100:
            saved = c.state()
        cmd = c.tick(y)
        assert np.array_equal(cmd.u, r.trace["u"][k]) and cmd.y_hat == r.trace["y_hat"][k], k
    # Restored mid-run, it answers the same again.
    c.restore(saved)
    assert c.step == 100
    assert np.array_equal(c.tick(r.trace["y"][100]).u, r.trace["u"][100])


def test_the_plan_phase1_and_tracker_agree():
    s = pkg.Scenario("paper-case4", duration=2.0)
    plan, p1 = pkg.plan(s), pkg.phase1(s)
    assert plan["phase1"] == p1 and plan["kstar"] == p1["kstar"]
    assert pkg.phase2(s) == plan["sets"]
    best = p1["steps"][plan["kstar"] - 1]
    t = pkg.tracker(s, best["set"])
    assert abs(t["cost"] - best["performance"]) <= 1e-9 * abs(best["performance"])
    # 2 s are too short for the gains to settle (one a step, until they do); 30 s are not.
    gains, converged = pkg.kalman(s)
    assert not converged and gains.shape == (2000, 4 * s.actuators)
    gains, converged = pkg.kalman("paper-case4")
    assert converged and 2000 < gains.shape[0] < 30000


def test_the_plant_fmu_written_from_python_simulates_in_fmpy(tmp_path):
    out = tmp_path / "plant.fmu"
    guid = pkg.fmu(out, actuators=4)
    md = fmpy.read_model_description(str(out))
    assert md.guid == guid and sum(v.name.startswith("u[") for v in md.modelVariables) == 4
    result = fmpy.simulate_fmu(str(out), stop_time=0.05, output_interval=1e-3)
    assert np.isfinite(result["y"]).all()
    cfmu = tmp_path / "controller.fmu"
    pkg.fmu(cfmu, controller=True, scenario="paper-case4", set={"endpoint": "tcp/x:1"},
            identifier="mine")
    assert fmpy.read_model_description(str(cfmu)).coSimulation.modelIdentifier == "mine"


def test_the_wheel_works_without_cargo_or_a_compiler(tmp_path):
    wheel = next((ROOT / "target" / "wheels").glob("esaa-*.whl"))
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    bin_dir = env_dir / "bin"
    # PATH holds the venv alone: no cargo, no cc, no linker.
    env = {"PATH": str(bin_dir), "HOME": os.environ.get("HOME", str(tmp_path))}
    for tool in ["cargo", "cc", "gcc", "rustc"]:
        assert subprocess.run(["/bin/sh", "-c", f"command -v {tool}"], env=env,
                              capture_output=True).returncode != 0, tool
    subprocess.run([bin_dir / "python", "-m", "pip", "install", "-q",
                    "--disable-pip-version-check", wheel], check=True, env=env)
    fmu_path = tmp_path / "p.fmu"
    subprocess.run([bin_dir / "python", "-c",
                    f"import esaa; esaa.fmu({str(fmu_path)!r}, actuators=10)"],
                   check=True, env=env, cwd=tmp_path)
    result = fmpy.simulate_fmu(str(fmu_path), stop_time=0.02, output_interval=1e-3)
    assert np.isfinite(result["y"]).all()
    o = subprocess.run([bin_dir / "esaa", "paper", "--out", tmp_path / "results"], env=env,
                       cwd=tmp_path, capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    assert "paper-case5" in o.stdout
    assert (tmp_path / "results" / "summary.json").is_file()
