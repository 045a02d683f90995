"""The controller FMU in real FMI masters beside the plant FMU: fmpy (Gauss-Seidel, controller
first: esaa's own lockstep), libcosim and ECOS (Jacobi: the plant gets each command one step
late), in the local mode and the remote mode (a controller service over Zenoh, also through a
router with mutual TLS and access control). Each trace equals the in-process run with the
matching input delay to 1e-9; faults end in the master's own error path, never in a hang."""

import ctypes
import glob
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import N, ROOT, start_controller
from esaa.slave import Slave

sys.path.insert(0, str(ROOT / "docs" / "systems"))
import cosimulate  # noqa: E402

SYSTEMS = ROOT / "docs" / "systems"
CASE4 = ROOT / "scenarios" / "paper-case4.toml"
STEPS = 30000  # 30 s at 1 ms


def quiet_scenario(tmp_path_factory):
    """Paper case 4 without noise (the plant FMU then runs with noise = false)."""
    path = tmp_path_factory.mktemp("quiet") / "quiet.toml"
    path.write_text(CASE4.read_text().replace("noise = true", "noise = false"))
    return path


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """name -> (scenario file, plant start values)."""
    return {"case4": (CASE4, {}), "quiet": (quiet_scenario(tmp_path_factory), {"noise": False}),
            "thermal": (ROOT / "scenarios" / "thermal.toml", {})}


@pytest.fixture(scope="module")
def controller_fmu(tmp_path_factory, esaa):
    out = tmp_path_factory.mktemp("cfmu") / "esaa_controller.fmu"
    subprocess.run([esaa, "fmu", "--controller", "--out", out], check=True, cwd=ROOT,
                   capture_output=True)
    return str(out)


@pytest.fixture(scope="module")
def controller_fmu3(tmp_path_factory, esaa):
    out = tmp_path_factory.mktemp("cfmu3") / "esaa_controller_fmi3.fmu"
    subprocess.run([esaa, "fmu", "--controller", "--fmi", "3", "--out", out], check=True,
                   cwd=ROOT, capture_output=True)
    return str(out)


@pytest.fixture
def pair(request, fmu, fmu3, controller_fmu, controller_fmu3):
    """(plant, controller) of the FMI version the test is parametrised with (`fmi`)."""
    return {2: (fmu, controller_fmu), 3: (fmu3, controller_fmu3)}[request.param]


@pytest.fixture(scope="module")
def references(tmp_path_factory, esaa, cases):
    """(case, input delay) -> the in-process trace (columns by name)."""
    done = {}

    def get(case, delay):
        if (case, delay) not in done:
            out = tmp_path_factory.mktemp(f"ref-{case}-{delay}")
            subprocess.run([esaa, "run", cases[case][0], "--in-process", "--input-delay",
                            str(delay), "--out", out], check=True, capture_output=True)
            done[case, delay] = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
        return done[case, delay]

    return get


def load(path, name):
    """An instantiated FMU (fmpy's slave of its version) and its value references by name."""
    s = Slave(path, name)
    return s.fmu, {n: v.valueReference for n, v in s.variables.items()}


def drained(p):
    """Reads the rest of `p`'s stderr, so it never blocks on a full pipe."""
    threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()
    return p


@pytest.fixture(scope="module")
def service(esaa):
    """A controller service on loopback: its endpoint."""
    p, endpoint = start_controller(esaa, "--quiet")
    drained(p)
    yield endpoint
    p.kill()
    p.wait()


def assert_gauss_seidel(rows, ref):
    """Rows (t, y, y_true, u...) of a controller-first master against the reference."""
    a = np.array(rows)
    u = np.stack([ref[f"u{i}"] for i in range(1, N + 1)], axis=1)
    assert a.shape == (len(ref), 3 + N)
    assert np.max(np.abs(a[:, 1] - ref["y"])) <= 1e-9
    assert np.max(np.abs(a[:, 2] - ref["y_true"])) <= 1e-9
    assert np.max(np.abs(a[:, 3:] - u)) <= 1e-9


