"""The FMI 3.0 FMUs (`esaa fmu --fmi 3`) in fmpy: valid at n = 10 and 100, the plant equal to
the FMI 2.0 plant to the bit (the same model code behind the other ABI), its FMU states exact,
and its refusals typed and named. The 3.0 controller FMU beside it is held to the in-process run
in test_controller_fmu.py."""

import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import N, ROOT


@pytest.mark.parametrize("n", [10, 100])
@pytest.mark.parametrize("kind", ["plant", "controller"])
def test_fmpy_validates_the_fmi3_fmus(esaa, tmp_path, kind, n):
    out = tmp_path / f"{kind}{n}.fmu"
    extra = ["--controller"] if kind == "controller" else []
    subprocess.run([esaa, "fmu", "--fmi", "3", "--actuators", str(n), "--out", out, *extra],
                   check=True, capture_output=True, cwd=ROOT)
    assert validate_fmu(str(out)) == []
    md = read_model_description(str(out))
    assert md.fmiVersion == "3.0"
    arrays = {v.name: [int(d.start if d.start is not None else d.variable.start)
                       for d in v.dimensions] for v in md.modelVariables if v.dimensions}
    assert arrays["u"] == [n]
    assert arrays.get("T" if kind == "plant" else "g") == [n]
    if kind == "plant":  # the structural parameter counts the rows of every array
        structural = next(v for v in md.modelVariables if v.name == "actuators")
        assert (structural.type, structural.causality, structural.start) == (
            "UInt64", "structuralParameter", str(n))
        assert arrays["x"] == arrays["v"] == [n, 2]


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_fmpy_simulates_the_fmi3_plant_as_the_fmi2_plant_to_the_bit(fmu, fmu3):
    r2 = simulate_fmu(fmu, stop_time=1.0, step_size=1e-3, output_interval=1e-3)
    r3 = simulate_fmu(fmu3, stop_time=1.0, step_size=1e-3, output_interval=1e-3)
    assert r3.dtype["T"].shape == (N,)
    a = np.column_stack([r2["y"], r2["y_true"]] + [r2[f"T[{i}]"] for i in range(1, N + 1)])
    b = np.column_stack([r3["y"], r3["y_true"], r3["T"]])
    assert a.shape == b.shape == (1001, 2 + N)
    assert (bits(a) == bits(b)).all()


class Plant:
    """The plant FMU of either version in step mode, u and (y, y_true, T) by name; a 3.0 one
    re-sized to `n` actuators in configuration mode if given."""

    def __init__(self, path, tmp_path, name="p", n=None):
        md = read_model_description(path)
        self.v3 = md.fmiVersion == "3.0"
        cls = FMU3Slave if self.v3 else FMU2Slave
        self.fmu = cls(guid=md.guid, unzipDirectory=extract(path, str(tmp_path / name)),
                       modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.n = n or sum(1 for v in md.modelVariables if v.name.startswith("u[")) or N
        self.fmu.instantiate()
        if n is not None:
            self.fmu.enterConfigurationMode()
            self.fmu.setUInt64([self.vr["actuators"]], [n])
            self.fmu.exitConfigurationMode()
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t, u):
        if self.v3:
            self.fmu.setFloat64([self.vr["u"]], list(u))
        else:
            self.fmu.setReal([self.vr[f"u[{i}]"] for i in range(1, self.n + 1)], list(u))
        self.fmu.doStep(t, 1e-3)

    def outputs(self):
        if self.v3:
            return self.fmu.getFloat64([self.vr["y"], self.vr["y_true"], self.vr["T"]],
                                       nValues=2 + self.n)
        return self.fmu.getReal([self.vr[n] for n in ["y", "y_true"]]
                                + [self.vr[f"T[{i}]"] for i in range(1, self.n + 1)])


def forces(k, n=N):
    return [np.sin(0.01 * k + i) for i in range(n)]


@pytest.mark.parametrize("n", [1, 3, 25])
def test_the_fmi3_plant_resized_in_configuration_mode_is_the_fmi2_plant_made_for_that_size(
        esaa, fmu3, tmp_path, n):
    """`actuators` is a structural parameter (as the Reference-FMUs' StateSpace has them): the
    FMU made for 10 actuators, set to n in configuration mode, steps as the 2.0 plant
    packaged for n, to the bit, and its arrays hold n values (x and v n rows of 2)."""
    made = tmp_path / f"fmi2-{n}.fmu"
    subprocess.run([esaa, "fmu", "--actuators", str(n), "--out", made], check=True,
                   capture_output=True)
    p2, p3 = Plant(str(made), tmp_path, "p2"), Plant(fmu3, tmp_path, "p3", n=n)
    assert list(p3.fmu.getUInt64([p3.vr["actuators"]], nValues=1)) == [n]
    a, b = [], []
    for k in range(300):
        p2.step(k * 1e-3, forces(k, n))
        p3.step(k * 1e-3, forces(k, n))
        a.append(p2.outputs())
        b.append(p3.outputs())
    assert (bits(a) == bits(b)).all()
    x = p3.fmu.getFloat64([p3.vr["x"]], nValues=2 * n)
    x2 = p2.fmu.getReal([p2.vr[f"x[{j}]"] for j in range(1, 2 * n + 1)])
    assert (bits(x) == bits(x2)).all()
    for p in (p2, p3):
        p.fmu.terminate()
        p.fmu.freeInstance()


