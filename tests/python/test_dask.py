"""Sweeps on a Dask cluster (a LocalCluster of 2 worker processes and a scheduler over TCP): the
CLI sweep's results exactly, the wall times aside, also when a worker is killed mid-sweep."""

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from distributed import Client, LocalCluster

import esaa as pkg  # the package (`esaa` is the fixture of the binary)
from conftest import TIMED, start_controller, untimed_json

SWEEP = """base = "paper-case4"
seeds = 4
[axes]
"duration" = [2.0]
"selection.mode" = ["full", "switching", "thermal"]
"""
RUNS = 12


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, protocol="tcp",
                      dashboard_address=None) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def cli_sweep(tmp_path_factory, esaa):
    """The same sweep by `esaa sweep`, the reference."""
    d = tmp_path_factory.mktemp("cli")
    (d / "s.toml").write_text(SWEEP)
    subprocess.run([esaa, "sweep", d / "s.toml", "--out", d / "out"], check=True,
                   capture_output=True)
    return d / "s.toml", d / "out"


def untimed_csv(out):
    lines = (out / "sweep.csv").read_text().splitlines()
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if h not in TIMED]
    return [[line.split(",")[i] for i in keep] for line in lines]


def assert_same_sweep(mine, theirs):
    assert untimed_csv(mine) == untimed_csv(theirs)
    assert untimed_json(mine / "summary.json") == untimed_json(theirs / "summary.json")
    assert (mine / "front.md").read_text() == (theirs / "front.md").read_text()
    runs = sorted(p.name for p in (theirs / "runs").iterdir())
    assert sorted(p.name for p in (mine / "runs").iterdir()) == runs and len(runs) == RUNS
    for run in runs:
        a, b = mine / "runs" / run, theirs / "runs" / run
        assert untimed_json(a / "metrics.json") == untimed_json(b / "metrics.json"), run
        assert (a / "trace.csv").read_bytes() == (b / "trace.csv").read_bytes(), run
        assert (a / "scenario.toml").read_bytes() == (b / "scenario.toml").read_bytes(), run


def test_a_dask_sweep_is_the_cli_sweep(client, cli_sweep, tmp_path):
    file, theirs = cli_sweep
    swept = pkg.sweep(file, tmp_path / "out", client=client, progress=False)
    assert (swept.skipped, swept.ran, swept.failed) == (0, RUNS, [])
    assert_same_sweep(tmp_path / "out", theirs)
    # Resumed by run identity: nothing runs again.
    again = pkg.sweep(file, tmp_path / "out", client=client, progress=False)
    assert (again.skipped, again.ran) == (RUNS, 0)


def finished(out):
    runs = out / "runs"
    if not runs.is_dir():
        return 0
    return sum((p / "done.json").is_file() for p in runs.iterdir() if not p.name.startswith("."))


def test_a_worker_killed_mid_sweep_loses_only_its_runs_in_flight(client, cli_sweep, tmp_path):
    file, theirs = cli_sweep
    out = tmp_path / "out"
    box = {}
    sweeping = threading.Thread(
        # Shares of 2 runs: 6 tasks, so that some are still to come when the first lands.
        target=lambda: box.setdefault("swept", pkg.sweep(file, out, client=client,
                                                         runs_per_task=2, progress=False)))
    sweeping.start()
    # Once a run is in, kill a worker that holds tasks (it is restarted by its nanny).
    deadline = time.monotonic() + 300
    while finished(out) == 0 and sweeping.is_alive():
        assert time.monotonic() < deadline, "no run finished"
        time.sleep(0.05)
    busy = [w for w, tasks in client.processing().items() if tasks]
    assert busy, "the sweep ended before a worker could be killed"
    pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
    os.kill(pid, signal.SIGKILL)
    sweeping.join(600)
    assert not sweeping.is_alive()
    swept = box["swept"]
    assert swept.failed == [] and swept.skipped + swept.ran == RUNS
    assert finished(out) == RUNS
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".") or "set-aside" in p.name]
    assert_same_sweep(out, theirs)


def test_a_sweeps_parquet_traces_are_its_csv_traces_in_pandas_and_polars(cli_sweep):
    import pandas as pd
    import polars as pl

    _, out = cli_sweep
    for run in sorted((out / "runs").iterdir()):
        csv = pd.read_csv(run / "trace.csv")
        frame = pd.read_parquet(run / "trace.parquet")
        assert list(frame.columns) == list(csv.columns)
        g = [c for c in csv.columns if c.startswith("g")]
        assert all(frame[c].dtype == bool for c in g)
        assert frame[g].astype(int).equals(csv[g].astype(int))
        rest = [c for c in csv.columns if c not in g]
        assert (frame[rest].to_numpy() == csv[rest].to_numpy()).all(), run.name
        polars = pl.read_parquet(run / "trace.parquet")
        assert polars.columns == list(csv.columns)
        assert (polars.select(rest).to_numpy() == csv[rest].to_numpy()).all(), run.name
        # Sealed with the run's other files: done.json vouches for it.
        assert "trace.parquet" in (run / "done.json").read_text()


def test_a_dask_sweep_against_a_controller_service_is_the_cli_sweep(client, cli_sweep, esaa,
                                                                    tmp_path):
    # The workers' masters reach one controller service over the network (connect=), as a
    # deployment through a router does, instead of starting children of their own.
    file, theirs = cli_sweep
    service, endpoint = start_controller(esaa, "--quiet")
    threading.Thread(target=lambda: [None for _ in service.stderr], daemon=True).start()
    try:
        swept = pkg.sweep(file, tmp_path / "out", client=client, connect=endpoint,
                          progress=False)
    finally:
        service.kill()
        service.wait()
    assert (swept.skipped, swept.ran, swept.failed) == (0, RUNS, [])
    assert_same_sweep(tmp_path / "out", theirs)
