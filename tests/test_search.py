"""`eegrasp search`: analytic grasps found, every document a valid plan, determinism, bad input.

Budgets are small so the whole file stays within a few tens of seconds; the search itself is
deterministic, so a small budget gives the same answer every run.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from eegrasp.hand import load_hand
from eegrasp.objects.io import load_object
from eegrasp.objects.superquadric import Superquadric
from eegrasp.plan import Plan
from eegrasp.planner.pipeline import PlanSettings, PrimitiveColumn, check_hand
from eegrasp.search import SearchSettings, search
from eegrasp.search.candidates import Space
from eegrasp.search.disturb import disturbance_resisted
from eegrasp.search.evaluate import GRASP, category, plan_at, robust_many
from eegrasp.search.output import grasp_document, jsonl
from eegrasp.search.run import make_context
from tests.conftest import OBJECTS, PROFILES, run_cli
from tests.plan_rules import assert_valid

G = 9.80665


def heri_columns(hand) -> tuple[PrimitiveColumn, ...]:
    """HERI II's five primitives (a trig per finger, pinchTight[finger_2, thumb]) without extracting."""
    up = np.asarray(hand.actuator_upper, float)
    cols = [PrimitiveColumn(f"trig[{f.name}]", "trig", (f.name,), np.eye(4)[i] * up[i])
            for i, f in enumerate(hand.fingers)]
    cols.append(PrimitiveColumn("pinchTight[finger_2,thumb]", "pinchTight", ("finger_2", "thumb"),
                                np.array([0.0, 0.9, 0.0, 0.52])))
    return tuple(cols)


@pytest.fixture(scope="module")
def heri():
    return load_hand(PROFILES / "heri_ii.yaml")


def _docs(hand, cols, spec, settings, profile="profiles/heri_ii.yaml"):
    res = search(hand, cols, spec.superquadric, spec.external_wrench(), settings)
    docs = [grasp_document(g, k + 1, hand, profile, "0" * 64, spec, settings) for k, g in enumerate(res.grasps)]
    return res, docs


def test_parallel_gripper_finds_the_antipodal_face_centre_grasp():
    """Soft pads on a 30 × 20 × 40 mm box: the search finds the grasp squeezing the two faces 30 mm apart
    at their centres, with the hand-computed ε, and prints the grasps in the robust order (pushes first).
    (It used to print that grasp first: the 17-grasp robust pool then held the box's symmetric copies of a
    few grasps; with each printed once the pool reaches a grasp on the faces 40 mm apart, 2.5 mm off
    centre, that resists 9 of the 14 pushes where the face-centre grasp resists 7.)

    Hand-computed ε (soft contacts, ρ = a_max = 0.02, m = 8, μ = 0.8, γ = 0.003): the jaws press ±y faces
    (b = 0.01) with n = ∓e_y. Along a pure y-moment, only the torsion wrenches reach: ε ≤ γ/ρ = 0.15;
    the facets through the ±γ torsion pairs and the friction edges give ε = γ/ρ · μ/√(μ² + (γ/ρ)²·…)
    — rather than rely on that, the value is computed below from the definition with qhull on the
    test's own wrenches (independent of the planner's closure module) and compared.
    """
    hand = load_hand(PROFILES / "two_finger.yaml")
    # the paper's planning point: the pad model's contact is the pad-patch centroid, which sits off the
    # face centre by the patch's asymmetry (0.13 mm here), beyond this test's 10 µm face-centre check
    settings = PlanSettings(contact_model="soft", contact_point="frame")
    check_hand(hand, settings, "two_finger")
    sq = Superquadric(np.array([0.015, 0.01, 0.02]), np.array([0.1, 0.1]), np.array([0.0, 0.0, 0.1]), np.eye(3), "box")
    cols = _jaw_columns(hand)
    s = SearchSettings(plan=settings, budget=24 * 12, top=40, pose_noise=(0.0, 0.0), perturbations=0, per_approach=12)
    res = search(hand, cols, sq, np.array([0, 0, -0.1 * G, 0, 0, 0]), s)
    assert res.grasps, res.summary
    a = sq.a

    def in_box(g):
        pts = np.array([c.point for c in g.result.contacts])
        return (pts - g.position) @ g.rotation  # contact points in the box's own frame

    # antipodal face centres: both contacts on the pair of opposite faces 30 mm apart, at their centres
    centred = [g for g in res.grasps if np.allclose(np.abs(in_box(g)[:, 0]), a[0], atol=1e-5)
               and np.allclose(in_box(g)[:, 1:], 0.0, atol=1e-5)]
    assert centred, [np.round(in_box(g), 4).tolist() for g in res.grasps]
    best = centred[0]
    obj_pts = in_box(best)
    assert np.sign(obj_pts[0, 0]) == -np.sign(obj_pts[1, 0])
    eps = _soft_epsilon(obj_pts, -np.sign(obj_pts[:, 0])[:, None] * np.eye(3)[0], mu=0.8, gamma=0.003,
                        rho=float(a.max()), m=8)
    assert best.result.margin == pytest.approx(eps, rel=1e-6)
    # printed in the robust order (pushes resisted first, then ε: K = 0 here): the first resists at least as
    # many pushes as the face-centre grasp, and no printed grasp beats the first
    keys = [(g.robust.disturbance, g.result.margin) for g in res.grasps]
    assert keys[0][0] >= best.robust.disturbance
    assert all(k[0] < keys[0][0] or (k[0] == keys[0][0] and k[1] <= keys[0][1] + 1e-12) for k in keys)
    assert res.summary["symmetric_duplicates"] > 0  # the box's half-turns: each printed once


