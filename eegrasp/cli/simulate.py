"""`eegrasp simulate` and `eegrasp model`: MuJoCo validation of a plan; the hand's MJCF."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import PackageOpt, SrdfOpt, TrustXacroOpt, fail, parse_packages
from eegrasp.errors import InputError


def _require_mujoco() -> None:
    """Exit 2 with the install hint when the optional MuJoCo dependency is missing."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        fail("MuJoCo is not installed (fix: pip install 'eegrasp-planner[sim]')", 2)


@app.command()
def simulate(
    plan: Annotated[Path, typer.Argument(help="Plan JSON file written by `eegrasp plan`.")],
    profile: Annotated[
        Path | None, typer.Option("--profile", help="Hand profile (default: the plan's hand.profile).")
    ] = None,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
    timestep: Annotated[float, typer.Option("--timestep", help="MuJoCo step size (s).")] = 0.002,
    disturbance: Annotated[
        float, typer.Option("--disturbance", help="Disturbance force as a fraction of the object's weight.")
    ] = 0.25,
    max_displacement: Annotated[
        float, typer.Option("--max-displacement", help="Held: object moves at most this far (m).")
    ] = 0.01,
    max_rotation: Annotated[
        float, typer.Option("--max-rotation", help="Held: object turns at most this much (deg).")
    ] = 10.0,
    density: Annotated[
        float, typer.Option("--density", help="kg/m³, only when the plan gives neither mass nor load.")
    ] = 500.0,
    output: Annotated[str | None, typer.Option("-o", "--output", help="Also write the report here.")] = None,
    mjcf: Annotated[
        str | None, typer.Option("--mjcf", help="Write the simulated scene (keyframe 'grasp' at release).")
    ] = None,
    json_only: Annotated[bool, typer.Option("--json-only", help="No progress or warnings on stderr.")] = (
        False
    ),
) -> None:
    """Validate a plan in MuJoCo: close the hand on the object, release it, disturb it; report if it holds."""
    _require_mujoco()
    from eegrasp.hand import load_hand
    from eegrasp.jsonio import dumps
    from eegrasp.outputs import check_outputs, write_outputs
    from eegrasp.sim.plan_input import read_plan
    from eegrasp.sim.simulate import SimulateOptions, resolve_profile, simulate_plan

    out_path, mjcf_path = check_outputs((output, "-o"), (mjcf, "--mjcf"))
    sim_plan = read_plan(plan)
    prof = resolve_profile(sim_plan, profile)
    hand = load_hand(prof, srdf=srdf, packages=parse_packages(package), collision=True,
                     trust_xacro=trust_xacro)
    opts = SimulateOptions(timestep=timestep, disturbance_fraction=disturbance,
                           max_displacement=max_displacement, max_rotation_deg=max_rotation, density=density)
    if json_only:
        report, scene = simulate_plan(sim_plan, hand, prof, opts)
    else:
        from rich.console import Console
        from rich.progress import Progress

        with Progress(console=Console(stderr=True), transient=True) as bar:
            task = bar.add_task(f"simulating {plan.name}", total=1.0)
            report, scene = simulate_plan(sim_plan, hand, prof, opts,
                                      progress=lambda f: bar.update(task, completed=f))
        for w in report["warnings"]:
            sys.stderr.write(f"eegrasp: warning: {w}\n")
        verdict = "held" if report["held"] else "NOT held"
        sys.stderr.write(f"eegrasp: {verdict} (under gravity: {report['held_under_gravity']}); "
                         f"{report['simulation']['simulated_s']:.2f} s simulated in "
                         f"{report['simulation']['wall_time_s']:.2f} s\n")
    text = dumps(report) + "\n"
    write_outputs([(p, data) for p, data in ((mjcf_path, scene), (out_path, text)) if p is not None])
    sys.stdout.write(text)


@app.command()
def model(
    profile: Annotated[Path, typer.Argument(help="Hand: YAML profile, URDF (+SRDF) or xacro file.")],
    mjcf: Annotated[str, typer.Option("--mjcf", help="Write the MuJoCo model (MJCF XML) here.")],
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Write the hand's generated MuJoCo model (open it in MuJoCo's viewer); print a JSON summary."""
    _require_mujoco()
    from eegrasp.hand import load_hand
    from eegrasp.jsonio import dumps
    from eegrasp.outputs import check_output, write_output
    from eegrasp.sim.mjcf import build_mjcf, compile_model
    from eegrasp.sim.simulate import model_summary

    mjcf_path = check_output(mjcf, "--mjcf")
    hand = load_hand(profile, srdf=srdf, packages=parse_packages(package), collision=True,
                     trust_xacro=trust_xacro)
    built = build_mjcf(hand)
    try:
        compiled = compile_model(built.xml)
    except ValueError as exc:
        raise InputError.at(profile, "MuJoCo model", " ".join(str(exc).split()),
                            "check the hand's collision geometry and inertias") from None
    write_output(mjcf_path, built.xml)
    for w in (*hand.warnings, *built.warnings):
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    sys.stdout.write(dumps(model_summary(built, compiled, Path(mjcf))) + "\n")
