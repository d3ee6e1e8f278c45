"""`eegrasp search`: search palm placements for force-closure grasps; ranked plans as JSON Lines."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypeVar, cast

import typer

from eegrasp.cli.app import app
from eegrasp.cli.common import PackageOpt, SrdfOpt, TrustXacroOpt, parse_packages
from eegrasp.cli.plan import ClearanceOpt, ContactPointOpt, FrictionSafetyOpt
from eegrasp.cli.show import check_format, draw_search
from eegrasp.constants import SEARCH_FRICTION_SAFETY
from eegrasp.errors import InputError

if TYPE_CHECKING:
    from eegrasp.jsonio import JsonObject
    from eegrasp.planner.pipeline import ContactMethod, ContactModel, ContactPoint
    from eegrasp.search import SearchSettings
    from eegrasp.search.candidates import Space

R = TypeVar("R")
Progress = Callable[[int, int], None]  # progress(done, total)


def parse_numbers(option: str, text: str, n: int, example: str, nonneg: bool = True) -> list[float]:
    """`n` comma-separated finite numbers (≥ 0 when `nonneg`), else one exit-2 line naming the option."""
    from eegrasp import validate

    fix = f"write {option} {example}"
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != n:
        raise InputError.at(option, repr(text), f"expected {n} comma-separated numbers, got {len(parts)}", fix)
    vals = list(validate.vector(option, repr(text), parts, n, text=True, fix=fix))
    if nonneg and any(v < 0 for v in vals):
        raise InputError.at(option, repr(text), "negative value", f"use values ≥ 0: {fix}")
    return vals


def _check_cone(cone: float | None) -> None:
    """Refuse an approach cone outside (0, 180] degrees (exit 2) before anything is read."""
    if cone is not None and not (math.isfinite(cone) and 0 < cone <= 180):
        raise InputError.at("--approach-cone", None, f"{cone} deg", "give a half-angle in (0, 180] degrees")


def _space(approach: str | None, cone: float | None, near: str | None) -> Space:
    """The search space from --approach/--approach-cone/--near (directions in the object frame)."""
    import numpy as np

    from eegrasp.search.candidates import Space

    if near is not None:
        if approach is not None or cone is not None:
            raise InputError.at("--near", repr(near), "cannot be combined with --approach/--approach-cone",
                                "use --near (around the file's pose) or an approach cone, not both")
        mm, deg = parse_numbers("--near", near, 2, '"MM,DEG", e.g. "5,10"')
        if mm == 0 and deg == 0:
            raise InputError.at("--near", repr(near), "a range of 0 mm and 0 deg holds only the file's pose",
                                "give a range, e.g. --near 5,10, or plan that pose with eegrasp plan")
        return Space(near=(mm * 1e-3, math.radians(deg)))
    if approach is None and cone is None:
        return Space()
    if cone is None:  # a direction alone
        raise InputError.at("--approach", repr(approach), "a direction without a cone around it",
                            "add --approach-cone DEG (e.g. 30: approaches within 30° of it)")
    if approach is not None:
        d = np.array(parse_numbers("--approach", approach, 3, '"X,Y,Z" (object frame), e.g. "0,0,-1"', nonneg=False))
        if not np.linalg.norm(d) > 0:
            raise InputError.at("--approach", repr(approach), "zero vector", "give a direction, e.g. 0,0,-1")
        d = d / np.linalg.norm(d)
    else:  # around the approach the object file's pose already has: the palm axis in the object frame
        d = None
    return Space(cone=math.radians(cone), direction=d)


Opt = typer.Option


@app.command()
def search(
    profile: Annotated[Path, typer.Argument(metavar="HAND", help="Hand profile (stiffness, friction, thumb).")],
    obj: Annotated[Path, typer.Argument(metavar="OBJECT", help="Object YAML (its pose: load frame, --near centre).")],
    budget: Annotated[int | None, Opt(help="Candidate poses to screen (default 2000; none with --time).")] = None,
    time_s: Annotated[float | None, Opt("--time", help="Search for this many seconds instead of a budget.")] = None,
    top: Annotated[int, Opt(help="Grasps to print, best first (any K ≤ 10: the first K of the default 10).")] = 10,
    seed: Annotated[int, Opt(help="Seed of every random choice.")] = 0,
    approach: Annotated[str | None, Opt(help='Approach "X,Y,Z", object frame (the hand moves along it); '
                                                     'with --approach-cone.')] = None,
    approach_cone: Annotated[float | None, Opt(help="Half-angle (deg) around --approach (default: the file pose's).")
                             ] = None,
    near: Annotated[str | None, Opt(help='Search only within "MM,DEG" of the object file\'s pose.')] = None,
    pose_noise: Annotated[str, Opt(help='Robust ranking: pose error σ "MM,DEG".')] = "2,3",
    perturbations: Annotated[int, Opt(help="Robust ranking: perturbed re-plans per grasp (K).")] = 8,
    workers: Annotated[int, Opt(help="Processes planning candidate batches (same output for any N).")] = 1,
    validate: Annotated[bool, Opt(help="Replay each printed grasp in MuJoCo; add the verdict.")] = False,
    summary: Annotated[Path | None, Opt(help="Write the search summary (JSON) here.")] = None,
    samples: Annotated[int, Opt(help="Samples per fingertip workspace.")] = 120,
    gap: Annotated[float, Opt(help="Surface band, mm.")] = 3.0,
    cone_edges: Annotated[int, Opt(help="Edges of the friction pyramid.")] = 8,
    contact_method: Annotated[str, Opt(help="Contact selection: exact | milp.")] = "exact",
    contact_model: Annotated[str, Opt(help="Contact model: point | soft.")] = "point",
    contact_point: ContactPointOpt = "pad",
    clearance: ClearanceOpt = 0.5,
    friction_safety: FrictionSafetyOpt = SEARCH_FRICTION_SAFETY,
    torsion_friction: Annotated[float | None, Opt(help="Soft-finger γ in m (default: the profile's).")] = None,
    primitives: Annotated[Path | None, Opt(help="Primitives: eegrasp JSON or a ROSEE folder (default: extract).")
                          ] = None,
    output: Annotated[Path | None, Opt("--output", "-o", help="Write the JSON Lines here (atomically; - is stdout).")
                      ] = None,
    show: Annotated[Path | None, Opt("--show", help="Also draw the result: OUT.html (a gallery) or OUT.png.")] = None,
    srdf: SrdfOpt = None,
    package: PackageOpt = None,
    trust_xacro: TrustXacroOpt = False,
) -> None:
    """Search where to put the hand: ranked force-closure grasps, one eegrasp/plan@1 document per line."""
    from eegrasp.planner.pipeline import PlanSettings
    from eegrasp.search import SearchSettings

    _check_cone(approach_cone)
    mm, deg = parse_numbers("--pose-noise", pose_noise, 2, '"MM,DEG", e.g. "2,3"')
    space = _space(approach, approach_cone, near)
    plan = PlanSettings(samples=samples, gap=gap * 1e-3, cone_edges=cone_edges, seed=seed,
                        contact_method=cast("ContactMethod", contact_method),  # checked at construction
                        contact_model=cast("ContactModel", contact_model),
                        contact_point=cast("ContactPoint", contact_point), clearance=clearance * 1e-3,
                        friction_safety=friction_safety, torsion_friction=torsion_friction,
                        require_force_closure=False)
    settings = SearchSettings(plan=plan, budget=budget if budget is not None or time_s is not None else 2000,
                              time_limit=time_s, top=top, seed=seed, space=space,
                              pose_noise=(mm * 1e-3, math.radians(deg)), perturbations=perturbations,
                              workers=workers)
    run_search(profile=profile, obj=obj, settings=settings, validate=validate, summary=summary,
               primitives=primitives, output=output, srdf=srdf, packages=parse_packages(package),
               trust_xacro=trust_xacro, show=show)


def run_search(*, profile: Path, obj: Path, settings: SearchSettings, validate: bool, summary: Path | None,
               primitives: Path | None, output: Path | None, srdf: Path | None, packages: dict[str, Path],
               trust_xacro: bool = False, show: Path | None = None) -> None:
    """Check the outputs, search the files (search/files.py), write and print."""
    from eegrasp.cli.stdio import StdoutClosed
    from eegrasp.outputs import check_outputs, write_outputs
    from eegrasp.search.files import load_hand_inputs, search_files
    from eegrasp.search.output import jsonl, summary_document

    if output is not None and str(output) == "-":  # as send and simulate read `-`: standard output
        output = None
    out_path, summary_path, _ = check_outputs((output, "-o"), (summary, "--summary"), (show, "--show"))
    if show is not None:  # before any work, as the other outputs
        check_format(show)
    if validate:
        _require_sim()
    inputs = load_hand_inputs(profile, settings.plan, primitives, srdf, packages, trust_xacro)
    found = _with_progress(lambda cb: search_files(inputs, obj, settings, validate=validate, progress=cb, warn=_warn))
    text = jsonl(found.documents)
    files: list[tuple[Path, str]] = [] if out_path is None else [(out_path, text)]
    if summary_path is not None:
        files.append((summary_path, summary_document(found.result.summary, found.hand, found.spec, settings,
                                                     settings.workers)))
    write_outputs(files)  # all or none
    closing = _closing_line(found.result.summary) + "\n"
    if out_path is None:
        try:
            sys.stdout.write(text)
            sys.stdout.flush()
        except StdoutClosed:  # the reader took only the first lines (… | head -1): the people's line still comes
            sys.stderr.write(closing)
            raise
    if show is not None:
        draw_search(text, found.hand, profile, show)
    sys.stderr.write(closing)


def _with_progress(call: Callable[[Progress | None], R]) -> R:
    """Run `call(progress)` with a rich progress bar on stderr when it is a terminal."""
    if not sys.stderr.isatty():
        return call(None)
    from rich.console import Console
    from rich.progress import Progress as Bar

    with Bar(console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("searching", total=None)
        return call(lambda done, total: bar.update(task, completed=done, total=total))


def _warn(message: str) -> None:
    """A warning about the inputs: one line on stderr."""
    sys.stderr.write(f"eegrasp: warning: {message}\n")


def _require_sim() -> None:
    """--validate needs MuJoCo: exit 2 with the install hint before any work."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        raise InputError.at("--validate", None, "MuJoCo is not installed",
                            "pip install 'eegrasp-planner[sim]'") from None


def _closing_line(s: JsonObject) -> str:
    """The one-line summary on stderr: tried, found, returned, the main rejections, time."""
    rej = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in s["rejected"].items() if v)
    dup = f" ({s['symmetric_duplicates']} repeating another under the object's symmetry)" \
        if s.get("symmetric_duplicates") else ""
    line = (f"eegrasp: search: {s['candidates']} candidates, {s['planned']} planned, {s['grasps_found']} "
            f"force-closure grasps{dup}, {s['returned']} printed ({rej}) in {s['time_s']['total']:.2f} s")
    if "validation" in s:
        v = s["validation"]
        line += f"; held in simulation: {v['held']}/{v['validated']}"
    if s.get("why_empty"):
        line += f"; {s['why_empty']}"
    return line
