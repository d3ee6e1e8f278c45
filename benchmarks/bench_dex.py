"""Benchmark: the plain-URDF hands (Allegro, Barrett) through the whole CLI — check, extract, plan,
search, simulate — wall time per call and what each found.

Run: PYTHONPATH=. python benchmarks/bench_dex.py [--repeats N] [--no-search]
Needs ../shared/reference/dex (EEGRASP_SHARED); prints one table on stdout. `check` is the median of
N calls of `python -m eegrasp check HAND` (process start included: the figure a user waits for).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("EEGRASP_SHARED", REPO.parent / "shared"))
DEX = SHARED / "reference" / "dex"
HANDS = {"allegro": (DEX / "allegro_hand" / "allegro_hand_right.urdf", "sphere_allegro"),
         "barrett": (DEX / "barrett_hand" / "bhand_model.urdf", "sphere_barrett")}


def cli(*args: str) -> tuple[float, subprocess.CompletedProcess[str]]:
    """Wall time (s) and result of one `python -m eegrasp ARGS` call."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "eegrasp", *args], capture_output=True, text=True, env=env, cwd=REPO)
    return time.perf_counter() - t, r


def main() -> None:
    """Time each command on each hand and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-search", action="store_true")
    a = ap.parse_args()
    if not DEX.is_dir():
        sys.exit(f"bench_dex: {DEX} not found (set EEGRASP_SHARED)")
    tmp = Path(tempfile.mkdtemp())
    print(f"{'hand':<8} {'step':<9} {'wall s':>7}  result")
    for name, (urdf, obj) in HANDS.items():
        times = [cli("check", str(urdf))[0] for _ in range(a.repeats)]
        print(f"{name:<8} {'check':<9} {statistics.median(times):7.2f}  median of {a.repeats} "
              f"(min {min(times):.2f})")
        prims = tmp / f"{name}.json"
        t, r = cli("extract", str(urdf), "-o", str(prims))
        print(f"{name:<8} {'extract':<9} {t:7.2f}  {r.stderr.strip().splitlines()[-1]}")
        plan = tmp / f"{name}.plan.json"
        t, r = cli("plan", str(urdf), str(REPO / "objects" / f"{obj}.yaml"), "-o", str(plan))
        doc = json.loads(plan.read_text())
        print(f"{name:<8} {'plan':<9} {t:7.2f}  {doc['status']}, force closure {doc['force_closure']['holds']}, "
              f"ε {doc['force_closure']['margin']:.3f}, {len(doc['contacts'])} contacts")
        t, r = cli("simulate", str(plan), "--json-only")
        rep = json.loads(r.stdout)
        print(f"{name:<8} {'simulate':<9} {t:7.2f}  held {rep['held']} (under gravity {rep['held_under_gravity']})")
        if not a.no_search:
            near = ["--near", "15,20"] if name == "allegro" else []
            t, r = cli("search", str(urdf), str(REPO / "objects" / f"{obj}.yaml"), "--budget", "300", "--top", "1",
                       *near)
            print(f"{name:<8} {'search':<9} {t:7.2f}  {r.stderr.strip().splitlines()[-1][:110]}")
            if r.stdout.strip():
                best = tmp / f"{name}.search.json"
                best.write_text(r.stdout.splitlines()[0])
                t, r = cli("simulate", str(best), "--json-only")
                rep = json.loads(r.stdout)
                print(f"{name:<8} {'sim best':<9} {t:7.2f}  held {rep['held']} "
                      f"(under gravity {rep['held_under_gravity']})")


if __name__ == "__main__":
    main()
