"""Times scipy.linalg.solve_continuous_are and slycot (through python-control) on the same
augmented tracking problems as esaa's CARE, in the same run, and prints the ratios.

Run through bench/care_compare.sh, which makes the venv and builds the Rust side.
Usage: python care_compare.py DIR RUST_JSON_LINES
"""
import json
import statistics
import sys
import time

import numpy as np
import scipy.linalg
import control


def median_time(fn, min_runs=5, budget_s=2.0):
    times = []
    start = time.perf_counter()
    while len(times) < min_runs or (time.perf_counter() - start < budget_s and len(times) < 200):
        t = time.perf_counter()
        x = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), x


def residual(a, b, q, r, x):
    s = b @ np.linalg.solve(r, b.T)
    res = a.T @ x + x @ a - x @ s @ x + q
    scale = 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ s @ x) + np.linalg.norm(q)
    return np.linalg.norm(res) / scale


def main():
    folder, rust_lines = sys.argv[1], sys.argv[2]
    rust = {}
    with open(rust_lines) as f:
        for line in f:
            line = line.strip()
            if line.startswith("{"):
                d = json.loads(line)
                rust[d["n"]] = d
    print(f"{'n':>4} {'esaa ms':>10} {'scipy ms':>10} {'slycot ms':>10} {'scipy/esaa':>11} "
          f"{'slycot/esaa':>12} {'res esaa':>9} {'res scipy':>9} {'res slycot':>10}")
    for n in sorted(rust):
        with open(f"{folder}/care_n{n}.json") as f:
            m = json.load(f)
        a, b, q, r = (np.array(m[k]) for k in ("a", "b", "q", "r"))
        t_scipy, x_scipy = median_time(lambda: scipy.linalg.solve_continuous_are(a, b, q, r))
        t_slycot, out = median_time(lambda: control.care(a, b, q, r, method="slycot"))
        x_slycot = out[0]
        t_rust = rust[n]["median_s"]
        print(f"{n:>4} {t_rust * 1e3:>10.3f} {t_scipy * 1e3:>10.3f} {t_slycot * 1e3:>10.3f} "
              f"{t_scipy / t_rust:>11.2f} {t_slycot / t_rust:>12.2f} {rust[n]['residual']:>9.1e} "
              f"{residual(a, b, q, r, x_scipy):>9.1e} {residual(a, b, q, r, x_slycot):>10.1e}")


if __name__ == "__main__":
    main()
