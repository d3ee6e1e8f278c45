"""`eegrasp plan`: plan a grasp and print an eegrasp/plan@1 document."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import PackageOpt, SrdfOpt, TrustXacroOpt, hand_columns, parse_packages
from eegrasp.cli.show import check_format, draw_plan
from eegrasp.errors import InputError

if TYPE_CHECKING:
    import numpy as np

    from eegrasp.hand.model import Hand
    from eegrasp.objects.io import Pose
    from eegrasp.plan import Plan
    from eegrasp.planner.pipeline import ContactMethod, ContactModel, ContactPoint, PlanSettings

ContactPointOpt = Annotated[str, typer.Option(
    help="pad: first touch of the fingers' collision geometry | frame: the paper's planning point.")]
ClearanceOpt = Annotated[float, typer.Option(
    help="Pad model: no link may lie deeper than this inside the object at the pre-grasp, in mm.")]
FrictionSafetyOpt = Annotated[float, typer.Option(
    help="Forces use friction μ / this (≥ 1): a grip with a friction margin; 1 = the paper's minimal grip.")]
PlanFrictionSafetyOpt = Annotated[float | None, typer.Option(
    "--friction-safety",
    help="Forces use friction μ / this (≥ 1): a friction margin; default 1.25 with pads, 1 (the paper) with frame.")]


def _choices(method: str, model: str, point: str) -> dict[str, Any]:
    """The string-choice settings as PlanSettings keywords (PlanSettings checks their values)."""
    return {"contact_method": cast("ContactMethod", method), "contact_model": cast("ContactModel", model),
            "contact_point": cast("ContactPoint", point)}


def parse_wrench(text: str) -> list[float]:
    """Parse `--wrench "fx,fy,fz,mx,my,mz"` (N, N·m, palm frame) into six finite floats."""
    from eegrasp import validate

    fix = 'write --wrench "fx,fy,fz,mx,my,mz" in N and N·m, e.g. "0,0,-0.98,0,0,0"'
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 6:
        raise InputError.at("--wrench", repr(text), f"expected 6 numbers, got {len(parts)}", fix)
    from eegrasp.objects.io import MAX_WRENCH, bounded_components

    w = validate.vector("--wrench", repr(text), parts, 6, text=True, fix=fix)
    return bounded_components("--wrench", repr(text), w, MAX_WRENCH, "N, N·m").tolist()  # as an object file's


def parse_caps(text: str) -> list[float]:
    """`--current-cap "MA"` or `"MA,MA,…"` as numbers (the plan's rules check them against the hand)."""
    from eegrasp import validate

    parts = [p.strip() for p in text.split(",")]
    return [validate.number("--current-cap", repr(text), p, text=True, fix='write e.g. --current-cap 400')
            for p in parts]


@app.command()
def plan(
    profile: Annotated[
        Path, typer.Argument(metavar="PROFILE", help="Hand: YAML profile (with stiffness, friction, opposing finger).")
    ],
    obj: Annotated[Path, typer.Argument(metavar="OBJECT", help="Object YAML (superquadric + pose in the palm frame).")],
    samples: Annotated[int, typer.Option(help="Samples per fingertip workspace.")] = 120,
    gap: Annotated[float, typer.Option(help="Surface band (virtual inner superquadric), in mm.")] = 3.0,
    cone_edges: Annotated[int, typer.Option(help="Edges of the friction pyramid.")] = 8,
    seed: Annotated[int, typer.Option(help="Seed of every random choice.")] = 0,
    primitives: Annotated[
        Path | None, typer.Option(help="Primitives: eegrasp JSON or a ROSEE folder (default: extract now).")
    ] = None,
    contact_method: Annotated[str, typer.Option(help="Contact selection: exact | milp.")] = "exact",
    contact_model: Annotated[str, typer.Option(help="Contact model: point | soft.")] = "point",
    torsion_friction: Annotated[
        float | None, typer.Option(help="Soft-finger torsional friction γ in m (default: the profile's).")
    ] = None,
    wrench: Annotated[
        str | None, typer.Option(help='External load "fx,fy,fz,mx,my,mz" (N, N·m; default: the weight).')
    ] = None,
    pose: Annotated[
        str | None, typer.Option(help='Object pose "px,py,pz,phi,theta,psi[,convention]" (m, deg).')
    ] = None,
    require_force_closure: Annotated[
        bool, typer.Option(help="Answer no_grasp when the contacts are not in force closure.")
    ] = False,
    contact_point: ContactPointOpt = "pad",
    clearance: ClearanceOpt = 0.5,
    friction_safety: PlanFrictionSafetyOpt = None,
    trajectory_speed: Annotated[float | None, typer.Option(
        help="Also write `trajectory`: the min-jerk pre-grasp → final motion, peak rad/s (send streams it).")] = None,
    current_cap: Annotated[str | None, typer.Option(
        help='Also write `current_cap_mA`: "MA" for every motor or "MA,MA,…" (0 = the device max).')] = None,
    timing: Annotated[bool, typer.Option(help="Record timing_ms (--no-timing: zeros, byte-identical output).")] = True,
    output: Annotated[str | None, typer.Option("--output", "-o", help="Write the plan here (atomically; - is stdout).")
                      ] = None,
    show: Annotated[Path | None, typer.Option("--show", help="Also draw the plan: OUT.html or OUT.png (eegrasp show).")
                    ] = None,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Plan a grasp (pre-grasp + grasp phases) and print one eegrasp/plan@1 JSON document."""
    import numpy as np

    from eegrasp.objects.io import parse_pose
    from eegrasp.outputs import check_outputs, write_output
    from eegrasp.plan import check_trajectory_speed, with_send_inputs
    from eegrasp.planner.pipeline import PlanSettings

    settings = PlanSettings(samples=samples, gap=gap * 1e-3, cone_edges=cone_edges, seed=seed, **_choices(
        contact_method, contact_model, contact_point), torsion_friction=torsion_friction,
        require_force_closure=require_force_closure, clearance=clearance * 1e-3, friction_safety=friction_safety)
    if output == "-":  # as send and simulate read `-`: standard output
        output = None
    out_path = check_outputs((output, "-o"), (show, "--show"))[0]  # one file given twice is refused
    caps = parse_caps(current_cap) if current_cap is not None else None
    if trajectory_speed is not None:
        check_trajectory_speed(trajectory_speed)
    if show is not None:
        check_format(show)
    explicit = np.array(parse_wrench(wrench)) if wrench is not None else None
    new_pose = parse_pose(pose) if pose is not None else None
    value, hand = _plan_files(profile, obj, settings, _Inputs(explicit, new_pose, parse_packages(package), srdf,
                                                              trust_xacro, primitives, timing))
    if trajectory_speed is not None or caps is not None:
        value = with_send_inputs(value, trajectory_speed, caps)
    if trajectory_speed is not None and value.status != "ok":
        sys.stderr.write("eegrasp: warning: --trajectory-speed: no trajectory written (the plan is no_grasp)\n")
    text = value.to_json()
    if out_path is not None:
        write_output(out_path, text)
    else:
        sys.stdout.write(text)
    if show is not None:
        draw_plan(text, hand, profile, show)
    if value.status != "ok":
        sys.stderr.write(f"eegrasp: no_grasp: {value.reason}\n")


@dataclass(frozen=True)
class _Inputs:
    """The parsed options `_plan_files` needs beyond the files and the settings."""

    wrench: np.ndarray | None
    pose: Pose | None
    packages: dict[str, Path]
    srdf: Path | None
    trust_xacro: bool
    primitives: Path | None
    timing: bool


def _plan_files(profile: Path, obj: Path, settings: PlanSettings, o: _Inputs) -> tuple[Plan, Hand]:
    """Load the hand and the object, plan, and build the plan value (warnings on stderr)."""
    import hashlib

    from eegrasp.hand import load_hand
    from eegrasp.objects.io import load_object
    from eegrasp.plan import Plan
    from eegrasp.planner.friction import with_object_friction
    from eegrasp.planner.pipeline import Planner, check_hand

    hand = load_hand(profile, srdf=o.srdf, packages=o.packages, trust_xacro=o.trust_xacro)
    check_hand(hand, settings, profile)
    spec = load_object(obj, o.pose)
    hand = with_object_friction(hand, spec.friction)
    load = o.wrench if o.wrench is not None else spec.external_wrench()
    cols = hand_columns(hand, o.primitives)
    for w in (*hand.warnings, *spec.warnings):
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    result = Planner(settings).plan(hand, spec.superquadric, load, cols)
    digest = hashlib.sha256(profile.read_bytes()).hexdigest()
    return Plan.from_result(result, hand, str(profile), digest, spec, settings, timing=o.timing), hand
