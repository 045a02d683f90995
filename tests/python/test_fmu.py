"""The packaged plant FMU in third-party FMI tools: fmpy (validation, simulation, misuse),
OSP libcosim, and a C compiler holding the header to the official FMI 2.0 declarations."""

import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import N, OUTPUTS, ROOT, fmpy_input, replay, schedule

STOP = 0.12


def test_fmpy_validates_the_fmu(fmu):
    assert validate_fmu(fmu) == []
    md = fmpy.read_model_description(fmu)
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    names = {v.name for v in md.modelVariables}
    assert {"y", "y_true", "T[10]", "u[10]", "x[20]", "v[20]", "V", "W", "seed", "noise", "u_max"} <= names


def simulate(fmu, rows, interval, start_values):
    return fmpy.simulate_fmu(
        fmu,
        stop_time=STOP,
        output_interval=interval,
        input=fmpy_input(rows, STOP),
        start_values=start_values,
        output=OUTPUTS,
    )


def compare(result, ref, tol):
    """Every sample of `result` against the reference sample at the same time."""
    t_ref = ref["time"]
    matched = 0
    for row in result:
        k = np.argmin(np.abs(t_ref - row["time"]))
        if abs(t_ref[k] - row["time"]) > 1e-12:
            continue  # a point the reference did not sample (finer master step)
        matched += 1
        for name in OUTPUTS:
            assert abs(row[name] - ref[name][k]) <= tol, f"{name} at t = {row['time']}: {row[name]} vs {ref[name][k]}"
    return matched


def test_noise_off_equals_in_process_stepping(fmu, esaa, tmp_path):
    rows = schedule()
    ref = replay(esaa, rows, ["noise=false"], STOP, tmp_path)
    res = simulate(fmu, rows, 1e-3, {"noise": False})
    # fmpy shortened its steps to land on the off-grid force changes.
    assert any(math.isclose(t, 0.0123) for t in res["time"])
    assert len(res) == len(ref["time"])
    assert compare(res, ref, 1e-12) == len(res)
    assert np.max(np.abs(res["y_true"])) > 0.01


@pytest.mark.parametrize("interval", [1e-3, 5e-4, 2e-3])
def test_noise_on_gives_the_same_seeded_sequence_whatever_the_step(fmu, esaa, tmp_path, interval):
    rows = schedule(1)
    ref = replay(esaa, rows, ["seed=7"], STOP, tmp_path)
    res = simulate(fmu, rows, interval, {"seed": 7})
    matched = compare(res, ref, 1e-12)
    assert matched >= STOP / max(interval, 1e-3)
    assert np.std(res["y"] - res["y_true"]) > 0.05  # measurement noise is on (W = 0.01 cm²)


def test_libcosim_runs_the_fmu_in_an_execution(fmu, esaa, tmp_path):
    from libcosimpy.CosimEnums import CosimErrorCode, CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(1e6))  # 1 ms in ns
    plant = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=fmu, instance_name="plant"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    execution.boolean_initial_value(plant, 30, False)  # noise
    execution.real_initial_value(plant, 1001, 0.343)  # u[1]
    assert execution.simulate_until(target_time=int(0.5e9))
    status = execution.status()
    assert CosimErrorCode(status.error_code) == CosimErrorCode.SUCCESS
    assert CosimExecutionState(status.state) != CosimExecutionState.ERROR
    y_true, t1 = observer.last_real_values(plant, [41, 2001])
    rows = [(0.0, [0.343] + [0.0] * (N - 1))]
    ref = replay(esaa, rows, ["noise=false"], 0.5, tmp_path)
    assert abs(y_true - ref["y_true"][-1]) <= 1e-12
    assert abs(t1 - ref["T[1]"][-1]) <= 1e-12