def test_the_fmi3_plant_refuses_a_bad_size_and_a_size_outside_configuration_mode(
        fmu3, tmp_path, capfd):
    md = read_model_description(fmu3)
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu3, str(tmp_path / "x")),
                  modelIdentifier="esaa_plant", instanceName="p")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    size = [vr["actuators"]]
    s.instantiate()
    with pytest.raises(Exception):  # not in configuration mode
        s.setUInt64(size, [5])
    s.enterConfigurationMode()
    for bad in (0, 201):
        with pytest.raises(Exception):
            s.setUInt64(size, [bad])
    with pytest.raises(Exception):  # only the structural parameter in configuration mode
        s.setFloat64([vr["k1"]], [5.0])
    with pytest.raises(Exception):  # the structural parameter is a UInt64
        s.setInt32(size, [5])
    s.exitConfigurationMode()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    assert list(s.getUInt64(size, nValues=1)) == [N]  # the refusals changed nothing
    logged = capfd.readouterr().out
    for message in ["set only in configuration mode", "actuators = 0, must be 1..=200",
                    "actuators = 201, must be 1..=200", "k1 cannot be set",
                    "the structural parameter, a variable of type UInt64"]:
        assert message in logged, message
    # fmi3Reset returns to the size the FMU was made with.
    s.reset()
    s.enterConfigurationMode()
    s.setUInt64(size, [4])
    s.exitConfigurationMode()
    s.reset()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    assert list(s.getUInt64(size, nValues=1)) == [N]
    s.terminate()
    s.freeInstance()


def test_the_fmi3_plant_stepped_with_forces_and_restored_from_a_serialized_state_is_the_fmi2_plant(
        fmu, fmu3, tmp_path):
    p2, p3 = Plant(fmu, tmp_path, "p2"), Plant(fmu3, tmp_path, "p3")
    a, b = [], []
    for k in range(1500):
        if k == 500:
            saved = p3.fmu.serializeFMUState(p3.fmu.getFMUState())
        p2.step(k * 1e-3, forces(k))
        p3.step(k * 1e-3, forces(k))
        a.append(p2.outputs())
        b.append(p3.outputs())
    assert (bits(a) == bits(b)).all()
    # Back to step 500 from the serialized bytes: the same 1000 steps again, to the bit.
    p3.fmu.setFMUState(p3.fmu.deserializeFMUState(saved))
    time = p3.fmu.getFloat64([0], nValues=1)[0]
    assert time == pytest.approx(0.5, abs=1e-12)
    again = []
    for k in range(500, 1500):
        p3.step(k * 1e-3, forces(k))
        again.append(p3.outputs())
    assert (bits(again) == bits(b[500:])).all()
    for p in (p2, p3):
        p.fmu.terminate()
        p.fmu.freeInstance()


def test_the_fmi3_plant_refuses_what_fmi3_forbids_and_says_why(fmu3, tmp_path, capfd):
    p = Plant(fmu3, tmp_path)
    u, t = p.vr["u"], p.vr["time"]
    with pytest.raises(Exception):  # an array of 10 given 3 values
        p.fmu.setFloat64([u], [1.0, 2.0, 3.0])
    with pytest.raises(Exception):  # the independent variable
        p.fmu.setFloat64([t], [1.0])
    with pytest.raises(Exception):  # no variable is an Int64
        p.fmu.getInt64([p.vr["seed"]], nValues=1)
    with pytest.raises(Exception):  # no event mode
        p.fmu.enterEventMode()
    with pytest.raises(Exception):  # a step from another time
        p.fmu.doStep(1.0, 1e-3)
    logged = capfd.readouterr().out
    for message in ["the 1 value references hold 10 values, but nValues is 3",
                    "time is the independent variable",
                    "fmi3GetInt64: this FMU has no variable of that type; 20 is seed, of type Int32",
                    "fmi3EnterEventMode: this FMU has no event mode",
                    "is not the instance's time"]:
        assert message in logged, message
    p.fmu.freeInstance()


def test_the_fmi3_plant_refuses_event_mode_at_instantiation(fmu3, tmp_path, capfd):
    md = read_model_description(fmu3)
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu3, str(tmp_path / "x")),
                  modelIdentifier="esaa_plant", instanceName="p")
    with pytest.raises(Exception):
        s.instantiate(eventModeUsed=True)
    assert "this FMU has no event mode" in capfd.readouterr().out


def test_the_fmi3_header_compiles_with_the_official_fmi3_headers_and_links(fmu3, tmp_path):
    import shutil
    import zipfile
    from pathlib import Path

    import fmpy

    cc = shutil.which("cc")
    assert cc, "a C compiler is needed for this check"
    official = Path(fmpy.__file__).parent / "c-code"
    with zipfile.ZipFile(fmu3) as z:
        z.extract("binaries/x86_64-linux/esaa_plant.so", tmp_path)
    so_dir = tmp_path / "binaries" / "x86_64-linux"
    exe = tmp_path / "check_header3"
    subprocess.run(
        [cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-I", ROOT / "include", "-I", official,
         ROOT / "tests" / "c" / "check_header3.c", "-L", so_dir, "-l:esaa_plant.so",
         f"-Wl,-rpath,{so_dir}", "-o", exe],
        check=True,
    )
    out = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "3.0 75 functions"


def test_the_python_package_writes_both_fmi3_fmus(tmp_path):
    import esaa

    plant, controller = tmp_path / "p.fmu", tmp_path / "c.fmu"
    token = esaa.fmu(plant, actuators=4, fmi=3)
    assert esaa.fmu(controller, controller=True, fmi=3)
    for path in (plant, controller):
        assert validate_fmu(str(path)) == []
    md = read_model_description(str(plant))
    assert (md.fmiVersion, md.instantiationToken) == ("3.0", token)
    with pytest.raises(esaa.BadInput, match="fmi: 4"):
        esaa.fmu(tmp_path / "x.fmu", fmi=4)
