"""`eegrasp check`: validate a hand and print its summary."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import NoCollisionOpt, PackageOpt, SrdfOpt, TrustXacroOpt, parse_packages


@app.command()
def check(
    profile: Annotated[Path, typer.Argument(help="Hand: YAML profile, URDF (+SRDF) or xacro file.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON document.")] = False,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    no_collision: NoCollisionOpt = False,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Validate a hand and print a summary: fingers and tips, actuators, couplings, hand data."""
    from eegrasp.hand import load_hand
    from eegrasp.hand.summary import hand_summary, render_summary
    from eegrasp.jsonio import dumps

    hand = load_hand(profile, srdf=srdf, packages=parse_packages(package), collision=not no_collision,
                     trust_xacro=trust_xacro)
    for w in hand.warnings:
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    summary = hand_summary(hand)
    if json_out:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        sys.stdout.write(render_summary(summary))