def assert_jacobi(after, ref):
    """Values read after each step of a Jacobi master, (y, y_true, controller's u...): the
    plant is then at t_(k+1), the controller's outputs are command(k)."""
    a = np.array(after)
    u = np.stack([ref[f"u{i}"] for i in range(1, N + 1)], axis=1)
    assert a.shape == (len(ref), 2 + N)
    assert np.max(np.abs(a[:-1, 0] - ref["y"][1:])) <= 1e-9
    assert np.max(np.abs(a[:-1, 1] - ref["y_true"][1:])) <= 1e-9
    assert np.max(np.abs(a[:, 2:] - u)) <= 1e-9


def test_fmpy_validates_the_controller_fmu(controller_fmu):
    assert validate_fmu(controller_fmu) == []


@pytest.mark.parametrize("pair", [2, 3], indirect=True, ids=["fmi2", "fmi3"])
@pytest.mark.parametrize("mode", ["local", "remote"])
@pytest.mark.parametrize("case", ["case4", "quiet", "thermal"])
def test_fmpy_gauss_seidel_equals_the_in_process_run(pair, cases, references, service, mode,
                                                     case):
    scenario, plant = cases[case]
    strings = {"scenario": str(scenario)}
    if mode == "remote":
        strings["endpoint"] = service
    rows = cosimulate.run(*pair, STEPS, strings, plant)
    assert_gauss_seidel(rows, references(case, 0))


def test_a_controller_fmu_packaged_with_its_endpoint_runs_remote_without_setting_a_string(
        esaa, tmp_path, fmu, references, service, capfd):
    """For masters that cannot set a String parameter (cofmpy): `esaa fmu --controller --set`."""
    packaged = tmp_path / "remote.fmu"
    subprocess.run([esaa, "fmu", "--controller", "--set", f"endpoint={service}", "--out",
                    packaged], check=True, capture_output=True)
    rows = cosimulate.run(fmu, str(packaged), 2000)
    ref = references("case4", 0)
    assert np.max(np.abs(np.array(rows)[:, 2] - ref["y_true"][:2000])) <= 1e-9
    assert "run on controller" in capfd.readouterr().out  # the remote mode, not the local


@pytest.mark.parametrize("pair", [2, 3], indirect=True, ids=["fmi2", "fmi3"])
def test_fmpy_jacobi_equals_the_in_process_run_with_a_step_of_delay(pair, cases, references):
    rows = np.array(cosimulate.run(*pair, STEPS, order="jacobi"))
    ref = references("case4", 1)
    assert np.max(np.abs(rows[:, 1] - ref["y"])) <= 1e-9
    assert np.max(np.abs(rows[:, 2] - ref["y_true"])) <= 1e-9
    # The plant was given command(k - 1) over step k (nothing at step 0).
    u = np.stack([ref[f"u{i}"] for i in range(1, N + 1)], axis=1)
    assert np.max(np.abs(rows[1:, 3:] - u[:-1])) <= 1e-9 and not rows[0, 3:].any()