def _jaw_columns(hand) -> tuple[PrimitiveColumn, ...]:
    """The gripper's one primitive: both jaws closed."""
    return (PrimitiveColumn("close", "singleJointMultipleTips_2", ("left", "right"),
                            np.array([hand.actuator_upper[0]])),)


def _soft_epsilon(p, n, mu, gamma, rho, m):
    """ε from the definition: qhull on the primitive wrenches, built here (edges n + μ(cos t1 + sin t2),
    t1 = the least-aligned axis projected, plus the two torsion wrenches [n; ±γ n/ρ])."""
    from scipy.spatial import ConvexHull

    rows = []
    for pi, ni in zip(p, n, strict=True):
        k = int(np.argmin(np.abs(ni) + np.arange(3) * 1e-12))
        t1 = np.eye(3)[k] - ni[k] * ni
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(ni, t1)
        for j in range(m):
            th = 2 * np.pi * j / m
            f = ni + mu * (np.cos(th) * t1 + np.sin(th) * t2)
            rows.append(np.r_[f, np.cross(pi, f) / rho])
        for sgn in (1, -1):
            rows.append(np.r_[ni, (np.cross(pi, ni) + sgn * gamma * ni) / rho])
    hull = ConvexHull(np.array(rows))
    return float(-hull.equations[:, -1].max())


def test_sphere_grasps_pass_the_rules_with_epsilon_in_the_analytic_bounds():
    """Soft jaws on a 25 mm ball: every grasp found is a valid plan (tests/plan_rules.py) with
    0 < ε ≤ min(μ r/ρ, γ/ρ): a pure moment ⊥ the contact line comes only from tangential forces
    (|τ|/ρ ≤ μ r/ρ per unit normal force), one along it only from the pads' torsion (≤ γ/ρ)."""
    hand = load_hand(PROFILES / "two_finger.yaml")
    settings = PlanSettings(contact_model="soft")
    r = 0.0125
    sq = Superquadric(np.full(3, r), np.array([1.0, 1.0]), np.array([0.0, 0.0, 0.1]), np.eye(3), "ball")
    spec = _Spec(sq, np.array([0, 0, -0.05 * G, 0, 0, 0]))
    cols = _jaw_columns(hand)
    s = SearchSettings(plan=settings, budget=600, top=5, pose_noise=(0.0, 0.0), perturbations=0, per_approach=12)
    res, docs = _docs(hand, cols, spec, s, "profiles/two_finger.yaml")
    assert len(docs) >= 2, res.summary
    mu, gamma = hand.fingers[0].friction, hand.fingers[0].torsion_friction
    for d in docs:
        assert_valid(d)
        eps, rho = d["force_closure"]["margin"], d["force_closure"]["characteristic_length"]
        assert d["force_closure"]["holds"] and 0 < eps <= min(mu * r / rho, gamma / rho) + 1e-12
        c = np.asarray(d["object"]["position"])
        for ct in d["contacts"]:
            assert np.linalg.norm(np.asarray(ct["point"]) - c) == pytest.approx(r, abs=3e-3)


