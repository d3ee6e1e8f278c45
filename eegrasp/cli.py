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
