"""`eegrasp show`: draw a hand, plan, search result or simulation report as a page or a picture."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import PackageOpt, SrdfOpt, TrustXacroOpt, parse_packages

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand

ViewOpt = Annotated[str, typer.Option("--view", help="Camera: front | side | top | iso.")]
SizeOpt = Annotated[str, typer.Option("--size", help="Picture size WxH in pixels (PNG).")]


def check_output(output: Path) -> None:
    """The output's type and folder, checked before any work (exit 2, nothing written)."""
    from eegrasp.outputs import check_output as check_output_path

    check_format(output)
    check_output_path(output, "-o")  # the shared rules: folder exists and is writable, not a directory, …


def check_format(output: Path) -> None:
    """The picture's type (HTML or PNG: exit 2 otherwise); for a PNG, MuJoCo's headless GL chosen now.
    `plan --show` / `search --show` check the path itself with their other outputs (outputs.check_outputs)."""
    from eegrasp.show.run import output_format

    if output_format(output) == "png":
        import os  # the GL platform is fixed when mujoco is first imported (an MJCF hand, --validate): set it now

        os.environ.setdefault("MUJOCO_GL", "egl")
        os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def write_show(input_path: Path, output: Path, view: str, size: str, posture: str | None, hide: list[str] | None,
               text: bool, strict: bool, hand: Path | None, plan: Path | None, package: list[str] | None,
               srdf: Path | None, trust_xacro: bool = False) -> None:
    """Check the options and the output, draw, write atomically (shared by show, plan --show)."""
    from eegrasp.jsonio import write_atomic
    from eegrasp.show.run import ShowOptions, check_view, parse_layers, parse_size, show

    check_output(output)
    width, height = parse_size(size)
    opts = ShowOptions(view=check_view(view), width=width, height=height, posture=posture,
                       hidden=parse_layers(hide), text=text, strict=strict, hand=hand, plan=plan,
                       packages=parse_packages(package), srdf=srdf, trust_xacro=trust_xacro)
    write_atomic(output, show(input_path, output, opts))


def draw_plan(text: str, hand: Hand, profile: Path, output: Path) -> None:
    """`plan --show OUT`: draw the plan just made, on the hand already loaded (default view and size)."""
    from eegrasp.jsonio import write_atomic
    from eegrasp.show.run import ShowOptions, draw_plan_text

    write_atomic(output, draw_plan_text(text, hand, profile, output, ShowOptions()))


def draw_search(text: str, hand: Hand, profile: Path, output: Path) -> None:
    """`search --show OUT`: the gallery of the grasps just found (nothing to draw: a warning, no file)."""
    import sys

    from eegrasp.jsonio import write_atomic
    from eegrasp.show.run import ShowOptions, draw_search_text

    data = draw_search_text(text, hand, profile, output, ShowOptions())
    if data is None:
        sys.stderr.write(f"eegrasp: warning: {output}: the search found no grasp to draw; not written\n")
    else:
        write_atomic(output, data)


@app.command()
def show(
    input_path: Annotated[Path, typer.Argument(metavar="INPUT", help="A hand (profile, URDF, xacro, MJCF), a plan, "
                                               "a search result (JSON Lines) or a simulation report.")],
    output: Annotated[str, typer.Option("--output", "-o", help="OUT.html (interactive page) or OUT.png (picture).")],
    view: ViewOpt = "iso",
    size: SizeOpt = "1200x800",
    posture: Annotated[str | None, typer.Option(
        "--posture", help="Hand posture: open | pregrasp | final (plans), released (reports), "
        "'N% closed' (hands: 0, 25, 50, 75, 100). Default: pregrasp, released or 0% closed.")] = None,
    hide: Annotated[list[str] | None, typer.Option(
        "--hide", help="Layers to leave out (repeatable or comma-separated): hand, skeleton, object, sweeps, "
        "crossings, contacts, normals, cones, forces, palm, path.")] = None,
    text: Annotated[bool, typer.Option(help="PNG: the text panel (status, ε, primitives, motors) on the left.")] = True,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Refuse a plan whose hand file is missing or differs from its recorded sha256.")] = False,
    hand: Annotated[Path | None, typer.Option("--hand", help="The plan's hand file (default: hand.profile).")] = None,
    plan: Annotated[Path | None, typer.Option("--plan", help="A report's plan (default: its `plan` field).")] = None,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Draw a hand, a plan, a search result or a simulation report: an HTML page or a PNG picture."""
    from eegrasp.outputs import check_output as check_output_path

    check_output_path(output, "-o")  # the raw text: `-o out/` names a folder (a Path would drop the slash)
    write_show(input_path, Path(output), view, size, posture, hide, text, strict, hand, plan, package, srdf,
               trust_xacro)