@dataclasses.dataclass
class _Spec:
    """A minimal object spec (as load_object returns) for shapes built in the test."""

    superquadric: Superquadric
    wrench: np.ndarray
    mass: float | None = None
    euler_deg: tuple = (0.0, 0.0, 0.0)
    euler_convention: str = "ZYZ"
    warnings: tuple = ()

    @property
    def name(self) -> str:
        return self.superquadric.name

    def external_wrench(self) -> np.ndarray:
        return self.wrench


def test_object03_force_closure_grasps_found_and_the_first_validated_holds(heri):
    """The paper's object 03 has no grasp at its paper pose (planner.md); the search finds some, and
    with --validate the first printed grasp holds in MuJoCo (held grasps are printed first)."""
    pytest.importorskip("mujoco")
    from eegrasp.search.validate import validate_documents

    spec = load_object(OBJECTS / "object03.yaml")
    s = SearchSettings(budget=1200, top=3, perturbations=2)
    res, docs = _docs(heri, heri_columns(heri), spec, s)
    assert res.summary["grasps_found"] >= 1 and docs
    for d in docs:
        assert_valid(d)
        assert d["force_closure"]["holds"] and d["penetrating_links"] == []
    validate_documents(docs, PROFILES / "heri_ii.yaml", None, {}, res.summary)
    v = res.summary["validation"]
    assert v["validated"] == len(docs) and 0 <= v["held"] <= len(docs)
    assert docs[0]["simulation"]["held"] is True, [d["simulation"] for d in docs]
    assert [d["simulation"]["held"] for d in docs] == sorted((d["simulation"]["held"] for d in docs), reverse=True)


def test_documents_round_trip_through_send_and_simulate_readers(heri, tmp_path):
    from eegrasp.driver.plan_input import validate_plan
    from eegrasp.sim.plan_input import read_plan

    spec = load_object(OBJECTS / "object01.yaml")
    s = SearchSettings(budget=600, top=3, perturbations=2)
    _, docs = _docs(heri, heri_columns(heri), spec, s)
    assert docs
    robust = [d["search"]["robust"] for d in docs]
    keys = [(r["disturbance_resisted"], r["force_closure_probability"], r["epsilon_q25"], r["epsilon_nominal"])
            for r in robust]
    assert keys == sorted(keys, reverse=True)  # the documented robust order, pushes first
    assert all(0 <= r["disturbance_resisted"] <= 1 and abs(r["disturbance_resisted"] * 14 - round(
        r["disturbance_resisted"] * 14)) < 1e-9 for r in robust)  # a count of the 14 push directions
    for line in jsonl(docs).splitlines():
        doc = json.loads(line)
        assert_valid(doc)
        sim = read_plan(tmp_path / "p.json", line)
        assert np.allclose(sim.position, doc["object"]["position"]) and sim.final.shape == (4,)
        sent = validate_plan("p.json", line.encode(), max_vel=1.0)
        assert sent is not None
        typed = Plan.parse("p.json", line)  # the typed reader: every field checked
        assert typed.status == "ok" and np.allclose(typed.object.position, doc["object"]["position"])


def test_same_bytes_whatever_the_workers(heri):
    spec = load_object(OBJECTS / "object01.yaml")
    base = SearchSettings(budget=480, top=3, perturbations=2)
    one = jsonl(_docs(heri, heri_columns(heri), spec, base)[1])
    two = jsonl(_docs(heri, heri_columns(heri), spec, dataclasses.replace(base, workers=2))[1])
    again = jsonl(_docs(heri, heri_columns(heri), spec, base)[1])
    assert one and one == two == again


def test_first_block_pieces_and_deferral_plan_the_same_set(heri, monkeypatch):
    """The first block is screened in pieces and its shallower stand-offs are planned after every deepest
    one (the first grasp sooner): the same candidates are planned, with the same outcomes, as when the
    block is screened and planned whole."""
    import eegrasp.search.run as run_mod

    spec = load_object(OBJECTS / "object03.yaml")
    s = SearchSettings(budget=640, top=3, perturbations=0)
    pieced = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(), s)
    whole_plan = run_mod._screen_and_plan
    monkeypatch.setattr(run_mod, "_pieces", lambda cand, first: [cand])
    monkeypatch.setattr(run_mod, "_screen_and_plan", lambda r, c, p, cand, deferred=None: whole_plan(r, c, p, cand))
    whole = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(), s)
    keys = ("candidates", "planned", "rejected", "grasps_found")
    assert {k: pieced.summary[k] for k in keys} == {k: whole.summary[k] for k in keys}
    assert [(g.candidate, g.result.margin) for g in pieced.grasps] == [
        (g.candidate, g.result.margin) for g in whole.grasps]
    assert pieced.summary["grasps_found"] > 0


