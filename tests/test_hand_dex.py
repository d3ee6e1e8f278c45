"""Allegro and Barrett as their makers ship them: extract, plan, simulate, and `eegrasp init`.

The plain URDFs (no SRDF, no profile) come from ../shared/reference/dex; the tests skip without them.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eegrasp.hand import load_hand
from tests.conftest import OBJECTS, REPO, run_cli
from tests.test_hand_infer import ALLEGRO, BARRETT, dex_or_skip

BH8_COUPLINGS = """  couplings:   # the BH8's real transmission: one spread motor, one flexion motor per finger
    finger_2_prox_joint: {joint: finger_1_prox_joint, multiplier: -1.0}
    finger_1_dist_joint: {joint: finger_1_med_joint, multiplier: 0.3217}
    finger_2_dist_joint: {joint: finger_2_med_joint, multiplier: 0.3217}
    finger_3_dist_joint: {joint: finger_3_med_joint, multiplier: 0.3217}
"""

# the consistent-spread planning of coupled fingers (eegrasp/planner/shared.py) is the planning-frame model's
FRAME = ("--contact-point", "frame")


def _extract(hand: Path | str, tmp_path: Path) -> list[tuple[str, list[str]]]:
    out = tmp_path / "prims.json"
    r = run_cli("extract", str(hand), "-o", str(out))
    assert r.returncode == 0, r.stderr
    return [(p["type"], p["fingers"]) for p in json.loads(out.read_text())["primitives"]]


def test_allegro_extract(tmp_path: Path) -> None:
    """Trig, TipFlex, FingFlex per finger; PinchTight between the thumb and each other finger."""
    dex_or_skip()
    prims = _extract(ALLEGRO, tmp_path)
    fingers = [f"link_{k}.0_tip" for k in (3, 7, 11, 15)]
    for kind in ("trig", "tipFlex", "fingFlex"):
        assert sorted(f[0] for t, f in prims if t == kind) == sorted(fingers), kind
    pinches = {tuple(sorted(f)) for t, f in prims if t == "pinchTight"}
    for other in fingers[:3]:
        assert tuple(sorted(("link_15.0_tip", other))) in pinches


def _bh8_profile(tmp_path: Path) -> Path:
    """The `eegrasp init` profile of the dex Barrett with the BH8's couplings declared (4 motors)."""
    prof = tmp_path / "bh8.yaml"
    r = run_cli("init", str(BARRETT), "-o", str(prof))
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in prof.read_text().splitlines()
             if not any(f'name: "{j}"' in ln for j in ("finger_2_prox_joint", "finger_1_dist_joint",
                                                        "finger_2_dist_joint", "finger_3_dist_joint"))]
    text = "\n".join(lines).replace("  # couplings: {JOINT", BH8_COUPLINGS + "  # couplings: {JOINT") + "\n"
    prof.write_text(text)
    return prof


def _ball_at(tmp_path: Path, z: float) -> Path:
    """objects/sphere_barrett.yaml (the 7 cm, 150 g ball) with its centre moved to height z (m)."""
    src = (OBJECTS / "sphere_barrett.yaml").read_text()
    assert "position: [0.0, 0.0, 0.12]" in src
    out = tmp_path / f"ball_{z:g}.yaml"
    out.write_text(src.replace("position: [0.0, 0.0, 0.12]", f"position: [0.0, 0.0, {z}]"))
    return out


def test_barrett_extract_and_the_spread_coupling(tmp_path: Path) -> None:
    """As shipped (no couplings in the URDF) every joint is its own motor: no primitive moves two tips.
    With the BH8's couplings declared in the `eegrasp init` profile, the spread moves fingers 1 and 2."""
    dex_or_skip()
    plain = _extract(BARRETT, tmp_path)
    assert {t for t, _ in plain} >= {"trig", "pinchTight"}
    assert not any(t.startswith("singleJointMultipleTips") for t, _ in plain)
    coupled = _extract(_bh8_profile(tmp_path), tmp_path)
    assert ("singleJointMultipleTips_2", ["finger_1", "finger_2"]) in coupled


