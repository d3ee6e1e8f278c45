"""The typer application every command module registers on (`eegrasp.cli`)."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from eegrasp.errors import EXIT_CODES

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
