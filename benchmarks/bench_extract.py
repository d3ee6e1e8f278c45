"""Benchmark `eegrasp extract`: wall time per hand and the per-stage split, at default sample counts.

Run:  EEGRASP_SHARED=../shared PYTHONPATH=. python benchmarks/bench_extract.py [--repeat 3] [--cli]

Hands: the ROSEE reference HERI II and Schunk SVH (URDF + meshes), two_finger, and the shipped
profiles. Targets (issue 3): HERI II < 1 s, Schunk SVH < 3 s on a 2-core machine. Times are
in-process (hand already imported); `--cli` adds one full `python -m eegrasp extract` wall time per
hand (interpreter start-up, imports and mesh loading included).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
SHARED = Path(os.environ.get("EEGRASP_SHARED", REPO.parent / "shared"))
ROSEE = SHARED / "reference" / "rosee"
URDF = ROSEE / "configs" / "urdf"

TARGETS = {"heri_II": 1.0, "schunk": 3.0}


def cases() -> list[tuple[str, Path, dict[str, Path]]]:
    """(label, path, packages) of every hand that is present."""
    out = []
    for name in ("heri_II", "schunk", "two_finger", "two_finger_mimic"):
        p = URDF / f"{name}.urdf"
        if p.is_file():
            out.append((name, p, {"end_effector": ROSEE}))
    for name in ("heri_ii", "two_finger", "tri_dex"):
        p = REPO / "profiles" / f"{name}.yaml"
        if p.is_file():
            out.append((f"profile:{name}", p, {}))
    return out


def main() -> None:
    """Print a table of load and extraction times with the stage split."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per hand (median reported)")
    ap.add_argument("--cli", action="store_true", help="also time one full CLI run per hand")
    args = ap.parse_args()

    t = time.perf_counter()
    from eegrasp.hand import load_hand
    from eegrasp.primitives import ExtractSettings, extract_primitives

    import_s = time.perf_counter() - t
    print(f"imports (eegrasp.hand, eegrasp.primitives): {import_s:.3f} s; cpus: {os.cpu_count()}")
    stages = ("kinematic", "setup", "tight", "loose", "multi")
    head = f"{'hand':<22}{'load':>7}{'extract':>9}  " + "".join(f"{s:>10}" for s in stages)
    print(head + f"{'narrow':>9}{'mesh':>7}{'fk':>8}  prims  target")
    for label, path, packages in cases():
        t = time.perf_counter()
        hand = load_hand(path, packages=packages)
        load_s = time.perf_counter() - t
        runs = []
        for _ in range(max(1, args.repeat)):
            t = time.perf_counter()
            ps = extract_primitives(hand, ExtractSettings())
            runs.append((time.perf_counter() - t, ps))
        total = statistics.median(r[0] for r in runs)
        ps = sorted(runs, key=lambda r: r[0])[len(runs) // 2][1]  # the median run's stage split
        tm = ps.stats["timings"]
        split = "".join(f"{tm.get(s, 0.0):>10.3f}" for s in stages)
        target = TARGETS.get(label)
        verdict = ""
        if target is not None:
            verdict = f"< {target:.0f} s ok" if load_s + total < target else f"> {target:.0f} s MISS"
        st = ps.stats
        print(f"{label:<22}{load_s:>7.3f}{total:>9.3f}  {split}{st.get('narrow_calls', 0):>9}"
              f"{st.get('mesh_calls', 0):>7}{st.get('fk_samples', 0):>8}  {len(ps.available):>5}  {verdict}")
    if args.cli:
        print("\nfull CLI runs (python -m eegrasp extract --quiet, wall time):")
        env = dict(os.environ, PYTHONPATH=str(REPO))
        for label, path, packages in cases():
            cmd = [sys.executable, "-m", "eegrasp", "extract", str(path), "--quiet"]
            for k, v in packages.items():
                cmd += ["--package", f"{k}={v}"]
            t = time.perf_counter()
            r = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
            print(f"  {label:<22}{time.perf_counter() - t:>7.3f} s  rc={r.returncode}")


if __name__ == "__main__":
    main()
