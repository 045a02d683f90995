"""An external plant swapped in by a scenario setting alone: a pythonfmu FMU of the chain with
stiffening springs (plants/stiff_chain.py), run by the Rust master against the Rust controller."""

import json
import subprocess

from conftest import ROOT


def test_the_stiffening_plant_fmu_runs_to_the_end_and_is_tracked(esaa, tmp_path):
    scenario = subprocess.run([ROOT / "scripts" / "build-external-fmu.sh"], check=True, cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    out = tmp_path / "external"
    subprocess.run([esaa, "run", ROOT / scenario, "--out", out], check=True, cwd=ROOT)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["error"] is None
    assert metrics["steps"] == 10_000
    print(f"external stiffening plant: MSE true {metrics['mse_true_cm2']:.5f} cm2, "
          f"MSE est {metrics['mse_est_cm2']:.5f} cm2, K* {metrics['kstar']}")
    # Tracks the 1 cm sinusoid: mean squared error well below 1% of the reference power (0.5).
    assert metrics["mse_true_cm2"] < 0.005


def test_an_fmi3_plant_esaa_did_not_make_runs_as_its_fmi2_twin(esaa, tmp_path):
    """The same external model packaged by pythonfmu3 as FMI 3.0 (plants/stiff_chain3.py):
    `esaa run` over Zenoh gives the 2.0 pythonfmu plant's trace to the byte; the importer found
    the version in the description, the scenario changed nothing but the path."""
    scenario = subprocess.run([ROOT / "scripts" / "build-external-fmu.sh"], check=True, cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    three = ROOT / "target" / "fmus" / "external-stiff-chain3.toml"
    traces = []
    for file, name in [(ROOT / scenario, "fmi2"), (three, "fmi3")]:
        short = tmp_path / f"{name}.toml"
        text = (ROOT / file).read_text().replace("duration = 10.0", "duration = 2.0")
        short.write_text(text.replace('path = "stiff_chain', f'path = "{ROOT}/target/fmus/stiff_chain'))
        out = tmp_path / name
        subprocess.run([esaa, "run", short, "--out", out], check=True, cwd=ROOT,
                       capture_output=True)
        traces.append((out / "trace.csv").read_bytes())
    import zipfile

    with zipfile.ZipFile(ROOT / "target" / "fmus" / "stiff_chain3.fmu") as z:
        assert 'fmiVersion="3.0"' in z.read("modelDescription.xml").decode()
    assert traces[0] == traces[1]


def test_the_controller_fmu_drives_the_external_plant_in_every_master(esaa, tmp_path):
    """The controller FMU packaged with the external scenario beside the pythonfmu plant: fmpy
    (controller first) gives `esaa run`'s trace; libcosim and ECOS (Jacobi) give fmpy's in
    Jacobi order, to 1e-9."""
    import sys

    import numpy as np

    sys.path.insert(0, str(ROOT / "docs" / "systems"))
    import cosimulate
    from test_controller_fmu import N, ecos, libcosim_run

    scenario = subprocess.run([ROOT / "scripts" / "build-external-fmu.sh"], check=True, cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    plant = str(ROOT / "target" / "fmus" / "stiff_chain.fmu")
    folder = tmp_path / "system"
    folder.mkdir()
    controller = folder / "esaa_controller.fmu"
    subprocess.run([esaa, "fmu", "--controller", "--scenario", ROOT / scenario, "--out", controller],
                   check=True, capture_output=True)
    subprocess.run([esaa, "run", ROOT / scenario, "--out", tmp_path / "run"], check=True, cwd=ROOT,
                   capture_output=True)
    ref = np.genfromtxt(tmp_path / "run" / "trace.csv", delimiter=",", names=True)
    rows = np.array(cosimulate.run(plant, str(controller)))
    assert rows.shape == (10_000, 3 + N)
    assert np.max(np.abs(rows[:, 1] - ref["y"])) <= 1e-9
    assert np.max(np.abs(rows[:, 2] - ref["y_true"])) <= 1e-9

    jacobi = np.array(cosimulate.run(plant, str(controller), order="jacobi"))
    (folder / "esaa_plant.fmu").symlink_to(plant)
    (folder / "OspSystemStructure.xml").write_text(
        (ROOT / "docs" / "systems" / "OspSystemStructure.xml").read_text())
    after = np.array(libcosim_run(folder, 10_000))
    assert np.max(np.abs(after[:-1, :2] - jacobi[1:, 1:3])) <= 1e-9
    ssp = folder / "ssp"
    (ssp / "resources").mkdir(parents=True)
    (ssp / "SystemStructure.ssd").write_text(
        (ROOT / "docs" / "systems" / "SystemStructure.ssd").read_text())
    (ssp / "resources" / "esaa_plant.fmu").symlink_to(plant)
    (ssp / "resources" / "esaa_controller.fmu").symlink_to(controller)
    with ecos().EcosSimulation(ssp_path=str(ssp), step_size=1e-3) as sim:
        sim.init()
        got = []
        for _ in range(10_000):
            sim.step(1)
            got.append([sim.get_real("plant::y"), sim.get_real("plant::y_true")])
        sim.terminate()
    assert np.max(np.abs(np.array(got)[:-1] - jacobi[1:, 1:3])) <= 1e-9


def test_esaa_simulate_runs_a_pythonfmu_plant_with_its_preload_as_fmpy_does(esaa, tmp_path):
    """A pythonfmu binary links no libpython; `esaa simulate --preload` loads it first (as a
    scenario's fmu.preload), and its CSV is fmpy's to the byte. Without it: exit 2, and the
    hint names the option."""
    import tomllib

    import fmpy
    from fmpy.util import write_csv

    scenario = subprocess.run([ROOT / "scripts" / "build-external-fmu.sh"], check=True, cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    preload = tomllib.loads((ROOT / scenario).read_text())["fmu"]["preload"]
    assert preload
    for fmu in (ROOT / "target" / "fmus" / n for n in ("stiff_chain.fmu", "stiff_chain3.fmu")):
        mine, theirs = tmp_path / f"{fmu.stem}.csv", tmp_path / f"{fmu.stem}-fmpy.csv"
        alone = subprocess.run([esaa, "simulate", fmu, "--stop", "0.2", "--out", mine],
                               capture_output=True, text=True)
        assert alone.returncode == 2 and "--preload" in alone.stderr, alone.stderr
        assert not mine.exists()
        subprocess.run([esaa, "simulate", fmu, "--stop", "0.2", "--step", "0.001",
                        *(a for p in preload for a in ("--preload", p)), "--out", mine],
                       check=True, capture_output=True)
        write_csv(theirs, fmpy.simulate_fmu(str(fmu), stop_time=0.2, step_size=0.001,
                                            output_interval=0.001))
        assert mine.read_text() == theirs.read_text()