def test_ecos_runs_two_plant_instances_equal_to_fmpy(fmu):
    """ECOS unloads and reloads the FMU's library when it instantiates the second instance while
    the first is alive: both must go on working and give fmpy's numbers."""
    import ctypes
    import sys

    # ecospy's libecosc.so needs libtbb.so.12, which the pinned tbb wheel puts in the venv's lib/.
    tbb = sorted((Path(sys.prefix) / "lib").glob("libtbb.so.12*"))
    assert tbb, f"libtbb.so.12 not in {sys.prefix}/lib (the tbb wheel of requirements.txt)"
    ctypes.CDLL(str(tbb[0]), mode=ctypes.RTLD_GLOBAL)
    from ecospy import EcosSimulation, EcosSimulationStructure

    stop = 0.5
    starts = {"quiet": {"noise": False, "u[1]": 0.343}, "noisy": {"seed": 7, "u[3]": 0.2}}
    with EcosSimulationStructure() as ss:
        for name in starts:
            ss.add_model(name, fmu)
        ss.add_parameter_set(
            "init", {f"{name}::{var}": value for name, values in starts.items() for var, value in values.items()}
        )
        with EcosSimulation(structure=ss, step_size=1e-3) as sim:
            sim.init(parameter_set="init")
            sim.step(500)  # 1 ms steps to stop
            assert abs(sim.get_time() - stop) < 1e-9
            got = {name: [sim.get_real(f"{name}::{v}") for v in ("y", "y_true", "T[1]", "T[3]")] for name in starts}
            sim.terminate()
    for name, values in starts.items():
        ref = fmpy.simulate_fmu(
            fmu, stop_time=stop, step_size=1e-3, output_interval=1e-3, start_values=values,
            output=["y", "y_true", "T[1]", "T[3]"],
        )
        want = [ref[v][-1] for v in ("y", "y_true", "T[1]", "T[3]")]
        assert got[name] == pytest.approx(want, abs=1e-12), name


def test_header_compiles_with_the_official_fmi2_headers_and_links(fmu, tmp_path):
    cc = shutil.which("cc")
    assert cc, "a C compiler is needed for this check"
    official = Path(fmpy.__file__).parent / "c-code"
    lib = tmp_path / "lib"
    with zipfile.ZipFile(fmu) as z:
        z.extract("binaries/linux64/esaa_plant.so", lib)
    so_dir = lib / "binaries" / "linux64"
    exe = tmp_path / "check_header"
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-I", ROOT / "include", "-I", official,
         ROOT / "tests" / "c" / "check_header.c", "-L", so_dir, "-l:esaa_plant.so",
         f"-Wl,-rpath,{so_dir}", "-o", exe],
        check=True,
    )
    out = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "2.0 default 34 functions"


@pytest.fixture
def slave(fmu, tmp_path):
    md = fmpy.read_model_description(fmu)
    unzipped = fmpy.extract(fmu, str(tmp_path / "unzipped"))
    made = []

    def make(name="plant", guid=None):
        s = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        made.append(s)
        return s

    yield make
    for s in made:
        try:
            s.freeInstance()
        except Exception:
            pass


def test_misuse_through_fmpy_gets_a_status_and_a_reason(slave, capfd):
    s = slave()
    s.instantiate()
    with pytest.raises(FMICallException) as e:
        s.doStep(0.0, 1e-3)
    assert e.value.status == 3  # fmi2Error
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([1001], [float("nan")])
    with pytest.raises(FMICallException):
        s.doStep(0.5, 1e-3)
    s.doStep(0.0, 1e-3)
    assert s.getReal([1001]) == [0.0]
    s.terminate()
    with pytest.raises(FMICallException):
        s.doStep(1e-3, 1e-3)
    out = capfd.readouterr().out
    assert "fmi2DoStep must not be called in the instantiated state" in out
    assert "u[1] = NaN is not finite" in out


def test_a_wrong_guid_is_refused(slave):
    s = slave(guid="{00000000-0000-0000-0000-000000000001}")
    with pytest.raises(Exception):
        s.instantiate()
