"""`eegrasp init`: an editable YAML profile for a hand file, every estimate commented with its source.

The profile references the hand file (URDF, xacro or MJCF) and writes down what eegrasp inferred
or estimated — fingers, tips, opposing finger, stiffness, torque limits, friction — so the user
can correct it instead of trusting it. Loading the written profile gives the same hand.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from eegrasp.hand.estimate import Estimates, estimate
from eegrasp.hand.loader import Loaded
from eegrasp.hand.model import Hand


def _s(text: str) -> str:
    """A YAML double-quoted scalar (JSON strings are valid YAML)."""
    return json.dumps(text, ensure_ascii=False)


def _n(x: float) -> str:
    return f"{float(x):.6g}"


def _rel(target: Path, out_dir: Path) -> str:
    """`target` relative to the profile's folder; absolute when they share only the filesystem root."""
    t, o = Path(target).resolve(), Path(out_dir).resolve()
    if os.path.commonpath([t, o]) == t.anchor:
        return t.as_posix()
    return Path(os.path.relpath(t, o)).as_posix()


def _kinematics(kind: str, source: Path, out_dir: Path, packages: dict[str, Path], srdf: Path | None) -> list[str]:
    lines = ["kinematics:", f"  {kind}: {_s(_rel(source, out_dir))}"]
    if srdf is not None:
        lines.append(f"  srdf: {_s(_rel(srdf, out_dir))}")
    if packages:
        lines.append("  packages: {" + ", ".join(f"{_s(k)}: {_s(_rel(v, out_dir))}" for k, v in packages.items())
                     + "}")
    if kind != "mjcf":
        lines += ["  # couplings the file lacks (e.g. one motor driving two joints), as joint -> mimic:",
                  "  # couplings: {JOINT: {joint: SOURCE_JOINT, multiplier: 1.0, offset: 0.0}}"]
    return lines


def _transmission(hand: Hand) -> list[str]:
    lines = ["# transmission: each actuator below is one motor; the couplings the file declares are"]
    mimics = [j for j in hand.joints if j.mimic is not None]
    for j in mimics:
        m = j.mimic
        assert m is not None
        rel = m.expression.text if m.expression is not None else f"{_n(m.multiplier)}*x + {_n(m.offset)}"
        lines.append(f"#   {j.name} = {rel}   (x = {m.joint})")
    if not mimics:
        lines.append("#   none (every moving joint is driven on its own)")
    return lines


def _fingers(hand: Hand, loaded: Loaded, est: Estimates, from_file: dict[str, bool]) -> list[str]:
    how = ("inferred from the kinematic tree (docs/profiles.md): check them" if loaded.inferred is not None
           else "from the SRDF")
    lines = [f"fingers:   # {how}"]
    for f in hand.fingers:
        off = ", ".join(_n(v) for v in f.contact_offset)
        fr = ""
        if from_file.get(f.name):
            fr = f", friction: {_n(est.friction[f.name])}"
        lines.append(f"  - {{name: {_s(f.name)}, tip: {_s(f.tip)}, contact: {{link: {_s(f.contact_link)}, "
                     f"offset: [{off}]}}{fr}}}" + (f"   # friction: {est.friction_source[f.name]}" if fr else ""))
    return lines


def _opposing(hand: Hand) -> list[str]:
    why = next((n for n in hand.notes if n.startswith("opposing finger")), None)
    opp = hand.opposing_finger or (hand.fingers[0].name if hand.fingers else "")
    note = f"   # inferred: {why.split(': ', 1)[1]}" if why else ""
    if hand.opposing_finger is None:
        note = "   # estimate: the first finger; name the finger the others close against"
    return [f"opposing_finger: {_s(opp)}{note}"]


def _actuators(hand: Hand, est: Estimates) -> list[str]:
    lines = ["actuators:   # motor order; stiffness in N·m/rad (N/m prismatic), torque_limit in N·m (N)"]
    for i, name in enumerate(hand.actuators):
        parts = [f"name: {_s(name)}", f"stiffness: {_n(est.stiffness[i])}"]
        if est.torque_limit is not None:
            parts.append(f"torque_limit: {_n(est.torque_limit[i])}")
        src = est.stiffness_source[i]
        kind = "from the file" if src.startswith("the MJCF position actuator") else "estimate"
        lines.append("  - {" + ", ".join(parts) + f"}}   # stiffness {kind}: {src}")
    lines.append(f"# torque limit {est.torque_source}")
    return lines


def profile_text(loaded: Loaded, source: Path, kind: str, out_dir: Path, packages: dict[str, Path],
                 srdf: Path | None = None) -> str:
    """The profile for `loaded` (read from `source`, a `kind` urdf|xacro|mjcf file) as YAML text."""
    hand = loaded.hand
    est = loaded.estimates or estimate(hand)
    from_file = {k: v != "default for rubber or plastic pads" for k, v in est.friction_source.items()}
    default_mu = next((est.friction[k] for k, v in from_file.items() if not v), None)
    lines = [f"# eegrasp profile for {hand.name}, written by `eegrasp init` from {source.name}.",
             "# Values marked 'estimate' are not in that file: check them against the hand's datasheet.",
             "schema: eegrasp/profile@1", f"name: {_s(hand.name)}",
             *_kinematics(kind, source, out_dir, packages, srdf), *_transmission(hand),
             *_fingers(hand, loaded, est, from_file), *_opposing(hand), *_actuators(hand, est)]
    if default_mu is not None:
        lines += ["defaults:", f"  friction: {_n(default_mu)}   # estimate: Coulomb μ, default for rubber or "
                  "plastic pads (the file states none)"]
    return "\n".join(lines) + "\n"
