"""What a warm start from the previous greedy step would give Phase 1 (issue 20, section 4):
the evidence behind docs/benchmarks.md, "Phase 1 warm start, measured", on a dumped problem.

For the greedy set G with its solution P_G and closed loop A_c = A - S_G P_G = V diag(l) V^-1,
the candidate G + i has P = P_G - D with A_c' D + D A_c + D S_G D + z z' = 0, z = P s_i. In
the modal coordinates Y = V' D V this is Y = -C o (E E' + z~ z~'), C_jk = 1 / (l_j + l_k),
z~ = V'P_G s_i - Y s~ (s~ = V^-1 s_i), E = Y V^-1 B_G: an inner fixed point on the vector z~
(one O(N^2) product with C a sweep) inside an outer one on E, and J*(G + i) = J*(G) - Tr(M D)
with M = Q~ + A + A'. Each candidate is checked against scipy's CARE. For G empty (the first
step) the same fixed point on z~ is tried from P_0 (the open loop's Lyapunov solution).

Run through bench/phase1_warm.sh. Usage: python phase1_warm.py phase1_nN.json [steps]
"""
import json
import sys

import numpy as np
import scipy.linalg as sl


def main(path, steps):
    d = json.load(open(path))
    a, q = np.array(d["a"]), np.array(d["q"])
    b = np.array(d["b"]) / np.sqrt(d["r"])
    big, n = b.shape
    m = q + a + a.T

    def exact(g):
        if not g:
            p = sl.solve_continuous_lyapunov(a.T, -q)
        else:
            p = sl.solve_continuous_are(a, b[:, g], q, np.eye(len(g)))
        return p, np.trace(q @ p) + np.trace(p @ b[:, g] @ b[:, g].T @ p)

    chosen = []
    for k in range(1, steps + 1):
        pg, jg = exact(chosen)
        lam, v = sl.eig(a - b[:, chosen] @ b[:, chosen].T @ pg)
        vi = np.linalg.inv(v)
        c = 1.0 / (lam[:, None] + lam[None, :])
        mt = vi @ m @ vi.T
        bgt = vi @ b[:, chosen]
        costs, fast, sweeps, outers, diverged = {}, {}, [], [], 0
        for i in range(n):
            if i in chosen:
                continue
            st = vi @ b[:, i]
            qt = v.T @ (pg @ b[:, i])
            e = np.zeros((big, len(chosen)), complex)
            z, total, ok = qt.copy(), 0, True
            for outer in range(50):
                ce = c * (e @ e.T)
                base = qt + ce @ st
                for sweep in range(1, 501):
                    with np.errstate(all="ignore"):
                        zn = base + z * (c @ (z * st))
                        change = np.abs(zn - z).max() / np.abs(zn).max()
                    z = zn
                    if not np.isfinite(change) or change < 1e-15:
                        break
                total += sweep
                if not np.isfinite(change):
                    ok = False
                    break
                en = -(ce + c * np.outer(z, z)) @ bgt
                change_e = np.abs(en - e).max() / max(np.abs(en).max(), 1e-300)
                e = en
                if change_e < 1e-13:
                    break
            costs[i] = exact(sorted(chosen + [i]))[1]
            if not ok:
                diverged += 1
                continue
            y = -(c * (e @ e.T) + c * np.outer(z, z))
            fast[i] = jg - np.sum(mt * y.T).real
            sweeps.append(total)
            outers.append(outer + 1)
        best = min(costs, key=lambda i: (costs[i], i))
        ranked = sorted(costs.values())
        line = {"k": k, "states": big, "cond_V": float(np.linalg.cond(v)),
                "candidates": len(costs), "diverged": diverged, "best": best + 1,
                "gap_to_second": (ranked[1] - ranked[0]) / abs(ranked[0])}
        if fast:
            line.update({
                "sweeps": [min(sweeps), int(np.median(sweeps)), max(sweeps)],
                "outer": [min(outers), max(outers)],
                "max_rel_error": max(abs(fast[i] - costs[i]) / abs(costs[i]) for i in fast),
                "same_choice": diverged == 0 and min(fast, key=lambda i: (fast[i], i)) == best,
            })
        print(json.dumps(line))
        chosen = sorted(chosen + [best])


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 5)