def test_coupled_bh8_contacts_share_one_spread_and_hold(tmp_path: Path) -> None:
    """The spread motor turns fingers 1 and 2: the planned contacts must be reached by ONE motor vector.

    Planning each finger on its own used to pair finger 1 at spread -0.48 rad with finger 2 at -2.75 rad
    (ε 0.05 at z = 13 cm) and then drop finger 2 from the pre-grasp: nothing touched the ball in MuJoCo.
    At z = 18 cm the three tips close around it (ε ≈ 0.25) and MuJoCo holds it."""
    dex_or_skip()
    prof = _bh8_profile(tmp_path)
    plan = tmp_path / "plan.json"
    r = run_cli("plan", str(prof), str(_ball_at(tmp_path, 0.18)), "-o", str(plan), *FRAME, cwd=REPO)
    assert r.returncode == 0, r.stderr
    doc = json.loads(plan.read_text())
    assert doc["status"] == "ok" and doc["force_closure"]["holds"] and doc["force_closure"]["margin"] > 0.1
    assert not any("shares an actuator" in w for w in doc["warnings"])
    pre = doc["motors"]["pregrasp"]
    at = {c["finger"]: c["motors_at_contact"] for c in doc["contacts"]}
    assert sorted(at) == ["finger_1", "finger_2", "finger_3"]
    assert at["finger_1"][0] == at["finger_2"][0] == pre[0] != 0.0  # one spread value for both fingers
    assert at["finger_1"][2] == pre[2] and at["finger_2"][3] == pre[3] and at["finger_3"][1] == pre[1]
    assert at["finger_1"][2] == pytest.approx(at["finger_2"][3], abs=1e-2)  # mirror-symmetric ball
    r = run_cli("simulate", str(plan), "--json-only", cwd=REPO)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["held_under_gravity"] and rep["held"]
    assert rep["contacts"]["simulated_fingers"] == ["finger_1", "finger_2", "finger_3"]


def test_coupled_bh8_pad_contacts_share_one_spread(tmp_path: Path) -> None:
    """The pad model (the default) plans the coupled BH8 at ONE spread value too: fingers 1 and 2 close
    their own flexion motors to the first touch of their solids with the spread held at each candidate.

    Before, each finger's pad region was sampled on its own (z = 18 cm: finger 1 touched at spread
    -0.86 rad, finger 2 at -0.68), the pre-grasp kept finger 1's value and finger 2 missed its planned
    contact. Now both contacts are at one spread, mirror-symmetric on the centred ball, and MuJoCo holds
    the ball under gravity. Planned for the weight alone the grip forces are the minimal ones (at the
    friction limit), so the 25 % disturbances shake it loose; planned with a friction margin
    (`--friction-safety 2`: the cones of μ/2) it holds them."""
    dex_or_skip()
    prof = _bh8_profile(tmp_path)
    ball = _ball_at(tmp_path, 0.18)
    for name, extra in (("weight", ()), ("margin", ("--friction-safety", "2"))):
        plan = tmp_path / f"{name}.json"
        r = run_cli("plan", str(prof), str(ball), "-o", str(plan), *extra, cwd=REPO)
        assert r.returncode == 0, r.stderr
        doc = json.loads(plan.read_text())
        assert doc["status"] == "ok" and doc["force_closure"]["holds"], doc["reason"]
        assert not any("shares an actuator" in w for w in doc["warnings"])
        pre = doc["motors"]["pregrasp"]
        at = {c["finger"]: c["motors_at_contact"] for c in doc["contacts"]}
        assert sorted(at) == ["finger_1", "finger_2", "finger_3"]
        assert {c["link"] for c in doc["contacts"]} == {f"finger_{k}_dist_link" for k in (1, 2, 3)}
        assert at["finger_1"][0] == at["finger_2"][0] == pre[0] < -0.1  # one spread value, away from the open 0
        assert at["finger_1"][2] == pre[2] and at["finger_2"][3] == pre[3] and at["finger_3"][1] == pre[1]
        assert at["finger_1"][2] == pytest.approx(at["finger_2"][3], abs=2e-2)  # mirror-symmetric ball
        r = run_cli("simulate", str(plan), "--json-only", cwd=REPO)
        assert r.returncode == 0, r.stderr
        rep = json.loads(r.stdout)
        assert rep["held_under_gravity"], name
        assert rep["contacts"]["simulated_fingers"] == ["finger_1", "finger_2", "finger_3"]
        if name == "margin":
            assert rep["held"]


