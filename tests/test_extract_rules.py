"""The §1–§2 rules on a small synthetic tree, with hand-derived answers.

Hand `rules_tree` (root `palm`), three fingers with sphere tips:
- `a`: palm -ja [0, 1]-> a1 -jb [-1.2, 0.5]-> a2 -jc [0, 0.8]-> a_tip. All three exclusive →
  Trig {ja: 1, jb: -1.2, jc: 0.8}, TipFlex jc, FingFlex ja.
- `b`: palm -kb [-0.6, 0.6]-> hub; hub branches (fixed hub_dummy and v_b), so the FingFlex walk stops
  there: hub -v_b (mimic of v)-> b_mid -kc [0, 1.5]-> b_tip. Exclusive kb, kc → Trig {kb: −0.6 (tie →
  lower), kc: 1.5}; TipFlex kc; FingFlex is kc as well → skipped with a warning.
- `c`: palm -sp (continuous)-> c_base -m [0, 0.9]-> c1 -v_c (mimic of v)-> c2 -both [−0.3, 0.3]-> c_tip.
  Exclusive m, both (sp is continuous) → Trig {m: 0.9, both: −0.3}; TipFlex both; FingFlex m.
- `v` [−0.3, 0.3] moves a geometry-less link only, and reaches b_tip and c_tip through its mimic
  cousins (as HERI's motors do) → SJMT_2[v]: Further −0.3, Nearer +0.3 (symmetric limits).
"""

from __future__ import annotations

from pathlib import Path

import pytest

PROFILE = """
schema: eegrasp/profile@1
name: rules_tree
kinematics:
  root: palm
  links:
    - name: palm
    - name: a1
    - name: a2
    - name: a_tip
      collision: [{sphere: {radius: 0.01}}]
    - name: hub
    - name: hub_dummy
    - name: b_mid
    - name: b_tip
      collision: [{sphere: {radius: 0.01}}]
    - name: c_base
    - name: c1
    - name: c2
    - name: c_tip
      collision: [{sphere: {radius: 0.01}}]
    - name: v_link
  joints:
    - {name: ja, type: revolute, parent: palm, child: a1, origin: {xyz: [0.1, 0, 0]}, axis: [1, 0, 0],
       limits: {lower: 0.0, upper: 1.0}}
    - {name: jb, type: revolute, parent: a1, child: a2, origin: {xyz: [0, 0, 0.03]}, axis: [1, 0, 0],
       limits: {lower: -1.2, upper: 0.5}}
    - {name: jc, type: revolute, parent: a2, child: a_tip, origin: {xyz: [0, 0, 0.03]}, axis: [1, 0, 0],
       limits: {lower: 0.0, upper: 0.8}}
    - {name: kb, type: revolute, parent: palm, child: hub, origin: {xyz: [-0.1, 0, 0]}, axis: [1, 0, 0],
       limits: {lower: -0.6, upper: 0.6}}
    - {name: hub_fix, type: fixed, parent: hub, child: hub_dummy}
    - {name: v, type: revolute, parent: palm, child: v_link, axis: [0, 0, 1], limits: {lower: -0.3, upper: 0.3}}
    - {name: v_b, type: revolute, parent: hub, child: b_mid, axis: [0, 1, 0], limits: {lower: -1, upper: 1},
       mimic: {joint: v}}
    - {name: kc, type: revolute, parent: b_mid, child: b_tip, origin: {xyz: [0, 0, 0.03]}, axis: [1, 0, 0],
       limits: {lower: 0.0, upper: 1.5}}
    - {name: sp, type: continuous, parent: palm, child: c_base, origin: {xyz: [0, 0.1, 0]}, axis: [0, 0, 1]}
    - {name: m, type: revolute, parent: c_base, child: c1, axis: [1, 0, 0], limits: {lower: 0.0, upper: 0.9}}
    - {name: v_c, type: revolute, parent: c1, child: c2, axis: [0, 1, 0], limits: {lower: -1, upper: 1},
       mimic: {joint: v, multiplier: 0.5}}
    - {name: both, type: revolute, parent: c2, child: c_tip, origin: {xyz: [0, 0, 0.03]}, axis: [0, 1, 0],
       limits: {lower: -0.3, upper: 0.3}}
fingers:
  - {name: a, tip: a_tip}
  - {name: b, tip: b_tip}
  - {name: c, tip: c_tip}
"""


@pytest.fixture(scope="module")
def hand(tmp_path_factory: pytest.TempPathFactory):
    from eegrasp.hand import load_hand

    p: Path = tmp_path_factory.mktemp("rules") / "rules_tree.yaml"
    p.write_text(PROFILE)
    return load_hand(p)


def test_moved_and_exclusive(hand) -> None:
    """moved(J) follows subtrees and mimic cousins; continuous joints are never exclusive."""
    from eegrasp.primitives.rules import tip_map

    tm = tip_map(hand)
    assert tm.moved["ja"] == {"a_tip"} and tm.moved["kb"] == {"b_tip"}
    assert tm.moved["v"] == {"b_tip", "c_tip"}  # only through its mimic cousins v_b and v_c
    assert tm.moved["sp"] == {"c_tip"} and tm.moved["both"] == {"c_tip"}
    assert tm.exclusive("a") == ("ja", "jb", "jc")
    assert tm.exclusive("b") == ("kb", "kc")
    assert tm.exclusive("c") == ("m", "both")  # sp is continuous


def test_kinematic_primitives(hand) -> None:
    """Trig/TipFlex/FingFlex values from the bound rule; FingFlex = TipFlex on b is skipped with a warning."""
    from eegrasp.primitives.rules import kinematic_primitives

    prims, warnings = kinematic_primitives(hand)
    got = {p.id: {a: float(v) for a, v in zip(hand.actuators, p.vector, strict=True) if v != 0} for p in prims}
    assert got["trig[a]"] == {"ja": 1.0, "jb": -1.2, "jc": 0.8}
    assert got["tipFlex[a]"] == {"jc": 0.8} and got["fingFlex[a]"] == {"ja": 1.0}
    assert got["trig[b]"] == {"kb": -0.6, "kc": 1.5}  # symmetric limits: bigger = lower
    assert got["tipFlex[b]"] == {"kc": 1.5} and "fingFlex[b]" not in got
    assert any("finger b" in w and "kc" in w for w in warnings)
    assert got["trig[c]"] == {"m": 0.9, "both": -0.3}
    assert got["tipFlex[c]"] == {"both": -0.3}
    # FingFlex walk from c_tip: c2, c1, c_base have one child each (v_c is a mimic), palm branches → m
    assert got["fingFlex[c]"] == {"m": 0.9}
    (sj,) = [p for p in prims if p.type.startswith("singleJointMultipleTips")]
    assert sj.id == "singleJointMultipleTips_2[v]" and sj.fingers == ("b", "c")
    i = hand.actuator_index["v"]
    assert [float(s.positions[i]) for s in sj.states] == [-0.3, 0.3]
    assert [s.label for s in sj.states] == ["JointPosFurther", "JointPosNearer"]
