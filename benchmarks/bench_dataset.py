"""eegrasp dataset: grasps per second (and per core) for the local engine with 1 and 2 workers and for Ray,
the engine's overhead per job, and start-up time.

    python benchmarks/bench_dataset.py [--objects N] [--batches B] [--budget C] [--no-ray]

Every run builds the same dataset (two_finger soft + HERI II × the shipped objects) into a fresh
folder; the rows are compared between engines (they must be equal). Overhead per job = (wall time ×
workers − the jobs' own time) / jobs: what the engine, the shards and the manifest add.
"""

from __future__ import annotations

import argparse
import os
import secrets
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def run(engine: str, workers: int, objs: list[str], args: argparse.Namespace) -> tuple[dict, list, float]:
    from eegrasp.dataset import DatasetInputs, DatasetSettings, build_dataset, read_dataset
    from eegrasp.dataset.engines import EngineOptions
    from eegrasp.dataset.manifest import load_manifest

    out = Path(tempfile.mkdtemp(prefix=f"bench-ds-{engine}{workers}-"))
    hands = (str(REPO / "profiles" / "two_finger.yaml"), str(REPO / "profiles" / "heri_ii.yaml"))
    settings = DatasetSettings(per_object=10, batches=args.batches, budget=args.budget, perturbations=4,
                               contact_model="soft")
    t = time.perf_counter()
    rep = build_dataset(DatasetInputs(hands, tuple(objs)), settings, out, EngineOptions(engine, workers))
    wall = time.perf_counter() - t
    man = load_manifest(out)
    assert man is not None
    job_s = sum(float(r.get("seconds", 0.0)) for r in man.jobs.values())
    rows = read_dataset(out).to_pylist()
    shutil.rmtree(out)
    return {"wall": wall, "jobs": rep.jobs, "rows": rep.rows, "job_s": job_s,
            "overhead_per_job": (wall * workers - job_s) / rep.jobs}, rows, wall


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", type=int, default=4)
    ap.add_argument("--batches", type=int, default=2)
    ap.add_argument("--budget", type=int, default=200)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    names = ["box", "sphere", "cylinder", "ellipsoid", "object01", "object02", "object03"][: args.objects]
    objs = [str(REPO / "objects" / f"{n}.yaml") for n in names]
    print(f"dataset: 2 hands x {len(objs)} objects x {args.batches} batches, {args.budget} candidates per job")
    cases = [("local", 1), ("local", 2)] + ([] if args.no_ray else [("ray", 2)])
    ref = None
    for engine, workers in cases:
        if engine == "ray":
            os.environ.setdefault("RAY_AUTH_MODE", "token")
            os.environ.setdefault("RAY_AUTH_TOKEN", secrets.token_hex(16))
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            import ray

            t = time.perf_counter()
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
            print(f"  ray: local cluster start-up {time.perf_counter() - t:.2f} s")
        fig, rows, wall = run(engine, workers, objs, args)
        if engine == "ray":
            ray.shutdown()
        same = "" if ref is None else (" (rows equal to local x1)" if rows == ref else " (ROWS DIFFER)")
        ref = ref if ref is not None else rows
        print(f"  {engine} x{workers}: {fig['jobs']} jobs, {fig['rows']} grasps in {wall:.2f} s: "
              f"{fig['rows'] / wall:.2f} grasps/s, {fig['rows'] / wall / workers:.2f} per core; "
              f"jobs' own time {fig['job_s']:.2f} s, engine overhead {fig['overhead_per_job'] * 1e3:.0f} ms/job "
              f"({100 * fig['overhead_per_job'] * fig['jobs'] / max(fig['job_s'], 1e-9):.1f} % of job time){same}")


if __name__ == "__main__":
    main()
