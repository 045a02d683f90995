"""The same sweep by `esaa sweep` and by esaa.sweep on a Dask LocalCluster of 2 worker processes
(1 thread each, TCP), alternating, each into a fresh folder: wall times, medians and the ratio.
The Dask time is given twice: the sweep alone on a running cluster, and with the cluster's start
and stop (what a one-off script pays).

Run through bench/dask_sweep.sh. Usage: python dask_sweep.py ESAA_BINARY [ROUNDS]
"""
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

import esaa

SWEEP = """base = "paper-case4"
seeds = 4
[axes]
"selection.mode" = ["full", "switching", "thermal"]
"""


def main():
    binary, rounds = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 3
    cli, dask, whole = [], [], []
    with tempfile.TemporaryDirectory() as d:
        file = Path(d) / "sweep.toml"
        file.write_text(SWEEP)
        for k in range(rounds):
            t = time.perf_counter()
            subprocess.run([binary, "sweep", file, "--out", Path(d) / f"cli{k}"], check=True,
                           capture_output=True)
            cli.append(time.perf_counter() - t)
            t0 = time.perf_counter()
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              protocol="tcp", dashboard_address=None) as cluster, \
                    Client(cluster) as client:
                t = time.perf_counter()
                swept = esaa.sweep(file, Path(d) / f"dask{k}", client=client, progress=False)
                dask.append(time.perf_counter() - t)
            whole.append(time.perf_counter() - t0)
            assert swept.ran == 12 and not swept.failed
            print(f"round {k + 1}: cli {cli[-1]:.2f} s, dask {dask[-1]:.2f} s "
                  f"(with the cluster {whole[-1]:.2f} s)", flush=True)
    m = statistics.median
    print(f"12 runs (3 modes x 4 seeds, paper-case4, 30 s each), medians of {rounds}: "
          f"esaa sweep {m(cli):.2f} s; Dask {m(dask):.2f} s = {m(dask) / m(cli):.2f}x, "
          f"with the cluster's start and stop {m(whole):.2f} s = {m(whole) / m(cli):.2f}x")


if __name__ == "__main__":
    main()
