"""The `eegrasp` command line: argument parsing, exit codes, stdout/stderr discipline.

Thin by design: every command parses its options, calls into the library and prints. Heavy
modules (numpy, scipy, cvxpy, yourdfpy, mujoco) are imported inside the commands so that
`eegrasp --help` stays fast. stdout carries data (JSON/YAML) only; people read stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from eegrasp.errors import EXIT_CODES, EegraspError, InputError

app = typer.Typer(
    name="eegrasp",
    help="Generic grasp planner built on primitive grasping actions: check a hand, extract its "
    "primitives, plan a grasp, send it to the hand.\n\nExit codes: "
    + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items()),
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        from eegrasp import __version__

        sys.stdout.write(f"eegrasp {__version__}\n")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Generic grasp planner built on primitive grasping actions."""


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one error line on stderr and exit with `code`."""
    sys.stderr.write(f"eegrasp: error: {message}\n")
    raise typer.Exit(code)


def parse_packages(values: list[str] | None) -> dict[str, Path]:
    """Turn repeated `--package NAME=DIR` options into a package map."""
    out: dict[str, Path] = {}
    for v in values or []:
        name, sep, path = v.partition("=")
        if not sep or not name or not path:
            raise InputError.at("--package", v, "expected NAME=DIR", "write e.g. --package end_effector=../rosee")
        out[name] = Path(path)
    return out


PackageOpt = Annotated[
    list[str] | None,
    typer.Option("--package", help="Resolve package://NAME/... to DIR (repeatable): NAME=DIR."),
]
SrdfOpt = Annotated[Path | None, typer.Option("--srdf", help="SRDF file (default: beside the URDF, same stem).")]
NoCollisionOpt = Annotated[
    bool, typer.Option("--no-collision", help="Skip collision geometry (meshes are not loaded).")
]


# --------------------------------------------------------------------------------------- check
@app.command()
def check(
    profile: Annotated[Path, typer.Argument(help="Hand: YAML profile, URDF (+SRDF) or xacro file.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON document.")] = False,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    no_collision: NoCollisionOpt = False,
) -> None:
    """Validate a hand and print a summary: fingers and tips, actuators, couplings, hand data."""
    from eegrasp.hand import load_hand
    from eegrasp.hand.summary import hand_summary, render_summary
    from eegrasp.jsonio import dumps

    hand = load_hand(profile, srdf=srdf, packages=parse_packages(package), collision=not no_collision)
    for w in hand.warnings:
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    summary = hand_summary(hand)
    if json_out:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        sys.stdout.write(render_summary(summary))


# ------------------------------------------------------------------------------ simulate / model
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
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Also write the report here.")] = None,
    mjcf: Annotated[
        Path | None, typer.Option("--mjcf", help="Write the simulated scene (keyframe 'grasp' at release).")
    ] = None,
    json_only: Annotated[bool, typer.Option("--json-only", help="No progress or warnings on stderr.")] = (
        False
    ),
) -> None:
    """Validate a plan in MuJoCo: close the hand on the object, release it, disturb it; report if it holds."""
    _require_mujoco()
    from eegrasp.hand import load_hand
    from eegrasp.jsonio import dumps, write_atomic
    from eegrasp.sim.plan_input import read_plan
    from eegrasp.sim.simulate import SimulateOptions, resolve_profile, simulate_plan

    sim_plan = read_plan(plan)
    prof = resolve_profile(sim_plan, profile)
    hand = load_hand(prof, srdf=srdf, packages=parse_packages(package), collision=True)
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
    if mjcf is not None:
        write_atomic(mjcf, scene)
    if output is not None:
        write_atomic(output, text)
    sys.stdout.write(text)


@app.command()
def model(
    profile: Annotated[Path, typer.Argument(help="Hand: YAML profile, URDF (+SRDF) or xacro file.")],
    mjcf: Annotated[Path, typer.Option("--mjcf", help="Write the MuJoCo model (MJCF XML) here.")],
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
) -> None:
    """Write the hand's generated MuJoCo model (open it in MuJoCo's viewer); print a JSON summary."""
    _require_mujoco()
    from eegrasp.hand import load_hand
    from eegrasp.jsonio import dumps, write_atomic
    from eegrasp.sim.mjcf import build_mjcf, compile_model
    from eegrasp.sim.simulate import model_summary

    hand = load_hand(profile, srdf=srdf, packages=parse_packages(package), collision=True)
    built = build_mjcf(hand)
    try:
        compiled = compile_model(built.xml)
    except ValueError as exc:
        raise EegraspError(f"{profile}: {exc}") from None
    write_atomic(mjcf, built.xml)
    for w in (*hand.warnings, *built.warnings):
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    sys.stdout.write(dumps(model_summary(built, compiled, mjcf)) + "\n")


# ------------------------------------------------------------------------------------- extract
@app.command()
def extract(
    profile: Annotated[Path, typer.Argument(help="Hand: YAML profile, URDF (+SRDF) or xacro file.")],
    fmt: Annotated[str, typer.Option("--format", help="json (default, stdout or -o FILE) or rosee (-o DIR).")] = "json",
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Output FILE (json) or DIR (rosee).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed (recorded in the output).")] = 0,
    samples_tight: Annotated[int, typer.Option("--samples-tight", help="PinchTight samples.")] = 5000,
    samples_loose: Annotated[int, typer.Option("--samples-loose", help="PinchLoose widened samples.")] = 5000,
    samples_loose_distance: Annotated[
        int, typer.Option("--samples-loose-distance", help="PinchLoose distance samples.")] = 5000,
    samples_multi: Annotated[int, typer.Option("--samples-multi", help="MultiplePinchTight samples.")] = 3000,
    grid_points: Annotated[int, typer.Option("--grid-points", help="Grid points per axis.")] = 31,
    grid_max_dof: Annotated[int, typer.Option("--grid-max-dof", help="Grid only pairs with ≤ N joints.")] = 3,
    non_strict: Annotated[bool, typer.Option("--non-strict", help="ROSEE's relaxed MultiPinch test.")] = False,
    loose_distance: Annotated[
        str, typer.Option("--loose-distance", help="origin (tip frames, ROSEE) or surface.")] = "origin",
    whole_finger: Annotated[
        bool, typer.Option("--whole-finger", help="Reject pinches where other finger links collide.")] = False,
    no_collision: NoCollisionOpt = False,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
) -> None:
    """Find the hand's primitive grasping actions (ROSEE rules + seeded collision sampling)."""
    from eegrasp.primitives.cli_support import run_extract

    if fmt not in ("json", "rosee"):
        raise InputError.at("--format", None, f"unknown format {fmt!r}", "use json or rosee")
    if fmt == "rosee" and output is None:
        raise InputError.at("--format rosee", None, "needs an output directory", "add -o DIR")
    run_extract(
        profile, fmt=fmt, output=output, srdf=srdf, packages=parse_packages(package),
        collision=not no_collision, quiet=quiet,
        settings=dict(seed=seed, samples_tight=samples_tight, samples_loose=samples_loose,
                      samples_loose_distance=samples_loose_distance, samples_multi=samples_multi,
                      grid_points=grid_points, grid_max_dof=grid_max_dof, strict=not non_strict,
                      loose_distance=loose_distance, whole_finger=whole_finger,
                      collision=not no_collision),
    )


# ---------------------------------------------------------------------------------------- main
def main() -> None:
    """Entry point: run the app, turning library errors into one stderr line and an exit code."""
    try:
        app()
    except EegraspError as exc:
        sys.stderr.write(f"eegrasp: error: {exc.message}\n")
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        sys.stderr.write("eegrasp: interrupted\n")
        sys.exit(130)
    except Exception as exc:  # a bug: one clear line, the traceback only on request
        import os

        if os.environ.get("EEGRASP_DEBUG"):
            raise
        sys.stderr.write(f"eegrasp: internal error: {type(exc).__name__}: {exc} "
                         "(a bug; rerun with EEGRASP_DEBUG=1 for the traceback and report it)\n")
        sys.exit(1)
