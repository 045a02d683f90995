"""See controller_fmu.sh. Each master runs paper case 4 (30 000 steps of 1 ms); its figure is
the wall time of the stepping alone (planning excluded) over the steps."""

import ctypes
import glob
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
from conftest import start_controller  # noqa: E402

ESAA = ROOT / "target" / "release" / "esaa"
CASE4 = ROOT / "scenarios" / "paper-case4.toml"
STEPS = 30000
# The controller FMU's spin_us ($SPIN_US, else its default); with $SPIN_US_TOO, each remote
# master also runs with that spin beside it, alternated in the same rounds.
SPIN_US = int(__import__("os").environ.get("SPIN_US", "5000"))
SPIN_US_TOO = __import__("os").environ.get("SPIN_US_TOO")


def esaa_run(work, endpoint):
    out = work / "run"
    subprocess.run([ESAA, "run", CASE4, "--connect", endpoint, "--out", out], check=True,
                   capture_output=True)
    return json.loads((out / "metrics.json").read_text())["wall_time_s"] / STEPS


def libcosim(work, endpoint, spin=SPIN_US):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_osp_config_file(str(work))
    c = execution.slave_index_from_instance_name("controller")
    names = {v.name.decode(): v.reference for v in execution.slave_variables(c)}
    execution.string_initial_value(c, names["endpoint"], endpoint)
    execution.integer_initial_value(c, names["spin_us"], spin)
    assert execution.step(1)  # initialisation (the plan) happens at the first step
    started = time.perf_counter()
    assert execution.step(STEPS - 1)
    return (time.perf_counter() - started) / (STEPS - 1)


def ecos(work, endpoint, spin=SPIN_US):
    from ecospy import EcosSimulation

    with EcosSimulation(ssp_path=str(work / "ssp"), step_size=1e-3) as sim:
        sim.set_string("controller::endpoint", endpoint)
        sim.set_integer("controller::spin_us", spin)
        sim.init()
        started = time.perf_counter()
        sim.step(STEPS)
        took = time.perf_counter() - started
        sim.terminate()
    return took / STEPS


def main(rounds):
    tbb = sorted(glob.glob(f"{sys.prefix}/lib/libtbb.so.12*"))
    ctypes.CDLL(tbb[0], mode=ctypes.RTLD_GLOBAL)
    work = Path(tempfile.mkdtemp())
    try:
        subprocess.run([ESAA, "fmu", "--out", work / "esaa_plant.fmu"], check=True, capture_output=True)
        subprocess.run([ESAA, "fmu", "--controller", "--out", work / "esaa_controller.fmu"],
                       check=True, capture_output=True)
        shutil.copy(ROOT / "docs" / "systems" / "OspSystemStructure.xml", work)
        (work / "ssp" / "resources").mkdir(parents=True)
        shutil.copy(ROOT / "docs" / "systems" / "SystemStructure.ssd", work / "ssp")
        for f in ("esaa_plant.fmu", "esaa_controller.fmu"):
            shutil.copy(work / f, work / "ssp" / "resources")
        p, endpoint = start_controller(ESAA, "--quiet", "--capacity", "1")
        threading.Thread(target=lambda: [None for _ in p.stderr], daemon=True).start()
        masters = {
            "esaa run (own master)": lambda: esaa_run(work, endpoint),
            "libcosim, remote": lambda: libcosim(work, endpoint),
            "ECOS, remote": lambda: ecos(work, endpoint),
            "libcosim, local": lambda: libcosim(work, ""),
            "ECOS, local": lambda: ecos(work, ""),
        }
        if SPIN_US_TOO is not None:
            spin = int(SPIN_US_TOO)
            masters[f"libcosim, remote, spin {spin}"] = lambda: libcosim(work, endpoint, spin)
            masters[f"ECOS, remote, spin {spin}"] = lambda: ecos(work, endpoint, spin)
        times = {name: [] for name in masters}
        for r in range(rounds):
            for name, run in masters.items():
                times[name].append(run() * 1e6)
            print(f"round {r + 1}: " + ", ".join(f"{n} {t[-1]:.1f}" for n, t in times.items()),
                  file=sys.stderr)
        p.kill()
        own = statistics.median(times["esaa run (own master)"])
        print(f"| master | us per step (median of {rounds}) | / esaa's own master |")
        print("|---|---|---|")
        for name, t in times.items():
            m = statistics.median(t)
            print(f"| {name} | {m:.1f} | {m / own:.2f} |")
    finally:
        shutil.rmtree(work)


if __name__ == "__main__":
    main(int(sys.argv[1]))
