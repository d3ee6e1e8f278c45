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
