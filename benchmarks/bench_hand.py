"""Benchmark: HERI II forward kinematics throughput and `eegrasp --help` start-up time.

Run: python benchmarks/bench_hand.py   (prints figures; no assertions)
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eegrasp.hand import load_hand  # noqa: E402


def main() -> None:
    """Print FK configurations per second at N = 10,000 and the CLI start-up time."""
    hand = load_hand(REPO / "profiles" / "heri_ii.yaml")
    rng = np.random.default_rng(0)
    n = 10_000
    qa = rng.uniform(hand.actuator_lower, hand.actuator_upper, size=(n, hand.n_actuators))
    hand.fk(qa[:100])
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        hand.fk(qa)
        times.append(time.perf_counter() - t0)
    best, med = min(times), statistics.median(times)
    print(f"HERI II FK, N = {n}: median {med * 1e3:.1f} ms ({n / med:,.0f} configurations/s), best {best * 1e3:.1f} ms")
    t0 = time.perf_counter()
    hand.point_jacobian(qa, hand.fingers[0].contact_link)
    print(f"HERI II tip Jacobian, N = {n}: {(time.perf_counter() - t0) * 1e3:.1f} ms")
    runs = []
    for _ in range(10):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "eegrasp", "--help"], cwd=REPO, capture_output=True, check=True)
        runs.append(time.perf_counter() - t0)
    print(f"eegrasp --help wall time: median {statistics.median(runs) * 1e3:.0f} ms, min {min(runs) * 1e3:.0f} ms "
          f"(python interpreter start included)")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    print(f"bare python start for comparison: {(time.perf_counter() - t0) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
