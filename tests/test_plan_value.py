"""The typed plan value: one writer, one parser shared by send, simulate and emulate, the profile's
motor data carried in the plan, and a bounded read."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from eegrasp.errors import InputError
from eegrasp.plan import MAX_PLAN_BYTES, Plan
from tests.conftest import OBJECTS, PROFILES, run_cli

FIXTURE = Path(__file__).parent / "data" / "plan_heri_ok.json"


def fixture() -> dict:
    """A fresh copy of the hand-written HERI II plan."""
    return json.loads(FIXTURE.read_text())


@pytest.fixture(scope="module")
def heri_plan_text() -> str:
    """`eegrasp plan` on HERI II and object01, byte-stable (--no-timing)."""
    r = run_cli("plan", str(PROFILES / "heri_ii.yaml"), str(OBJECTS / "object01.yaml"), "--no-timing")
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_written_plan_parses_and_rewrites_to_the_same_bytes(heri_plan_text: str) -> None:
    """parse ∘ to_json is the identity on what the planner writes, and the new fields carry the inputs."""
    plan = Plan.parse("plan.json", heri_plan_text)
    assert plan.to_json() == heri_plan_text
    assert plan.status == "ok" and plan.n_motors == 4
    assert plan.object.mass == 0.1  # objects/object01.yaml
    np.testing.assert_array_equal(plan.hand.stiffness, [1.981511] * 4)  # profiles/heri_ii.yaml defaults
    np.testing.assert_array_equal(plan.hand.torque_limit, [3.3] * 4)
    np.testing.assert_array_equal(plan.hand.max_current_mA, [636] * 4)
    assert sum(c.force[2] for c in plan.contacts) == pytest.approx(0.1 * 9.80665, rel=1e-9)


def test_hand_written_plan_round_trips() -> None:
    """A plan with only the schema's required fields (and user fields trajectory, current_cap_mA) round-trips."""
    d = fixture()
    d["current_cap_mA"] = [100, 200, 300, 400]
    d["trajectory"] = {"t": [0.0, 1.0], "q": [[0.0] * 4, [0.3] * 4]}
    p = Plan.parse("plan.json", json.dumps(d))
    assert p.current_cap_mA == (100, 200, 300, 400) and p.trajectory is not None
    again = json.loads(p.to_json())
    assert again == json.loads(json.dumps(d))


def _bad(text_or_edit) -> str:
    """The fixture with one defect, as text."""
    if isinstance(text_or_edit, str):
        return text_or_edit
    d = fixture()
    text_or_edit(d)
    return json.dumps(d)


