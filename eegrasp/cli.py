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
# ---------------------------------------------------------------------------------------- plan
def parse_wrench(text: str) -> list[float]:
    """Parse `--wrench "fx,fy,fz,mx,my,mz"` (N, N·m, palm frame) into six finite floats."""
    import math

    fix = 'write --wrench "fx,fy,fz,mx,my,mz" in N and N·m, e.g. "0,0,-0.98,0,0,0"'
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 6:
        raise InputError.at("--wrench", repr(text), f"expected 6 numbers, got {len(parts)}", fix)
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise InputError.at("--wrench", repr(text), "not a list of numbers", fix) from None
    if not all(math.isfinite(v) for v in vals):
        raise InputError.at("--wrench", repr(text), "NaN or infinite value", fix)
    return vals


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
    timing: Annotated[bool, typer.Option(help="Record timing_ms (--no-timing: zeros, byte-identical output).")] = True,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the plan here (atomically).")] = None,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
) -> None:
    """Plan a grasp (pre-grasp + grasp phases) and print one eegrasp/plan@1 JSON document."""
    import hashlib

    import numpy as np

    from eegrasp.hand import load_hand
    from eegrasp.jsonio import write_atomic
    from eegrasp.objects.io import load_object, parse_pose
    from eegrasp.plan import dumps_plan, plan_document
    from eegrasp.planner.pipeline import Planner, PlanSettings, check_hand, check_settings, primitive_columns

    settings = PlanSettings(samples=samples, gap=gap * 1e-3, cone_edges=cone_edges, seed=seed,
                            contact_method=contact_method, contact_model=contact_model,
                            torsion_friction=torsion_friction, require_force_closure=require_force_closure)
    check_settings(settings)
    if output is not None and not output.parent.is_dir():
        raise InputError.at(output, None, "its folder does not exist", "create it or pick another -o path")
    explicit = np.array(parse_wrench(wrench)) if wrench is not None else None
    new_pose = parse_pose(pose) if pose is not None else None
    packages = parse_packages(package)
    hand = load_hand(profile, srdf=srdf, packages=packages)
    check_hand(hand, settings, profile)
    spec = load_object(obj, new_pose)
    load = explicit if explicit is not None else spec.external_wrench()
    if primitives is not None:
        from eegrasp.primitives import load_primitives

        pset = load_primitives(primitives, hand)
        source: object = primitives
    else:
        from eegrasp.primitives import extract_primitives

        pset = extract_primitives(hand)
        source = "extracted primitives"
    cols = primitive_columns(pset.available, hand.n_actuators, source)
    for w in (*hand.warnings, *spec.warnings):
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    result = Planner(settings).plan(hand, spec.superquadric, load, cols)
    digest = hashlib.sha256(profile.read_bytes()).hexdigest()
    text = dumps_plan(plan_document(result, hand, str(profile), digest, spec, settings, timing=timing))
    if output is not None:
        write_atomic(output, text)
    else:
        sys.stdout.write(text)
    if result.status != "ok":
        sys.stderr.write(f"eegrasp: no_grasp: {result.reason}\n")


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
