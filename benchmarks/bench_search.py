"""Pose-search speed: screen rate, force-closure grasps per second, first grasp, the ratio to a loop of
`Planner` over the same candidates, the per-stage split, --workers 2, `eegrasp search`/`plan` end to end,
and the two micro-costs the search fixed (BLAS threads on small products, the couplings' value path).

Run: `PYTHONPATH=. python benchmarks/bench_search.py [--budget N] [--quick]`. Prints figures (wall and CPU
seconds: on a shared machine CPU time is the steadier one); asserts nothing. Targets (one core,
HERI II): ≥ 2,000 poses screened/s, ≥ 20 force-closure grasps/s, first grasp ≤ 0.5 s, `search --top 10`
≤ 3 s end to end, ≥ 10× the Planner loop, `plan` ≤ 0.5 s end to end.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI does (measured below)

import argparse
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eegrasp.hand import load_hand  # noqa: E402
from eegrasp.objects.io import load_object  # noqa: E402
from eegrasp.planner.pipeline import primitive_columns  # noqa: E402
from eegrasp.primitives.cache import cached_primitives  # noqa: E402
from eegrasp.search import SearchSettings, search  # noqa: E402
from eegrasp.search.candidates import Space, surface_candidates  # noqa: E402
from eegrasp.search.evaluate import GRASP, category, plan_at  # noqa: E402
from eegrasp.search.run import make_context  # noqa: E402
from eegrasp.search.screen import screen  # noqa: E402

PAPER = ("object01", "object02", "object03")


def clocks() -> tuple[float, float]:
    """(wall, CPU of this process) now."""
    return time.perf_counter(), time.process_time()


def screen_rate(ctx, n: int, pad: bool) -> tuple[float, float]:
    """Candidates screened per second (wall, CPU) over n candidates, with the pad model's screen (the
    default: the fingers' solids along their sweeps too) or the frame model's (fingertip points)."""
    c = ctx.cache
    s = ctx.planner.settings
    cand = surface_candidates(ctx.shape, c.axis, c.centre, c.reach, 0, n, Space())
    screen(c, ctx.shape, cand, s.gap, pad=pad, clearance=s.clearance)  # warm-up
    w, p = clocks()
    screen(c, ctx.shape, cand, s.gap, pad=pad, clearance=s.clearance)
    w2, p2 = clocks()
    return n / (w2 - w), n / (p2 - p)


def found_rate(hand, cols, spec, budget: int) -> tuple[int, float, float]:
    """(FC grasps found, per wall second, per CPU second) of hand cache + candidates + screen + planner
    (no robust stage: K = 0 perturbations)."""
    w, p = clocks()
    res = search(hand, cols, spec.superquadric, spec.external_wrench(),
                 SearchSettings(budget=budget, top=1, perturbations=0))
    w2, p2 = clocks()
    n = res.summary["grasps_found"]
    return n, n / (w2 - w), n / (p2 - p)


def loop_ratio(hand, cols, spec, n: int) -> dict[str, float]:
    """Planner over every one of the first n candidates vs the search (screen + planner on survivors)."""
    s = SearchSettings(budget=n, top=1, perturbations=0)
    ctx = make_context(hand, cols, spec.superquadric, spec.external_wrench(), s)
    cand = surface_candidates(ctx.shape, ctx.cache.axis, ctx.cache.centre, ctx.cache.reach, 0, n, Space())
    w, p = clocks()
    found = sum(category(plan_at(ctx, R, pos)) == GRASP for R, pos in zip(cand.rotation, cand.position, strict=True))
    w2, p2 = clocks()
    res = search(hand, cols, spec.superquadric, spec.external_wrench(), s)
    w3, p3 = clocks()
    t = res.summary["time_s"]
    fast = t["screen"] + t["plan"] + t["candidates"] + t["hand_cache"]
    fast_cpu = (p3 - p2) * fast / max(t["total"], 1e-9)  # the robust stage's share taken out
    return {"loop_s": round(w2 - w, 2), "loop_cpu_s": round(p2 - p, 2), "loop_found": found,
            "search_s": round(fast, 2), "search_cpu_s": round(fast_cpu, 2), "search_found": res.summary["grasps_found"],
            "ratio_wall": round((w2 - w) / fast, 1), "ratio_cpu": round((p2 - p) / fast_cpu, 1),
            "stages_s": t}


def cli(args: list[str]) -> tuple[float, float]:
    """(wall, CPU of the child) of one `python -m eegrasp ARGS` run."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("OPENBLAS_NUM_THREADS", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w = time.perf_counter()
    subprocess.run([sys.executable, "-m", "eegrasp", *args], cwd=REPO, env=env, capture_output=True, check=True)
    w2 = time.perf_counter()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return w2 - w, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def micro() -> None:
    """(N, 3) @ (3, 3) with the default BLAS threads vs one; coupling value path vs value+derivative."""
    code = ("import numpy as np, time; a = np.random.rand(250000, 3); R = np.eye(3); a @ R; t = time.perf_counter()\n"
            "for _ in range(20): a @ R\nprint((time.perf_counter() - t) / 20 * 1e3)")
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    many = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout)
    one = float(subprocess.run([sys.executable, "-c", code], env=dict(env, OPENBLAS_NUM_THREADS="1"),
                               capture_output=True, text=True).stdout)
    print(f"(250000,3)@(3,3): default BLAS threads {many:.2f} ms, one thread {one:.2f} ms ({many / one:.1f}x)")
    hand = load_hand(REPO / "profiles/heri_ii.yaml")
    qa = np.random.default_rng(0).uniform(hand.actuator_lower, hand.actuator_upper, size=(120, 4))
    for wd, name in ((True, "value + derivative"), (False, "value only")):
        t = time.perf_counter()
        for _ in range(100):
            hand._couple(qa, wd)
        print(f"HERI II couplings, 120 configurations, {name}: {(time.perf_counter() - t) * 10:.2f} ms")