def toolbox(tool, *args, cwd):
    """A command of the FMU Manipulation Toolbox (installed beside this interpreter): its log.
    It must succeed."""
    p = subprocess.run([Path(sys.executable).parent / tool, *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout + p.stderr


@pytest.mark.parametrize("pair", [2, 3], indirect=True, ids=["fmi2", "fmi3"])
def test_the_fmu_manipulation_toolbox_finds_both_fmus_compliant(pair, tmp_path):
    for path in pair:
        log = toolbox("fmutool", "-input", path, "-check", cwd=tmp_path)
        version = read_model_description(path).fmiVersion[0]
        assert f"This FMU seems to be compliant with FMI-{version}.0." in log, log
        assert f"No semantic error against the FMI-{version} standard." in log, log


@pytest.mark.parametrize("plant,controller,container,sequential,delay", [
    # The 2.0 plant's u[1..n] linked to the 3.0 controller's array u, in a 3.0 container:
    (2, 3, 3, False, 1),  # its parallel mode is Jacobi: one step of delay
    (2, 3, 3, True, 0),   # its sequential mode, controller first: Gauss-Seidel
    (2, 2, 2, False, 1),  # a 2.0 container exposes no array aggregate: y alone
], ids=["fmi2-plant-fmi3-controller", "fmi2-plant-fmi3-controller-sequential", "fmi2"])
def test_a_toolbox_container_of_both_fmus_equals_the_in_process_run(
        tmp_path, fmu, fmu3, controller_fmu, controller_fmu3, references, plant, controller,
        container, sequential, delay):
    """docs/systems/container.csv: the two FMUs in one FMU by `fmucontainer`, which fmpy runs."""
    shutil.copy({2: fmu, 3: fmu3}[plant], tmp_path / "plant.fmu")
    shutil.copy({2: controller_fmu, 3: controller_fmu3}[controller], tmp_path / "controller.fmu")
    shutil.copy(SYSTEMS / "container.csv", tmp_path)
    toolbox("fmucontainer", "-container", "container.csv:0.001", "-fmi", container,
            "-no-auto-input", "-no-auto-output", *["-sequential"] * sequential, cwd=tmp_path)
    outputs = ["y", "y_true"] + ["u"] * (container == 3)
    res = simulate_fmu(str(tmp_path / "container.fmu"), stop_time=STEPS * 1e-3,
                       step_size=1e-3, output_interval=1e-3, output=outputs)
    ref = references("case4", delay)
    assert len(res) == STEPS + 1  # t = 0 .. 30 s
    for name in ("y", "y_true"):
        assert np.max(np.abs(res[name][:-1] - ref[name])) <= 1e-9
    if container == 3:  # the controller's u, read after the step that made it
        u = np.stack([ref[f"u{i}"] for i in range(1, N + 1)], axis=1)
        assert np.max(np.abs(res["u"][1:] - u)) <= 1e-9


def test_the_toolbox_refuses_the_fmi3_plant_whose_arrays_a_structural_parameter_sizes(
        tmp_path, fmu3, controller_fmu3):
    """The Toolbox 2.0 links no port sized by a structural parameter (its `size()` says so);
    the 3.0 plant's arrays are (docs/fmi3.md), so it refuses the container, saying why."""
    shutil.copy(fmu3, tmp_path / "plant.fmu")
    shutil.copy(controller_fmu3, tmp_path / "controller.fmu")
    shutil.copy(SYSTEMS / "container.csv", tmp_path)
    p = subprocess.run([Path(sys.executable).parent / "fmucontainer", "-container",
                        "container.csv:0.001", "-fmi", "3", "-no-auto-input", "-no-auto-output"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert p.returncode != 0
    assert "failed to connect Port controller.fmu/u to Port plant.fmu/u" in p.stdout + p.stderr
    assert not (tmp_path / "container.fmu").exists()


def system(tmp_path, fmu, controller_fmu):
    """The committed OSP and SSP system files beside the two FMUs, as a user sets them up."""
    shutil.copy(SYSTEMS / "OspSystemStructure.xml", tmp_path)
    shutil.copy(fmu, tmp_path / "esaa_plant.fmu")
    shutil.copy(controller_fmu, tmp_path / "esaa_controller.fmu")
    ssp = tmp_path / "ssp"
    (ssp / "resources").mkdir(parents=True)
    shutil.copy(SYSTEMS / "SystemStructure.ssd", ssp)
    shutil.copy(fmu, ssp / "resources" / "esaa_plant.fmu")
    shutil.copy(controller_fmu, ssp / "resources" / "esaa_controller.fmu")
    return tmp_path


def libcosim_run(folder, steps, strings=None, plant_starts=None):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_osp_config_file(str(folder))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    plant = execution.slave_index_from_instance_name("plant")
    controller = execution.slave_index_from_instance_name("controller")
    names = {v.name.decode(): v.reference for v in execution.slave_variables(controller)}
    for name, value in (strings or {}).items():
        execution.string_initial_value(controller, names[name], value)
    pnames = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}
    for name, value in (plant_starts or {}).items():
        execution.boolean_initial_value(plant, pnames[name], value)
    u = [names[f"u[{i}]"] for i in range(1, N + 1)]
    after = []
    for _ in range(steps):
        assert execution.step(1)
        after.append(observer.last_real_values(plant, [pnames["y"], pnames["y_true"]])
                     + observer.last_real_values(controller, u))
    return after


@pytest.mark.parametrize("mode", ["local", "remote"])
@pytest.mark.parametrize("case", ["case4", "quiet"])
def test_libcosim_equals_the_in_process_run_with_a_step_of_delay(tmp_path, fmu, controller_fmu,
                                                                 cases, references, service,
                                                                 mode, case):
    scenario, plant = cases[case]
    strings = {"scenario": str(scenario)}
    if mode == "remote":
        strings["endpoint"] = service
    after = libcosim_run(system(tmp_path, fmu, controller_fmu), STEPS, strings, plant)
    assert_jacobi(after, references(case, 1))


def ecos():
    # ecospy's libecosc.so needs libtbb.so.12, which the pinned tbb wheel puts in the venv's lib/.
    tbb = sorted(glob.glob(f"{sys.prefix}/lib/libtbb.so.12*"))
    assert tbb, f"libtbb.so.12 not in {sys.prefix}/lib (the tbb wheel of requirements.txt)"
    ctypes.CDLL(tbb[0], mode=ctypes.RTLD_GLOBAL)
    import ecospy

    return ecospy


def ecos_run(sim, steps, arrays):
    """Steps an initialised ECOS simulation; per array the values after each step."""
    after = {a: [] for a in arrays}
    for _ in range(steps):
        sim.step(1)
        for plant, controller in arrays.items():
            after[plant].append([sim.get_real(f"{plant}::y"), sim.get_real(f"{plant}::y_true")]
                                + [sim.get_real(f"{controller}::u[{i}]") for i in range(1, N + 1)])
    return after


@pytest.mark.parametrize("mode", ["local", "remote"])
@pytest.mark.parametrize("case", ["case4", "quiet"])
def test_ecos_from_the_ssp_equals_the_in_process_run_with_a_step_of_delay(
        tmp_path, fmu, controller_fmu, cases, references, service, mode, case):
    scenario, plant = cases[case]
    folder = system(tmp_path, fmu, controller_fmu)
    with ecos().EcosSimulation(ssp_path=str(folder / "ssp"), step_size=1e-3) as sim:
        sim.set_string("controller::scenario", str(scenario))
        if mode == "remote":
            sim.set_string("controller::endpoint", service)
        for name, value in plant.items():
            sim.set_bool(f"plant::{name}", value)
        sim.init()
        after = ecos_run(sim, STEPS, {"plant": "controller"})["plant"]
        sim.terminate()
    assert_jacobi(after, references(case, 1))


def test_two_arrays_in_one_ecos_system_run_independently_on_the_service(
        fmu, controller_fmu, cases, references, service):
    """Two plants and two controller FMUs in one process, each its own remote run."""
    e = ecos()
    with e.EcosSimulationStructure() as ss:
        for k in ("a", "b"):
            ss.add_model(f"plant_{k}", fmu)
            ss.add_model(f"controller_{k}", controller_fmu)
            ss.make_real_connection(f"plant_{k}::y", f"controller_{k}::y")
            for i in range(1, N + 1):
                ss.make_real_connection(f"controller_{k}::u[{i}]", f"plant_{k}::u[{i}]")
        with e.EcosSimulation(structure=ss, step_size=1e-3) as sim:
            sim.set_string("controller_b::scenario", str(cases["quiet"][0]))
            sim.set_bool("plant_b::noise", False)
            for k in ("a", "b"):
                sim.set_string(f"controller_{k}::endpoint", service)
            sim.init()
            after = ecos_run(sim, STEPS, {"plant_a": "controller_a", "plant_b": "controller_b"})
            sim.terminate()
    assert_jacobi(after["plant_a"], references("case4", 1))
    assert_jacobi(after["plant_b"], references("quiet", 1))


def test_two_arrays_in_one_libcosim_execution_run_independently(fmu, controller_fmu, cases,
                                                               references):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    execution = CosimExecution.from_step_size(step_size=int(1e6))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    index = {}
    for k in ("a", "b"):
        for role, path in (("plant", fmu), ("controller", controller_fmu)):
            index[role, k] = execution.add_local_slave(
                local_slave=CosimLocalSlave(fmu_path=path, instance_name=f"{role}_{k}"))
    names = {v.name.decode(): v.reference for v in execution.slave_variables(index["controller", "a"])}
    pnames = {v.name.decode(): v.reference for v in execution.slave_variables(index["plant", "a"])}
    for k in ("a", "b"):
        execution.connect_real_variables(index["plant", k], pnames["y"], index["controller", k],
                                         names["y"])
        for i in range(1, N + 1):
            execution.connect_real_variables(index["controller", k], names[f"u[{i}]"],
                                             index["plant", k], pnames[f"u[{i}]"])
    execution.string_initial_value(index["controller", "b"], names["scenario"], str(cases["quiet"][0]))
    execution.boolean_initial_value(index["plant", "b"], pnames["noise"], False)
    u = [names[f"u[{i}]"] for i in range(1, N + 1)]
    after = {"a": [], "b": []}
    for _ in range(STEPS):
        assert execution.step(1)
        for k in ("a", "b"):
            after[k].append(observer.last_real_values(index["plant", k], [pnames["y"], pnames["y_true"]])
                            + observer.last_real_values(index["controller", k], u))
    assert_jacobi(after["a"], references("case4", 1))
    assert_jacobi(after["b"], references("quiet", 1))


def test_a_bad_scenario_parameter_fails_initialisation_naming_the_field(fmu, controller_fmu, capfd):
    bad = CASE4.read_text().replace("duration = 30.0", "duration = -1.0")
    with pytest.raises(FMICallException):
        cosimulate.run(fmu, controller_fmu, 10, {"scenario": bad})
    err = capfd.readouterr()
    assert "parameter scenario" in err.out + err.err and "duration" in err.out + err.err


def test_fmu_states_restore_the_local_controller_exactly(controller_fmu):
    c, v = load(controller_fmu, "c")
    c.setupExperiment(startTime=0.0)
    c.enterInitializationMode()
    c.exitInitializationMode()
    u = [v[f"u[{i}]"] for i in range(1, N + 1)]

    def steps(k0, count):
        out = []
        for k in range(k0, k0 + count):
            c.setReal([v["y"]], [np.sin(k * 1e-3)])
            c.doStep(k * 1e-3, 1e-3)
            out.append(c.getReal(u))
        return out

    steps(0, 500)
    state = c.getFMUstate()
    serialized = c.serializeFMUstate(state)
    first = steps(500, 500)
    c.setFMUstate(state)
    assert steps(500, 500) == first
    restored = c.deSerializeFMUstate(serialized)
    c.setFMUstate(restored)
    assert steps(500, 500) == first
    c.freeFMUstate(state)
    c.freeFMUstate(restored)
    c.terminate()
    c.freeInstance()


@pytest.mark.parametrize("fault", ["killed", "frozen"])
def test_a_controller_service_lost_mid_run_fails_the_next_step_within_the_command_timeout(
        esaa, fmu, controller_fmu, capfd, fault):
    """fmpy's error path: the doStep returns fmi2Error with the reason and fmpy raises. A killed
    service's token goes at once; a frozen one (SIGSTOP) is noticed by the command timeout."""
    import signal

    p, endpoint = start_controller(esaa, "--quiet")
    drained(p)
    rows = []
    took = None
    plant, pv = load(fmu, "plant")
    c, cv = load(controller_fmu, "controller")
    try:
        c.setString([cv["endpoint"]], [endpoint])
        for f in (plant, c):
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
        u = [cv[f"u[{i}]"] for i in range(1, N + 1)]
        with pytest.raises(FMICallException):
            for k in range(STEPS):
                if k == 1000:
                    if fault == "killed":
                        p.kill()
                        p.wait()
                    else:
                        p.send_signal(signal.SIGSTOP)
                c.setReal([cv["y"]], plant.getReal([pv["y"]]))
                started = time.monotonic()
                try:
                    c.doStep(k * 1e-3, 1e-3)
                finally:
                    took = time.monotonic() - started
                plant.setReal([pv[f"u[{i}]"] for i in range(1, N + 1)], c.getReal(u))
                plant.doStep(k * 1e-3, 1e-3)
                rows.append(k)
        # The failing step ended within the command timeout (1 s) and a margin for a loaded machine.
        assert took < 1.0 + 2.0
        assert len(rows) == 1000
        log = capfd.readouterr().out
        assert "fmi2DoStep: step 1000" in log, log
        if fault == "frozen":
            assert "no command from the controller within 1.000 s" in log, log
    finally:
        p.kill()
        p.wait()
        for f in (plant, c):
            f.freeInstance()


def test_terminate_ends_the_run_on_the_service(esaa, fmu, controller_fmu):
    """A service of capacity 1 takes a second FMU's run once the first has terminated, while the
    first instance (its session, its token) is still alive."""
    p, endpoint = start_controller(esaa, "--quiet", "--capacity", "1")
    drained(p)
    instances = []
    try:
        for name in ("first", "second"):
            c, cv = load(controller_fmu, name)
            instances.append(c)
            c.setString([cv["endpoint"]], [endpoint])
            c.setReal([cv["controller_timeout"]], [10.0])
            c.setupExperiment(startTime=0.0)
            c.enterInitializationMode()
            c.exitInitializationMode()
            c.setReal([cv["y"]], [0.1])
            c.doStep(0.0, 1e-3)
            c.terminate()
    finally:
        for c in instances:
            c.freeInstance()
        p.kill()
        p.wait()


def test_ecos_steps_on_past_a_lost_controller_service_with_the_actuators_released(
        esaa, tmp_path, fmu, controller_fmu):
    """ECOS's error path: its step ignores the controller FMU's fmi2Error and goes on, so the
    FMU releases the actuators (zero force, no active set) instead of holding the last command."""
    import os
    import signal

    folder = system(tmp_path, fmu, controller_fmu)
    p, endpoint = start_controller(esaa, "--quiet")
    drained(p)
    try:
        with ecos().EcosSimulation(ssp_path=str(folder / "ssp"), step_size=1e-3) as sim:
            sim.set_string("controller::endpoint", endpoint)
            sim.init()
            sim.step(1000)
            assert any(sim.get_real(f"controller::u[{i}]") != 0 for i in range(1, N + 1))
            os.kill(p.pid, signal.SIGKILL)
            p.wait()
            sim.step(10)
            assert sim.get_time() == pytest.approx(1.010)  # ECOS went on
            assert all(sim.get_real(f"controller::u[{i}]") == 0 for i in range(1, N + 1))
            assert sim.get_real("controller::active") == 0
            sim.terminate()
    finally:
        p.kill()
        p.wait()


def test_ecos_ignores_a_failed_initialisation_and_the_ok_output_shows_it(tmp_path, fmu,
                                                                        controller_fmu):
    """ECOS's init() returns True although the controller FMU's fmi2ExitInitializationMode
    failed, and steps on with zero force: the `ok` output is what an ECOS user asserts on."""
    folder = system(tmp_path, fmu, controller_fmu)
    bad = CASE4.read_text().replace("duration = 30.0", "duration = -1.0")
    with ecos().EcosSimulation(ssp_path=str(folder / "ssp"), step_size=1e-3) as sim:
        sim.set_string("controller::scenario", bad)
        sim.init()  # ECOS's own verdict, which this test does not rely on
        sim.step(10)
        assert sim.get_real("controller::ok") == 0
        assert all(sim.get_real(f"controller::u[{i}]") == 0 for i in range(1, N + 1))
        sim.terminate()
    with ecos().EcosSimulation(ssp_path=str(folder / "ssp"), step_size=1e-3) as sim:
        sim.init()
        sim.step(10)
        assert sim.get_real("controller::ok") == 1
        sim.terminate()


LIBCOSIM_FAULT = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
execution = CosimExecution.from_osp_config_file(sys.argv[1])
c = execution.slave_index_from_instance_name("controller")
names = {v.name.decode(): v.reference for v in execution.slave_variables(c)}
execution.string_initial_value(c, names["endpoint"], sys.argv[2])
ok = execution.step(1000)
print("stepped", ok, flush=True)
sys.stdin.readline()  # the test kills the controller service now
ok = execution.step(30000)
print("after the kill", ok, execution.status().error_code, flush=True)
"""


def test_libcosim_reports_a_killed_controller_service_as_an_error(esaa, tmp_path, fmu,
                                                                  controller_fmu):
    """libcosim's error path: its step returns failure (or, as libcosimpy may, the process
    aborts); either way the master stops within the command timeout and never succeeds."""
    folder = system(tmp_path, fmu, controller_fmu)
    p, endpoint = start_controller(esaa, "--quiet")
    drained(p)
    master = subprocess.Popen([sys.executable, "-c", LIBCOSIM_FAULT, str(folder), endpoint],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert master.stdout.readline().strip() == "stepped True"
        p.kill()
        p.wait()
        master.stdin.write("\n")
        master.stdin.flush()
        out, _ = master.communicate(timeout=60)
        assert master.returncode != 0 or "after the kill False" in out, out
    finally:
        p.kill()
        master.kill()


@pytest.fixture(scope="module")
def secured(tmp_path_factory, esaa):
    """A router with mutual TLS and the access control of docs/secure, and a controller behind
    it holding the controller certificate: (certificates folder, the router's endpoint)."""
    certs = tmp_path_factory.mktemp("secure") / "certs"
    subprocess.run(["bash", ROOT / "docs" / "secure" / "make-certs.sh", certs], check=True,
                   capture_output=True)

    def tls(role):
        return ["--tls-ca", certs / "ca.pem", "--tls-cert", certs / f"{role}.pem",
                "--tls-key", certs / f"{role}.key"]

    router, at = start_controller(esaa, "--zenoh-config", ROOT / "docs" / "secure" / "router.json5",
                                  *tls("router"), listen="tls/localhost:0", command="router")
    drained(router)
    endpoint = "tls/localhost:" + at.rsplit(":", 1)[1]
    controller = drained(subprocess.Popen(
        [esaa, "controller", "--quiet", "--connect", endpoint, "--zenoh-config",
         ROOT / "docs" / "secure" / "peer.json5", *tls("controller")],
        stderr=subprocess.PIPE, text=True))
    yield certs, endpoint
    for p in (controller, router):
        p.kill()
        p.wait()


def secure_strings(certs, endpoint, role):
    return {"endpoint": endpoint, "zenoh_config": str(ROOT / "docs" / "secure" / "peer.json5"),
            "tls_ca": str(certs / "ca.pem"), "tls_cert": str(certs / f"{role}.pem"),
            "tls_key": str(certs / f"{role}.key")}


def test_the_remote_mode_through_a_router_with_mutual_tls_equals_the_local_mode(
        fmu, controller_fmu, references, secured):
    certs, endpoint = secured
    rows = cosimulate.run(fmu, controller_fmu, STEPS, secure_strings(certs, endpoint, "master"))
    assert_gauss_seidel(rows, references("case4", 0))


@pytest.mark.parametrize("role", ["intruder", "none"])
def test_a_controller_fmu_without_a_valid_certificate_reaches_no_controller_and_says_so(
        fmu, controller_fmu, secured, capfd, role):
    """The intruder's certificate is valid but may declare nothing; without one the TLS link is
    refused. Either way initialisation fails, within the controller timeout, with the reason."""
    certs, endpoint = secured
    strings = secure_strings(certs, endpoint, "intruder")
    if role == "none":
        del strings["tls_cert"], strings["tls_key"]
    c, cv = load(controller_fmu, "controller")
    try:
        for name, value in strings.items():
            c.setString([cv[name]], [value])
        c.setReal([cv["controller_timeout"]], [3.0])
        c.setupExperiment(startTime=0.0)
        c.enterInitializationMode()
        started = time.monotonic()
        with pytest.raises(FMICallException):
            c.exitInitializationMode()
        assert time.monotonic() - started < 3.0 + 10.0
    finally:
        c.freeInstance()
    log = capfd.readouterr()
    assert "remote mode:" in log.out + log.err, log
