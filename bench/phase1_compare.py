"""scipy's greedy Phase 1 on the same problems as esaa's, in the same run: for k = 1..n/2 every
candidate's augmented CARE by scipy.linalg.solve_continuous_are, J*(G) = Tr(Q~ P) + Tr(P S P),
the nested one-pass greedy (lowest index on a tie), no early stop. Checks that the sets and K*
agree with esaa's and prints the times side by side.

Run through bench/phase1_compare.sh, which makes the venv and builds the Rust side.
Usage: python phase1_compare.py DIR RUST_JSON_LINES
"""
import json
import sys
import time

import numpy as np
import scipy.linalg


def cost(a, b, q, r, g):
    bg = b[:, g]
    x = scipy.linalg.solve_continuous_are(a, bg, q, r * np.eye(len(g)))
    s = bg @ bg.T / r
    return np.trace(q @ x) + np.trace(x @ s @ x)


def greedy(a, b, q, r, beta, n):
    chosen, steps = [], []
    for k in range(1, max(n // 2, 1) + 1):
        best = None
        for i in range(n):
            if i in chosen:
                continue
            j = cost(a, b, q, r, sorted(chosen + [i]))
            if best is None or j < best[1]:
                best = (i, j)
        chosen = sorted(chosen + [best[0]])
        steps.append((list(chosen), best[1] + beta * k))
    kstar = min(range(len(steps)), key=lambda i: (steps[i][1], i)) + 1
    return kstar, steps


def main():
    folder, rust_lines = sys.argv[1], sys.argv[2]
    rust = [json.loads(l) for l in open(rust_lines) if l.startswith("{")]
    print(f"{'n':>4} {'esaa all cores':>15} {'esaa 1 thread':>14} {'scipy greedy':>13} "
          f"{'scipy/esaa':>11} {'steps esaa':>11} {'K* esaa':>8} {'K* scipy':>9} same sets")
    for d in rust:
        n = d["n"]
        m = json.load(open(f"{folder}/phase1_n{n}.json"))
        a, b, q = (np.array(m[k]) for k in ("a", "b", "q"))
        t = time.perf_counter()
        kstar, steps = greedy(a, b, q, m["r"], m["beta"], n)
        t_scipy = time.perf_counter() - t
        same = all(sorted(s[0]) == sorted(e) for s, e in zip(steps, d["sets"]))
        print(f"{n:>4} {d['all_cores_s'] * 1e3:>12.2f} ms {d['one_thread_s'] * 1e3:>11.2f} ms "
              f"{t_scipy * 1e3:>10.0f} ms {t_scipy / d['all_cores_s']:>11.1f} {d['steps']:>11} "
              f"{d['kstar']:>8} {kstar:>9} {same}")


if __name__ == "__main__":
    main()