def test_coupled_bh8_search_finds_force_closure(tmp_path: Path) -> None:
    """`eegrasp search` on the coupled BH8 around the fingertip grasp: every planned pose is consistent.
    At z = 13 cm a consistent fingertip grasp needs μ ≥ 1.65 (the tips meet the ball above its equator)."""
    dex_or_skip()
    prof = _bh8_profile(tmp_path)
    r = run_cli("plan", str(prof), str(_ball_at(tmp_path, 0.13)), *FRAME, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["status"] == "no_grasp" and "would need friction μ ≥ 1.6" in r.stderr
    out = tmp_path / "found.jsonl"
    summary = tmp_path / "summary.json"
    r = run_cli("search", str(prof), str(_ball_at(tmp_path, 0.18)), "--budget", "4",
                "--near", "10,10", "--perturbations", "1", *FRAME, "--top", "2", "-o", str(out),
                "--summary", str(summary), cwd=REPO)
    assert r.returncode == 0, r.stderr
    s = json.loads(summary.read_text())
    assert s["grasps_found"] >= 2 and s["rejected"]["no_admissible_forces"] <= 2
    for line in out.read_text().splitlines():
        doc = json.loads(line)
        assert doc["force_closure"]["holds"]
        spread = {c["motors_at_contact"][0] for c in doc["contacts"] if c["finger"] != "finger_3"}
        assert spread == {doc["motors"]["pregrasp"][0]}


@pytest.mark.parametrize("point", ["pad", "frame"])
def test_coupled_bh8_every_ok_plan_has_one_spread(tmp_path: Path, point: str) -> None:
    """Over ball positions around the fingertip grasp (heights 15-19 cm, off-centre by up to 1 cm),
    every `ok` plan of either contact model puts fingers 1 and 2 at the same spread value, which is
    the pre-grasp's; every other motor at its finger's contact value (checkable by hand)."""
    dex_or_skip()
    from eegrasp.objects.io import load_object, parse_pose
    from eegrasp.planner import Planner, PlanSettings

    hand = load_hand(_bh8_profile(tmp_path))
    spec = load_object(OBJECTS / "sphere_barrett.yaml")
    planner = Planner(PlanSettings(contact_point=point))  # type: ignore[arg-type]
    oks = 0
    for x, y, z in ((0, 0, 0.15), (0.01, 0, 0.17), (0, 0, 0.18), (0, -0.01, 0.18), (-0.005, 0.005, 0.19)):
        at = spec.with_pose(parse_pose(f"{x},{y},{z},0,0,0"))
        res = planner.plan(hand, at.superquadric, at.external_wrench(), ())
        if res.status != "ok":
            continue
        oks += 1
        pre = res.motors["pregrasp"]
        q = {c.finger: c.motors_at_contact for c in res.contacts}
        assert {"finger_1", "finger_2"} <= set(q), (x, y, z)
        assert q["finger_1"][0] == q["finger_2"][0] == pre[0], (x, y, z)
        assert q["finger_1"][2] == pre[2] and q["finger_2"][3] == pre[3]
        if "finger_3" in q:
            assert q["finger_3"][1] == pre[1]
        assert not any("shares an actuator" in w for w in res.warnings)
    assert oks >= 3


def test_coupled_bh8_search_from_the_object_file(tmp_path: Path) -> None:
    """`eegrasp search` on the coupled BH8 from objects/sphere_barrett.yaml as shipped (centre 12 cm
    above the palm, where no single plan grasps it): the pad model finds force-closure grasps near it,
    each planned at one spread value for fingers 1 and 2, and MuJoCo holds the printed one."""
    dex_or_skip()
    prof = _bh8_profile(tmp_path)
    out = tmp_path / "found.jsonl"
    summary = tmp_path / "summary.json"
    # --friction-safety 1: the planner's own cones (search's default 2 finds none in these 72 poses)
    r = run_cli("search", str(prof), str(OBJECTS / "sphere_barrett.yaml"), "--budget", "72", "--top", "1",
                "--perturbations", "1", "--friction-safety", "1", "--validate", "-o", str(out),
                "--summary", str(summary), cwd=REPO)
    assert r.returncode == 0, r.stderr
    s = json.loads(summary.read_text())
    assert s["grasps_found"] >= 1 and s["returned"] == 1
    (line,) = out.read_text().splitlines()
    doc = json.loads(line)
    assert doc["status"] == "ok" and doc["force_closure"]["holds"]
    at = {c["finger"]: c["motors_at_contact"] for c in doc["contacts"]}
    assert sorted(at) == ["finger_1", "finger_2", "finger_3"]
    assert at["finger_1"][0] == at["finger_2"][0] == doc["motors"]["pregrasp"][0] != 0.0
    assert doc["simulation"]["held"] and doc["simulation"]["held_under_gravity"]


def test_allegro_search_finds_a_grasp_that_holds(tmp_path: Path) -> None:
    """`eegrasp search` on the plain Allegro URDF (fingers inferred, hand data estimated) around
    objects/sphere_allegro.yaml: force-closure grasps, and MuJoCo holds the printed one."""
    dex_or_skip()
    out = tmp_path / "found.jsonl"
    summary = tmp_path / "summary.json"
    r = run_cli("search", str(ALLEGRO), str(OBJECTS / "sphere_allegro.yaml"), "--budget", "40", "--top", "1",
                "--perturbations", "1", "--validate", "-o", str(out), "--summary", str(summary), cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("hand data estimated") == 1
    s = json.loads(summary.read_text())
    assert s["grasps_found"] >= 1 and s["returned"] == 1
    (line,) = out.read_text().splitlines()
    doc = json.loads(line)
    assert doc["status"] == "ok" and doc["force_closure"]["holds"] and len(doc["contacts"]) >= 3
    assert "link_15.0_tip" in {c["finger"] for c in doc["contacts"]}  # the inferred thumb opposes
    assert doc["simulation"]["held"] and doc["simulation"]["held_under_gravity"]


# Barrett with the pad model (the default): its links' solids first touch the sphere at points whose
# forces would need μ ≥ 1.09 (no_grasp at the estimated 0.5); the planning-frame model still grasps it.
@pytest.mark.parametrize(("hand", "obj", "extra"), [(ALLEGRO, "sphere_allegro", ()),
                                                    (BARRETT, "sphere_barrett", ("--contact-point", "frame"))],
                         ids=["allegro", "barrett"])
def test_plain_urdf_plan_holds_in_simulation(tmp_path: Path, hand: Path, obj: str, extra: tuple[str, ...]) -> None:
    """plan on the plain URDF (estimates, one warning) finds a force-closure grasp that MuJoCo holds."""
    dex_or_skip()
    plan = tmp_path / "plan.json"
    r = run_cli("plan", str(hand), str(OBJECTS / f"{obj}.yaml"), "-o", str(plan), *extra, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("hand data estimated") == 1
    doc = json.loads(plan.read_text())
    assert doc["status"] == "ok" and doc["force_closure"]["holds"]
    assert len(doc["contacts"]) >= 3
    r = run_cli("simulate", str(plan), "--json-only", cwd=REPO)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["held_under_gravity"] and rep["held"]


def test_init_profile_round_trip(tmp_path: Path) -> None:
    """The written profile loads with `check`, declares what was inferred and estimated, and plans alike."""
    dex_or_skip()
    prof = tmp_path / "allegro.yaml"
    r = run_cli("init", str(ALLEGRO), "-o", str(prof))
    assert r.returncode == 0, r.stderr
    text = prof.read_text()
    assert "# stiffness estimate: the torque limit reached at half the joint range" in text
    assert "torque_limit: 10" in text and "friction: 0.5   # estimate" in text
    assert 'opposing_finger: "link_15.0_tip"   # inferred: its closing motion opposes' in text
    r = run_cli("check", str(prof), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["opposing_finger"] == "link_15.0_tip" and s["inferred"] == [] and s["warnings"] == []
    assert s["hand_data"]["stiffness"] and s["hand_data"]["friction"]
    plain = load_hand(ALLEGRO, collision=False)
    assert plain.data.stiffness is not None
    assert [a["stiffness"] for a in s["actuators"]] == pytest.approx(list(plain.data.stiffness), rel=1e-5)
    r = run_cli("plan", str(prof), str(OBJECTS / "sphere_allegro.yaml"), cwd=REPO)
    assert r.returncode == 0 and json.loads(r.stdout)["status"] == "ok", r.stderr
    assert "estimated" not in r.stderr and "inferred" not in r.stderr
    # the output is checked first: an existing file is kept unless --force
    before = prof.read_text()
    r = run_cli("init", str(ALLEGRO), "-o", str(prof))
    assert r.returncode == 2 and "already exists" in r.stderr and prof.read_text() == before
    r = run_cli("init", str(prof))
    assert r.returncode == 2 and "already a profile" in r.stderr and r.stderr.count("\n") == 1


def test_a_no_grasp_plan_reads_back(tmp_path: Path) -> None:
    """A no_grasp plan whose contacts were in force closure (the FSR Allegro: a sensor pad 2.5 mm inside
    the ball at the pre-grasp) is written without a closure claim, so show and simulate read it."""
    dex_or_skip()
    fsr = ALLEGRO.parent / "variation" / "allegro_hand_right_fsr_simple.urdf"
    plan = tmp_path / "plan.json"
    r = run_cli("plan", str(fsr), str(OBJECTS / "sphere_allegro.yaml"), "-o", str(plan), cwd=REPO)
    assert r.returncode == 0, r.stderr
    doc = json.loads(plan.read_text())
    assert doc["status"] == "no_grasp" and "inside the object" in doc["reason"]
    assert doc["force_closure"]["holds"] is False and doc["force_closure"]["margin"] > 0
    r = run_cli("simulate", str(plan), cwd=REPO)
    assert r.returncode == 2 and "nothing to simulate" in r.stderr and r.stderr.count("\n") == 1
    r = run_cli("show", str(plan), "-o", str(tmp_path / "plan.png"), cwd=REPO)
    assert r.returncode == 0, r.stderr


def test_allegro_grazing_path_sample_is_taken_as_is_not_refined() -> None:
    """A multi-actuator finger's surface sample 10 nm–1 µm outside with no touch along its path from
    open is a grazing contact at the sample itself (a bracket of width 0). Refining it as a bracket
    (no sign change inside) was an internal error: this pose, one of `eegrasp search ALLEGRO
    objects/sphere_allegro.yaml --budget 300`'s perturbed re-plans, stopped the search with exit 1."""
    dex_or_skip()
    import numpy as np

    from eegrasp.objects.io import load_object
    from eegrasp.objects.superquadric import Superquadric
    from eegrasp.planner.pipeline import primitive_columns
    from eegrasp.primitives.cache import cached_primitives
    from eegrasp.search import SearchSettings
    from eegrasp.search.evaluate import plan_at
    from eegrasp.search.run import make_context

    hand = load_hand(ALLEGRO)
    cols = primitive_columns(cached_primitives(hand).available, hand.n_actuators)
    spec = load_object(OBJECTS / "sphere_allegro.yaml")
    ctx = make_context(hand, cols, spec.superquadric, spec.external_wrench(), SearchSettings())
    R = np.array([[-0.35190263482104644, 0.13316553686031468, 0.9265157718024606],
                  [0.12822383309023705, -0.9736394437811315, 0.1886395561413765],
                  [0.9272125884788515, 0.185184160516694, 0.3255512900605295]])
    p = np.array([0.05543165633364316, 0.006160037582249991, 0.01442223262003195])
    res = plan_at(ctx, R, p)  # the search's own planner and load at this pose
    sq = Superquadric(spec.superquadric.a, spec.superquadric.eps, p, R, "sphere_allegro")
    assert res.status == "ok" and all(not r.empty for r in res.regions)
    for c in res.contacts:  # every contact on the surface, grazing ones within the surface tolerance
        assert abs(float(sq.radial_distance(np.asarray(c.point)[None])[0])) <= 1e-6
