"""Shared fixtures: the esaa binary, the packaged plant FMU, and the in-process reference."""

import csv
import io
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
N = 10


def esaa_binary() -> Path:
    exe = Path(os.environ.get("ESAA_BIN", ROOT / "target" / "release" / "esaa"))
    if not exe.exists():
        pytest.fail(f"{exe} not found: build it with `cargo build --release` (scripts/test.sh does)")
    return exe


@pytest.fixture(scope="session")
def esaa() -> Path:
    return esaa_binary()


@pytest.fixture(scope="session")
def fmu(tmp_path_factory, esaa) -> str:
    """esaa_plant.fmu for n = 10, packaged by `esaa fmu` as a user would."""
    out = tmp_path_factory.mktemp("fmu") / "esaa_plant.fmu"
    subprocess.run([esaa, "fmu", "--out", out], check=True, cwd=ROOT)
    return str(out)


@pytest.fixture(scope="session")
def fmu3(tmp_path_factory, esaa) -> str:
    """The FMI 3.0 plant for n = 10 (`esaa fmu --fmi 3`)."""
    out = tmp_path_factory.mktemp("fmu3") / "esaa_plant_fmi3.fmu"
    subprocess.run([esaa, "fmu", "--fmi", "3", "--out", out], check=True, cwd=ROOT)
    return str(out)


def schedule(seed: int = 0):
    """Forces that change at irregular times (off the 1 ms grid): [(t, [u1..u10]), ...]."""
    rng = np.random.default_rng(seed)
    times = [0.0, 0.0123, 0.0371, 0.05, 0.0777, 0.0901]
    return [(t, [float(u) for u in rng.uniform(-0.5, 1.0, N)]) for t in times]


def fmpy_input(rows, stop):
    """The schedule as an fmpy input table: a repeated time marks each change as an event, so
    fmpy shortens its step to land on it and the forces are held constant in between."""
    names = ["time"] + [f"u[{i}]" for i in range(1, N + 1)]
    points = [(0.0, rows[0][1])]
    for (t, u), (_, previous) in zip(rows[1:], rows[:-1]):
        points += [(t, previous), (t, u)]
    points.append((stop, rows[-1][1]))
    table = np.zeros(len(points), dtype=[(n, np.float64) for n in names])
    for k, (t, u) in enumerate(points):
        table[k] = (t, *u)
    return table


def replay(esaa: Path, rows, settings, stop, tmp_path: Path):
    """esaa-model's plant stepped in process through the same schedule (`esaa replay`)."""
    sched = tmp_path / "schedule.csv"
    with open(sched, "w") as f:
        f.write("time," + ",".join(f"u[{i}]" for i in range(1, N + 1)) + "\n")
        for t, u in rows:
            f.write(",".join(repr(v) for v in [t, *u]) + "\n")
    cmd = [esaa, "replay", sched, "--stop", repr(stop)]
    for s in settings:
        cmd += ["--set", s]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    reader = csv.reader(io.StringIO(out))
    header = next(reader)
    data = np.array([[float(v) for v in row] for row in reader])
    return {name: data[:, j] for j, name in enumerate(header)}


OUTPUTS = ["y", "y_true"] + [f"T[{i}]" for i in range(1, N + 1)]


def start_controller(esaa, *args, listen="tcp/127.0.0.1:0", command="controller"):
    """`esaa controller` (or `esaa router`) on a port the system picks: (process, endpoint), once
    it has said where it listens (its stderr is left for the caller to read on)."""
    env = {k: v for k, v in os.environ.items() if k != "RUST_LOG"}  # its log as it sets it
    p = subprocess.Popen([esaa, command, "--listen", listen, *args],
                         stderr=subprocess.PIPE, text=True, env=env)
    scheme = listen.split("/", 1)[0] + "/"
    for line in p.stderr:
        if "listening on " in line:
            at = line.split("listening on ", 1)[1].split()
            return p, next(e for e in at if e.startswith(scheme))
    p.wait()
    raise RuntimeError(f"esaa {command} ended before it said where it listens")


# A run's figures that measure the machine, not the run: left out where runs are compared.
TIMED = ("wall_time_s", "cpu_time_s", "plan_time_s", "peak_rss_mib")


def untimed_json(path):
    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k not in TIMED}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    return strip(json.loads(path.read_text()))