BAD = {
    "bool as number": (lambda d: d["motors"]["pregrasp"].__setitem__(0, True), "motors.pregrasp[0]"),
    "string as number": (lambda d: d["wrench"].__setitem__(2, "-0.98"), "wrench[2]"),
    "short vector": (lambda d: d["contacts"][1].__setitem__("force", [0.0, 1.0]), "contacts[1].force"),
    "missing field": (lambda d: d["object"].pop("epsilon"), "object.epsilon: missing"),
    "negative mass": (lambda d: d["object"].__setitem__("mass", -0.1), "object.mass"),
    "bool holds as string": (lambda d: d["force_closure"].__setitem__("holds", "yes"), "force_closure.holds"),
    "duplicate key": (FIXTURE.read_text().replace('"status": "ok",', '"status": "ok", "status": "ok",'),
                      "duplicate key 'status'"),
    "NaN": (FIXTURE.read_text().replace('"final": [0.35,', '"final": [NaN,'), "not valid JSON"),
    "huge integer": (FIXTURE.read_text().replace('"final": [0.35,', '"final": [1' + "0" * 400 + ","),
                     "motors.final[0]"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_parse_names_file_and_field(case: str) -> None:
    """Each defect: one InputError (exit 2) naming the file and the field."""
    edit, where = BAD[case]
    with pytest.raises(InputError) as err:
        Plan.parse("plan.json", _bad(edit))
    assert err.value.exit_code == 2
    assert err.value.message.startswith("plan.json") and where in err.value.message


@pytest.mark.parametrize("case", ["bool as number", "duplicate key", "short vector"])
def test_send_and_simulate_give_the_same_verdict(tmp_path: Path, case: str) -> None:
    """The same bad plan: exit 2 and the same one-line message from send and from simulate."""
    pytest.importorskip("mujoco")
    path = tmp_path / "bad.json"
    path.write_text(_bad(BAD[case][0]))
    sent = run_cli("send", str(path), "--port", str(tmp_path / "no-port"), "--log", str(tmp_path / "run.jsonl"))
    sim = run_cli("simulate", str(path), "--profile", str(PROFILES / "heri_ii.yaml"), "--json-only")
    assert sent.returncode == sim.returncode == 2
    assert sent.stderr.strip().splitlines() == sim.stderr.strip().splitlines()
    assert len(sent.stderr.strip().splitlines()) == 1 and BAD[case][1] in sent.stderr and str(path) in sent.stderr


def test_oversized_plan_is_refused_by_every_reader(tmp_path: Path) -> None:
    """A plan file or stdin over the bound: exit 2 naming the bound, for send, simulate and emulate."""
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (MAX_PLAN_BYTES + 1))
    bound = f"{MAX_PLAN_BYTES} bytes"
    runs = [
        run_cli("send", str(big), "--port", str(tmp_path / "p"), "--log", str(tmp_path / "a.jsonl")),
        run_cli("send", "-", "--port", str(tmp_path / "p"), "--log", str(tmp_path / "b.jsonl"),
                input=big.read_text()),
        run_cli("emulate", "--contact-plan", str(big), "--quiet"),
    ]
    try:
        import mujoco  # noqa: F401

        runs.append(run_cli("simulate", str(big), "--profile", str(PROFILES / "heri_ii.yaml"), "--json-only"))
    except ImportError:
        pass
    for r in runs:
        assert r.returncode == 2, r.stderr
        assert bound in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_send_checks_the_profile_data_the_plan_carries() -> None:
    """Depth and current limits come from the plan's hand block (the profile), HERI II's only without it."""
    from eegrasp.driver.plan_input import validate_plan

    d = fixture()
    d["motors"]["final"][3] = 0.95  # 0.55 rad beyond the thumb's contact at 0.4
    assert validate_plan("plan.json", json.dumps(d).encode(), max_vel=1.0).path.waypoints[-1][3] == 0.95
    d["hand"]["stiffness"] = [2.0] * 4
    d["hand"]["torque_limit"] = [1.0] * 4  # 0.5 rad allowed
    with pytest.raises(InputError, match=r"contacts\[3\].*0\.550 rad beyond contact.*0\.500 rad"):
        validate_plan("plan.json", json.dumps(d).encode(), max_vel=1.0)
    d["motors"]["final"][3] = 0.85
    d["hand"]["max_current_mA"] = [300] * 4
    d["current_cap_mA"] = 400
    with pytest.raises(InputError, match="max current 300 mA"):
        validate_plan("plan.json", json.dumps(d).encode(), max_vel=1.0)
    d["current_cap_mA"] = 300
    assert validate_plan("plan.json", json.dumps(d).encode(), max_vel=1.0).max_current_ma == (300,) * 4


def test_editing_the_profile_changes_what_the_plan_carries(tmp_path: Path) -> None:
    """A profile copy with a lower torque limit: the plan's hand block says so (what send then checks)."""
    text = (PROFILES / "heri_ii.yaml").read_text()
    assert "torque_limit: 3.3" in text
    prof = tmp_path / "heri_soft.yaml"
    prof.write_text(text.replace("torque_limit: 3.3", "torque_limit: 2.5").replace("max_current_ma: 636",
                                                                                   "max_current_ma: 480"))
    r = run_cli("plan", str(prof), str(OBJECTS / "object01.yaml"), "--no-timing")
    assert r.returncode == 0, r.stderr
    hand = json.loads(r.stdout)["hand"]
    assert hand["torque_limit"] == [2.5] * 4 and hand["max_current_mA"] == [480] * 4