def held_sweep(budget: int, top: int, extra: list[str]) -> None:
    """`eegrasp search HERI II OBJECT --validate [extra]` on every shipped object: the held fraction of the
    top K, which ranks dropped (with their push figure) and the CPU seconds of each search."""
    import json
    import tempfile

    from eegrasp.cli.search import _closing_line

    total = held = 0
    folder = Path(tempfile.mkdtemp(prefix="bench_search_"))  # two sweeps at once do not share files
    print(f"documents and summaries in {folder}")
    for obj in sorted((REPO / "objects").glob("*.yaml")):
        out, docs = folder / f"{obj.stem}.json", folder / f"{obj.stem}.jsonl"
        env = dict(os.environ, PYTHONPATH=str(REPO))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        w = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "eegrasp", "search", "profiles/heri_ii.yaml", str(obj), "--budget",
                            str(budget), "--top", str(top), "--validate", "--summary", str(out), "-o", str(docs),
                            *extra], cwd=REPO, env=env, capture_output=True, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if r.returncode != 0:
            print(f"{obj.stem}: exit {r.returncode}: {r.stderr.strip()[-200:]}")
            continue
        sm = json.loads(out.read_text())
        v = sm.get("validation", {})
        total += v.get("validated", 0)
        held += v.get("held", 0)
        lines = [json.loads(x) for x in docs.read_text().splitlines()]
        drops = [f"rank {d['search']['rank']} (pushes {d['search']['robust'].get('disturbance_resisted', 1.0):.2f}, "
                 f"{d['simulation']['max_displacement_m'] * 1e3:.0f} mm, {d['simulation']['max_rotation_deg']:.0f} deg)"
                 for d in lines if not d["simulation"]["held"]]
        print(f"{obj.stem}: {time.perf_counter() - w:.1f} s wall, {cpu:.1f} s CPU: {_closing_line(sm)}"
              + (f"; dropped: {', '.join(drops)}" if drops else ""))
    print(f"held in MuJoCo: {held}/{total} of the top {top} over the shipped objects"
          + (f" ({100 * held / total:.0f} %)" if total else "") + f"; load average {os.getloadavg()[0]:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--quick", action="store_true", help="skip the Planner loop and the CLI runs")
    ap.add_argument("--held", action="store_true", help="only: the held fraction of the top K in MuJoCo")
    ap.add_argument("--top", type=int, default=10, help="--held: K, the grasps printed and validated per object")
    ap.add_argument("--search-args", default="", help="--held: extra `eegrasp search` options, e.g. "
                    "'--contact-point frame' or '--friction-safety 1'")
    a = ap.parse_args()
    if a.held:
        held_sweep(a.budget, a.top, a.search_args.split())
        return
    hand = load_hand(REPO / "profiles/heri_ii.yaml")
    cols = primitive_columns(cached_primitives(hand).available, hand.n_actuators)
    for name in PAPER:
        spec = load_object(REPO / f"objects/{name}.yaml")
        s = SearchSettings(budget=a.budget)
        ctx = make_context(hand, cols, spec.superquadric, spec.external_wrench(), s)
        sw, sp = screen_rate(ctx, 4096, pad=True)
        fw, fp = screen_rate(ctx, 4096, pad=False)
        nf, fcw, fcp = found_rate(hand, cols, spec, a.budget)
        print(f"{name}: screen (pad model) {sw:,.0f}/s wall, {sp:,.0f}/s CPU; (frame model) {fw:,.0f}/s wall, "
              f"{fp:,.0f}/s CPU; FC grasps found {nf}: {fcw:.1f}/s wall, {fcp:.1f}/s CPU (cache+screen+plan)")
        w, p = clocks()
        res = search(hand, cols, spec.superquadric, spec.external_wrench(), s)
        w2, p2 = clocks()
        sm = res.summary
        per_s = sm["grasps_found"] / max(sm["time_s"]["screen"] + sm["time_s"]["plan"], 1e-9)
        print(f"   search budget {a.budget}: "
              f"{sm['grasps_found']} FC grasps, {per_s:.1f}/s (screen+plan), "
              f"first at {sm['rates']['first_grasp_s']} s; "
              f"{w2 - w:.2f} s wall / {p2 - p:.2f} s CPU; stages {sm['time_s']}; rejected {sm['rejected']}")
        if res.grasps:
            g = res.grasps[0]
            print(f"   best: ε {g.result.margin:.4f}, P(FC) {g.robust.fc_probability:.2f}, "
                  f"ε_q25 {g.robust.epsilon_q25:.4f}")
    print(f"load: {os.getloadavg()}")
    o1 = load_object(REPO / "objects/object01.yaml")
    w = time.perf_counter()
    r1 = search(hand, cols, o1.superquadric, o1.external_wrench(), SearchSettings(budget=a.budget, workers=1))
    w1 = time.perf_counter()
    r2 = search(hand, cols, o1.superquadric, o1.external_wrench(), SearchSettings(budget=a.budget, workers=2))
    w2 = time.perf_counter()
    same = [g.candidate for g in r1.grasps] == [g.candidate for g in r2.grasps]
    print(f"object01 --workers 1: {w1 - w:.2f} s; --workers 2: {w2 - w1:.2f} s ({(w1 - w) / (w2 - w1):.2f}x); "
          f"same grasps: {same}")
    micro()
    if a.quick:
        return
    print("Planner loop vs search, object01, 600 candidates:", loop_ratio(hand, cols, load_object(
        REPO / "objects/object01.yaml"), 600))
    for args in (["search", "profiles/heri_ii.yaml", "objects/object01.yaml", "--top", "10"],
                 ["plan", "profiles/heri_ii.yaml", "objects/object01.yaml"]):
        runs = [cli(args) for _ in range(3)]
        print(f"eegrasp {' '.join(args)}: wall {min(r[0] for r in runs):.2f} s, CPU {min(r[1] for r in runs):.2f} s "
              "(best of 3, primitives cache warm)")


if __name__ == "__main__":
    main()
