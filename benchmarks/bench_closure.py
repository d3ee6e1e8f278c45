"""Benchmark: the cost of ε (qhull), the LP margin and the hull distance for 4 contacts, and contact
selection `exact` vs `milp` (time and margin side by side) on synthetic region sets.

Run: PYTHONPATH=. python benchmarks/bench_closure.py [--quick]
Prints a table on stdout; figures are medians over repeats after one warm-up call.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from eegrasp.objects import Superquadric
from eegrasp.planner.closure import ferrari_canny, hull_distance, lp_closure_margin, primitive_wrenches
from eegrasp.planner.select import select_contacts

TETRA = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3)


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of fn() in milliseconds, after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def region_sets(k: int) -> dict[str, tuple[list[np.ndarray], list[np.ndarray], float]]:
    """Synthetic regions (points, inward normals, ρ) of k points each: sphere, box and random grips."""
    rng = np.random.default_rng(0)

    def around(direction, spread):
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        P = d + spread * rng.standard_normal((k, 3))
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        return P, -P

    out = {}
    regs = [around(d, 0.25) for d in ([1, 0, 0], [-0.5, 0.86, 0], [-0.5, -0.86, 0])]
    out["sphere, 3 fingers"] = ([r[0] for r in regs], [r[1] for r in regs], 1.0)
    regs = [around(d, 0.25) for d in ([1, 0, 0.3], [-0.5, 0.86, 0], [-0.5, -0.86, 0], [0, 0, -1])]
    out["sphere, 4 fingers"] = ([r[0] for r in regs], [r[1] for r in regs], 1.0)
    box = Superquadric(np.array([0.04, 0.025, 0.025]), np.array([0.1, 0.1]))
    P, N = [], []
    for face, sign in ((1, 1.0), (1, -1.0), (0, 1.0)):
        q = rng.uniform(-0.7, 0.7, (k, 3)) * box.a
        q[:, face] = sign * box.a[face]
        q = q / (box.inside_outside(q) ** (box.eps[0] / 2))[:, None]
        P.append(q)
        N.append(-box.normals(q))
    out["box, 3 faces"] = (P, N, float(box.a.max()))
    regs = [around(d, 0.15) for d in ([1, 0, 0], [-1, 0, 0])]
    out["pinch, 2 fingers"] = ([r[0] for r in regs], [r[1] for r in regs], 1.0)
    return out


def main() -> None:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repeats, smaller MILPs")
    args = ap.parse_args()
    reps = 5 if args.quick else 30
    print("# force-closure tests, 4 contacts (regular tetrahedron, mu = 0.5)")
    print(f"{'m':>4} {'K':>5} {'eps qhull ms':>13} {'eps':>9} {'LP t ms':>9} {'t':>8} {'hull dist ms':>13}")
    for m in (4, 8, 16):
        W = primitive_wrenches(TETRA, -TETRA, 0.5, np.zeros(3), 1.0, m)
        eps = ferrari_canny(W).margin
        t = lp_closure_margin(W)
        print(
            f"{m:>4} {W.shape[0]:>5} {median_ms(lambda W=W: ferrari_canny(W), reps):>13.2f} {eps:>9.5f} "
            f"{median_ms(lambda W=W: lp_closure_margin(W), reps):>9.2f} {t:>8.5f} "
            f"{median_ms(lambda W=W: hull_distance(W), reps):>13.3f}"
        )
    print()
    print("# contact selection, exact vs milp (m = 4 edges, mu = 0.5, same thinned inputs)")
    print(
        f"{'set':<20} {'pts':>4} {'combos':>7} {'exact ms':>9} {'eps exact':>10} {'evals':>6} "
        f"{'milp ms':>9} {'eps milp':>9} {'agree':>6}"
    )
    for k in (3, 5) if args.quick else (3, 5, 8):
        c = np.zeros(3)
        for name, (P, N, rho) in region_sets(k).items():
            ex = select_contacts(P, N, 0.5, c, rho, m=4)
            t_ex = median_ms(
                lambda P=P, N=N, rho=rho, c=c: select_contacts(P, N, 0.5, c, rho, m=4), max(3, reps // 5)
            )
            t0 = time.perf_counter()
            mi = select_contacts(P, N, 0.5, c, rho, m=4, method="milp", milp_time_limit=300.0)
            t_mi = (time.perf_counter() - t0) * 1e3
            combos = int(np.prod([len(p) for p in P]))
            print(
                f"{name:<20} {k:>4} {combos:>7} {t_ex:>9.1f} {ex.margin:>10.5f} {ex.evaluated:>6} "
                f"{t_mi:>9.1f} {mi.margin:>9.5f} {ex.holds == mi.holds!s:>6}"
            )
    print()
    print("# exact search on larger regions (m = 8): exhaustive with bound pruning vs heap")
    print(f"{'set':<20} {'pts':>4} {'combos':>7} {'method':>11} {'ms':>9} {'eps':>9} {'evals':>6}")
    big = region_sets(16)
    rng = np.random.default_rng(2)
    five = []
    for d in ([1, 0, 0.2], [0.3, 1, 0], [-0.8, 0.5, 0], [-0.6, -0.7, 0], [0.2, -1, -0.3]):
        P = np.asarray(d, float) / np.linalg.norm(d) + 0.25 * rng.standard_normal((16, 3))
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        five.append((P, -P))
    big["sphere, 5 fingers"] = ([r[0] for r in five], [r[1] for r in five], 1.0)
    for name, (P, N, rho) in big.items():
        combos = int(np.prod([len(p) for p in P]))
        limits = (10**6, 1) if combos <= 65536 else (1,)
        for limit in limits:
            t0 = time.perf_counter()
            s = select_contacts(P, N, 0.5, np.zeros(3), rho, m=8, exhaustive_limit=limit)
            ms = (time.perf_counter() - t0) * 1e3
            print(f"{name:<20} {16:>4} {combos:>7} {s.method:>11} {ms:>9.1f} {s.margin:>9.5f} {s.evaluated:>6}")


if __name__ == "__main__":
    main()