def test_contenders_are_the_grasps_not_outranked_by_top_others_on_pushes():
    from eegrasp.search.run import _contenders

    d = {1: 1.0, 2: 0.5, 3: 1.0, 4: 0.9, 5: 0.9}
    assert _contenders([1, 2, 3, 4, 5], d, 2) == [1, 3]  # 2 grasps at 1.0: the rest are outranked
    assert _contenders([1, 2, 3, 4, 5], d, 3) == [1, 3, 4, 5]  # the tie at the cut stays
    assert _contenders([1, 2, 3, 4, 5], d, 1) == [1, 3]
    assert _contenders([1, 2, 3, 4, 5], d, 9) == [1, 2, 3, 4, 5]  # fewer grasps than the top


def test_skipping_outranked_grasps_prints_the_same_grasps(heri, monkeypatch):
    """Object 01 (5 of its best 17 resist fewer pushes than 10 others): re-planning every one of the best
    under perturbations prints the same grasps with the same figures."""
    import eegrasp.search.run as run_mod

    spec = load_object(OBJECTS / "object01.yaml")
    s = SearchSettings(budget=2000, top=10, perturbations=2)
    pruned = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(), s)
    monkeypatch.setattr(run_mod, "_contenders", lambda best, disturbance, top: list(best))
    full = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(), s)
    assert pruned.summary["robust"]["perturbed"] < full.summary["robust"]["perturbed"] == 17
    assert [(g.candidate, g.robust) for g in pruned.grasps] == [(g.candidate, g.robust) for g in full.grasps]


def test_a_smaller_top_prints_the_first_lines_of_the_default(heri):
    """The robust stage ranks the same pool for every --top up to 10, so --top 3 gives the first three
    grasps of --top 10 with the same figures (a pool cut to the printed count ranked fewer grasps and
    printed, on object 03, a grasp that the default's ranking puts lower and that drops in MuJoCo)."""
    from eegrasp.search.run import ranked_pool

    assert [ranked_pool(t) for t in (1, 3, 10, 11, 20)] == [17, 17, 17, 18, 32]
    spec = load_object(OBJECTS / "object03.yaml")
    ten = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(),
                 SearchSettings(budget=1200, top=10, perturbations=2))
    three = search(heri, heri_columns(heri), spec.superquadric, spec.external_wrench(),
                   SearchSettings(budget=1200, top=3, perturbations=2))
    distinct = ten.summary["grasps_found"] - ten.summary["symmetric_duplicates"]  # each symmetric pose once
    assert len(ten.grasps) == min(10, distinct)
    assert ten.summary["robust"]["evaluated"] == three.summary["robust"]["evaluated"] == min(17, distinct)
    assert [(g.candidate, g.robust) for g in three.grasps] == [(g.candidate, g.robust) for g in ten.grasps[:3]]


def test_a_sweeps_first_plan_evaluates_pairs_and_later_plans_the_placed_tables_with_the_same_bits(heri):
    """`eegrasp plan` plans once: the memoised sweep's features are placed in tables (for a search's
    hundreds of plans) only from its second use on, and both paths give the same plan, bit for bit."""
    import eegrasp.planner.pad_regions as pr
    from eegrasp.planner.pipeline import Planner

    spec = load_object(OBJECTS / "object01.yaml")
    planner = Planner(PlanSettings())
    pr._POSED.clear()
    runs = []
    for _ in range(2):
        r = planner.plan(heri, spec.superquadric, spec.external_wrench(), heri_columns(heri))
        runs.append((r, next(iter(pr._POSED.values()))[2]))
    (first, tables_after_first), (second, tables_after_second) = runs
    assert tables_after_first is None and tables_after_second is not None
    assert first.status == second.status == "ok" and first.margin == second.margin
    for a, b in zip(first.contacts, second.contacts, strict=True):
        assert np.asarray(a.point).tobytes() == np.asarray(b.point).tobytes()
        assert np.asarray(a.force).tobytes() == np.asarray(b.force).tobytes()
    assert all(first.motors[k].tobytes() == second.motors[k].tobytes() for k in first.motors)


