"""`eegrasp init`: write an editable YAML profile for a URDF, xacro or MJCF hand."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import PackageOpt, SrdfOpt, TrustXacroOpt, parse_packages
from eegrasp.errors import InputError


@app.command()
def init(
    hand_file: Annotated[Path, typer.Argument(metavar="HAND", help="Hand file: URDF (+SRDF), xacro or MJCF (.xml).")],
    output_raw: Annotated[str | None, typer.Option("--output", "-o", help="Write the profile here (default: stdout).")]
    = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output file.")] = False,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Write an editable profile: fingers, tips, opposing finger, stiffness, torque limits, friction."""
    from eegrasp.hand.init_profile import profile_text
    from eegrasp.hand.loader import file_kind, load_hand_detail
    from eegrasp.jsonio import write_atomic

    output = None if output_raw is None else Path(output_raw)
    if output is not None and output_raw is not None:
        if output.exists() and not force:
            raise InputError.at(output, None, "already exists", "pass --force to overwrite it, or pick another -o")
        from eegrasp.outputs import check_output

        check_output(output_raw, "-o")  # the raw text: `-o out/` names a folder, not a file
    kind = file_kind(hand_file)
    if kind == "yaml":
        raise InputError.at(hand_file, None, "is already a profile", "give the URDF, xacro or MJCF file it came from")
    packages = parse_packages(package)
    loaded = load_hand_detail(hand_file, srdf=srdf, packages=packages, trust_xacro=trust_xacro)
    for w in loaded.hand.warnings:
        sys.stderr.write(f"eegrasp: warning: {w}\n")
    out_dir = output.parent if output is not None else Path.cwd()
    text = profile_text(loaded, hand_file, kind, out_dir, packages, srdf)
    if output is None:
        sys.stdout.write(text)
    else:
        write_atomic(output, text)
        sys.stderr.write(f"eegrasp: wrote {output}: check the estimates, then `eegrasp check {output}`\n")
