"""A sweep on a Dask cluster: the paper's case 4 design with all actuators on (case 3) and with
switching (case 4), five noise seeds each, every run a task on the cluster's workers.

    python examples/dask_sweep.py [OUT] [--scheduler tcp://host:8786]

Without --scheduler it starts a LocalCluster of two worker processes on this machine; with one,
it uses that cluster (whose workers have esaa installed). OUT (default dask-sweep/) receives the
same folder ``esaa sweep`` writes: runs/ (each with trace.csv and trace.parquet), sweep.csv,
summary.json, front.md and plots/. Run it again and it resumes: finished runs are kept by their
identity and nothing runs twice.
"""

import argparse
from pathlib import Path

import pandas as pd
from distributed import Client, LocalCluster

import esaa

SWEEP = {
    "base": "paper-case4",
    "seeds": 5,
    "axes": {"selection.mode": ["full", "switching"]},
}


def main():
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("out", nargs="?", default="dask-sweep")
    args.add_argument("--scheduler", help="a running Dask scheduler's address")
    args = args.parse_args()
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    with client:
        swept = esaa.sweep(SWEEP, args.out, client=client)
    print(f"{swept.ran} runs made, {swept.skipped} kept from before, in {swept.out}")
    # Every run's trace is a Parquet file pandas reads as it is.
    runs = sorted(Path(args.out, "runs").iterdir())
    rms = {run.name: pd.read_parquet(run / "trace.parquet")["u1"].pow(2).mean() ** 0.5
           for run in runs}
    table = pd.read_csv(Path(args.out, "sweep.csv"))
    table["u1_rms"] = table["run"].map(rms)
    print(table.groupby("selection.mode")[["mse_true_cm2", "peak_temperature", "u1_rms"]]
          .agg(["mean", "std"]).to_string())


if __name__ == "__main__":
    main()
