"""esaa's numerics called from Python, beside scipy and slycot in the same process and run.

CARE: on the paper's augmented tracking problems (case 4's design with all n actuators on, as
``esaa.tracker`` states them), at each n: ``esaa.care`` (the general solver on the plain
matrices) and ``esaa.tracker`` (the structured solve the controller makes) against
``scipy.linalg.solve_continuous_are`` and slycot (``control.care(method="slycot")``); medians
over interleaved rounds, every call's conversion and checks included; residuals by one formula.
Phase 1: ``esaa.phase1`` against a scipy greedy (bench/phase1_compare.py's) on the same problem:
the same sets, and the ratio of times.

Run through bench/python.sh (the bench venv with the esaa wheel installed).
Usage: python python.py [--care 10 25 50 100] [--phase1 10 25]
"""
import argparse
import statistics
import time

import control
import numpy as np
import scipy.linalg

import esaa
from phase1_compare import greedy


def residual(a, b, q, r, x):
    s = b @ np.linalg.solve(r, b.T)
    res = a.T @ x + x @ a - x @ s @ x + q
    scale = 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ s @ x) + np.linalg.norm(q)
    return np.linalg.norm(res) / scale


def interleaved(solvers, min_rounds=5, budget_s=20.0):
    """Each solver's median time over rounds that call them in turn, and its last answer."""
    times = {name: [] for name in solvers}
    answers = {}
    start = time.perf_counter()
    rounds = 0
    while rounds < min_rounds or (time.perf_counter() - start < budget_s and rounds < 100):
        for name, fn in solvers.items():
            t = time.perf_counter()
            answers[name] = fn()
            times[name].append(time.perf_counter() - t)
        rounds += 1
    return {n: statistics.median(t) for n, t in times.items()}, answers, rounds


def scenario(n):
    return esaa.Scenario("paper-case4").replace(**{"plant.actuators": n})


def care(sizes):
    print(f"{'n':>4} {'esaa.care':>10} {'tracker':>9} {'scipy':>9} {'slycot':>9} "
          f"{'slycot/care':>11} {'scipy/care':>10} {'slycot/trk':>10} {'res care':>9} "
          f"{'res trk':>8} {'res scipy':>9} {'res slycot':>10} rounds   (ms)")
    for n in sizes:
        s = scenario(n)
        every = list(range(1, n + 1))
        m = esaa.tracker(s, every)
        a, b, q, r = m["a"], m["b"], m["q"], m["r"]
        t, x, rounds = interleaved({
            "care": lambda: esaa.care(a, b, q, r).X,
            "tracker": lambda: esaa.tracker(s, every)["p"],
            "scipy": lambda: scipy.linalg.solve_continuous_are(a, b, q, r),
            "slycot": lambda: control.care(a, b, q, r, method="slycot")[0],
        })
        res = {k: residual(a, b, q, r, v) for k, v in x.items()}
        print(f"{n:>4} {t['care'] * 1e3:>10.2f} {t['tracker'] * 1e3:>9.2f} "
              f"{t['scipy'] * 1e3:>9.2f} {t['slycot'] * 1e3:>9.2f} "
              f"{t['slycot'] / t['care']:>11.1f} {t['scipy'] / t['care']:>10.1f} "
              f"{t['slycot'] / t['tracker']:>10.1f} {res['care']:>9.1e} {res['tracker']:>8.1e} "
              f"{res['scipy']:>9.1e} {res['slycot']:>10.1e} {rounds:>6}", flush=True)


def phase1(sizes):
    print(f"{'n':>4} {'esaa.phase1':>12} {'scipy greedy':>13} {'ratio':>7} {'K* esaa':>8} "
          f"{'K* scipy':>9} same sets   (ms)")
    for n in sizes:
        s = scenario(n)
        m = esaa.tracker(s, list(range(1, n + 1)))
        beta = s.to_dict()["selection"]["beta"]
        t, ours, rounds = interleaved({"esaa": lambda: esaa.phase1(s)}, min_rounds=3,
                                      budget_s=5.0)
        ours = ours["esaa"]
        start = time.perf_counter()
        kstar, steps = greedy(m["a"], m["b"], m["q"], float(m["r"][0, 0]), beta, n)
        t_scipy = time.perf_counter() - start
        # esaa's sets are 1-based; it may stop early on its proven floor (fewer steps).
        same = all(sorted(i + 1 for i in theirs[0]) == step["set"]
                   for theirs, step in zip(steps, ours["steps"]))
        print(f"{n:>4} {t['esaa'] * 1e3:>12.2f} {t_scipy * 1e3:>13.0f} "
              f"{t_scipy / t['esaa']:>7.1f} {ours['kstar']:>8} {kstar:>9} {same}", flush=True)


def main():
    args = argparse.ArgumentParser()
    args.add_argument("--care", type=int, nargs="*", default=[10, 25, 50, 100])
    args.add_argument("--phase1", type=int, nargs="*", default=[10, 25])
    args = args.parse_args()
    print(f"esaa {esaa.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"control {control.__version__}")
    care(args.care)
    phase1(args.phase1)


if __name__ == "__main__":
    main()