def test_best_robust_quality_at_least_the_paper_pose(heri):
    """Objects 01, 02: the search's best robust figures ≥ the paper pose's under the same perturbations."""
    cols = heri_columns(heri)
    for name in ("object01", "object02"):
        spec = load_object(OBJECTS / f"{name}.yaml")
        s = SearchSettings(budget=200, top=2, perturbations=4, space=Space(near=(0.005, math.radians(10.0))))
        res = search(heri, cols, spec.superquadric, spec.external_wrench(), s)
        ctx = make_context(heri, cols, spec.superquadric, spec.external_wrench(), s)
        sq = spec.superquadric
        (_, paper), = robust_many(ctx, s.seed, s.perturbations, s.pose_noise, np.array([0]),
                                  sq.rotation[None], sq.position[None])  # candidate 0 of --near: the file pose
        at_paper = plan_at(ctx, sq.rotation, sq.position)
        pushes = disturbance_resisted(heri, at_paper, sq, ctx.planner.solver()) if category(at_paper) == GRASP else 0.0
        best = res.grasps[0].robust if res.grasps else None
        got = (best.disturbance, best.fc_probability, best.epsilon_q25) if best else (0.0, 0.0, 0.0)
        assert got >= (pushes, paper.fc_probability, paper.epsilon_q25), (name, res.summary)  # the ranking's order
        if name == "object01":  # its paper pose is a clean force-closure grasp: found, and matched or beaten
            assert best is not None and best.fc_probability > 0


# ----------------------------------------------------------------------------------- the command line
def test_cli_prints_jsonl_and_summary(tmp_path):
    out, summ = tmp_path / "g.jsonl", tmp_path / "s.json"
    r = run_cli("search", "profiles/heri_ii.yaml", "objects/object01.yaml", "--budget", "60", "--near", "3,5",
                "--top", "2", "--perturbations", "1", "--primitives", str(_prims(tmp_path)), "-o", str(out),
                "--summary", str(summ))
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    lines = out.read_text().splitlines()
    s = json.loads(summ.read_text())
    assert s["schema"] == "eegrasp/search-summary@1" and s["candidates"] == 60
    assert len(lines) == s["returned"] >= 1
    assert sum(s["rejected"].values()) + s["grasps_found"] == s["candidates"]
    assert r.stderr.strip().splitlines()[-1].startswith("eegrasp: search: 60 candidates")
    for line in lines:
        assert_valid(json.loads(line))


def _prims(tmp_path: Path) -> Path:
    p = tmp_path / "prims.json"
    if not p.exists():
        r = run_cli("extract", "profiles/heri_ii.yaml", "-o", str(p))
        assert r.returncode == 0, r.stderr
    return p


def test_cli_ungraspable_object_exit_0_empty_and_why(tmp_path):
    obj = tmp_path / "wall.yaml"
    obj.write_text("name: wall\nsuperquadric: {size: [1.0, 1.0, 1.0], exponents: [0.1, 0.1], unit: m}\n"
                   "pose: {position: [0, 0, 1.2], unit: m}\nmass: 1.0\n")
    summ = tmp_path / "s.json"
    r = run_cli("search", "profiles/heri_ii.yaml", str(obj), "--budget", "120", "--primitives",
                str(_prims(tmp_path)), "--summary", str(summ))
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    s = json.loads(summ.read_text())
    assert s["returned"] == 0 and "why_empty" in s and "no force-closure grasp" in s["why_empty"]
    assert sum(s["rejected"].values()) == 120


@pytest.mark.parametrize("args, field", [
    (["--budget", "0"], "--budget"),
    (["--pose-noise", "-1,2"], "--pose-noise"),
    (["--pose-noise", "2"], "--pose-noise"),
    (["--contact-model", "sticky"], "--contact-model"),
    (["--near", "a,b"], "--near"),
    (["--approach-cone", "0"], "--approach-cone"),
    (["--workers", "0"], "--workers"),
    (["--near", "5,10", "--approach-cone", "30"], "--near"),
    (["--time", "-1"], "--time"),
])
def test_cli_bad_input_one_line_exit_2_no_output(tmp_path, args, field):
    out = tmp_path / "g.jsonl"
    r = run_cli("search", "profiles/heri_ii.yaml", "objects/object01.yaml", *args, "-o", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("eegrasp: error:") and field in lines[0]
    assert not out.exists()
