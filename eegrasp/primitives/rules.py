"""The kinematic rules (design primitives.md §1–2): moved(J), exclusivity, Trig, TipFlex, FingFlex, SJMT.

Everything here is computed from the `Hand` tree: which tips an actuated joint moves (its subtree
plus the subtrees of the mimics it drives), which joints are exclusive to a tip, and the
single-state primitives those define.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.primitives.model import Primitive, State, make_primitive

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand


@dataclass(frozen=True)
class TipMap:
    """Joint→tips facts of a hand: `moved[a]` (tips moved by actuator a), per-tip joint sets."""

    actuators: tuple[str, ...]
    tips: tuple[str, ...]  # finger tip links, finger order
    fingers: tuple[str, ...]  # finger names, same order
    moved: dict[str, frozenset[str]]  # actuator → tip links it moves
    continuous: frozenset[str]  # continuous actuators

    def tip_of(self, finger: str) -> str:
        """Tip link of a finger."""
        return self.tips[self.fingers.index(finger)]

    def finger_of(self, tip: str) -> str:
        """Finger name of a tip link."""
        return self.fingers[self.tips.index(tip)]

    def joints_of(self, finger: str) -> tuple[str, ...]:
        """Actuators that move this finger's tip (actuator order)."""
        tip = self.tip_of(finger)
        return tuple(a for a in self.actuators if tip in self.moved[a])

    def exclusive(self, finger: str) -> tuple[str, ...]:
        """Actuated, non-continuous joints whose moved set is exactly this finger's tip."""
        tip = self.tip_of(finger)
        return tuple(a for a in self.actuators if self.moved[a] == {tip} and a not in self.continuous)


def tip_map(hand: Hand) -> TipMap:
    """Compute moved(J) for every actuator: tips under J's child and under its mimic cousins' children."""
    h = hand
    tips = tuple(f.tip for f in h.fingers)
    tipset = set(tips)
    subtree_tips: dict[str, frozenset[str]] = {}

    def under(link: str) -> frozenset[str]:
        if link not in subtree_tips:
            subtree_tips[link] = frozenset(t for t in h.subtree_links(link) if t in tipset)
        return subtree_tips[link]

    moved: dict[str, set[str]] = {a: set() for a in h.actuators}
    for j in h.joints:
        if j.type == "fixed" or j.passive:
            continue
        root = h.mimic_root(j.name)
        if root is None or root not in moved:
            continue
        moved[root] |= under(j.child)
    cont = frozenset(a for a in h.actuators if h.joint(a).continuous)
    return TipMap(
        actuators=tuple(h.actuators),
        tips=tips,
        fingers=tuple(f.name for f in h.fingers),
        moved={a: frozenset(s) for a, s in moved.items()},
        continuous=cont,
    )


def bounds(hand: Hand) -> tuple[np.ndarray, np.ndarray]:
    """(bigger, smaller) per actuator: bigger = the bound of larger magnitude, a tie gives lower."""
    lo = np.asarray(hand.actuator_lower, dtype=float)
    hi = np.asarray(hand.actuator_upper, dtype=float)
    upper_bigger = np.abs(hi) > np.abs(lo)
    return np.where(upper_bigger, hi, lo), np.where(upper_bigger, lo, hi)


def _state(rest: np.ndarray, idx: dict[str, int], values: dict[str, float], label: str | None = None) -> State:
    """Rest pose with `values` set."""
    q = rest.copy()
    for name, v in values.items():
        q[idx[name]] = v
    return State(q, label=label)


def kinematic_primitives(hand: Hand, tm: TipMap | None = None) -> tuple[list[Primitive], list[str]]:
    """Trig, TipFlex, FingFlex and every SingleJointMultipleTips_N of a hand, plus warnings."""
    h = hand
    tm = tm or tip_map(h)
    rest = np.asarray(h.actuator_rest, dtype=float)
    idx = {a: i for i, a in enumerate(tm.actuators)}
    big, small = bounds(h)
    out: list[Primitive] = []
    warnings: list[str] = []
    for finger in tm.fingers:
        excl = tm.exclusive(finger)
        if not excl:
            continue
        out.append(make_primitive("trig", (finger,), [finger], excl,
                                  [_state(rest, idx, {a: big[idx[a]] for a in excl})]))
        if len(excl) < 2:
            continue
        tip = tm.tip_of(finger)
        # TipFlex: the first qualifying joint walking from the tip to the root
        tipflex = None
        for ji in reversed(h.path_joints(tip)):
            name = h.joints[ji].name
            if name in excl:
                tipflex = name
                break
        if tipflex is not None:
            out.append(make_primitive("tipFlex", (finger,), [finger], (tipflex,),
                                      [_state(rest, idx, {tipflex: big[idx[tipflex]]})]))
        # FingFlex: walk up while the current link does not branch; keep the last qualifying joint
        fingflex = None
        link = tip
        while len(h.child_joints(link)) < 2:
            pj = h.parent_joint_of(link)
            if pj is None:
                break
            if pj.name in excl:
                fingflex = pj.name
            link = pj.parent
        if fingflex is None:
            continue
        if fingflex == tipflex:
            warnings.append(f"finger {finger}: the FingFlex joint is the TipFlex joint {fingflex}; "
                            "FingFlex skipped")
            continue
        out.append(make_primitive("fingFlex", (finger,), [finger], (fingflex,),
                                  [_state(rest, idx, {fingflex: big[idx[fingflex]]})]))
    n_f = len(tm.fingers)
    for a in tm.actuators:
        n = len(tm.moved[a])
        if 2 <= n <= n_f:
            fingers = [tm.finger_of(t) for t in tm.moved[a]]
            out.append(make_primitive(
                f"singleJointMultipleTips_{n}", a, fingers, (a,),
                [_state(rest, idx, {a: big[idx[a]]}, "JointPosFurther"),
                 _state(rest, idx, {a: small[idx[a]]}, "JointPosNearer")],
            ))
    return out, warnings
