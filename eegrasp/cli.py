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


# ---------------------------------------------------------------------------------- send / emulate
@app.command()
def send(
    plan: Annotated[str | None, typer.Argument(help="Plan JSON (eegrasp/plan@1), or - for stdin.")] = None,
    port: Annotated[str, typer.Option("--port", help="Serial port (HERI II or emulator).")] = "",
    rate: Annotated[float, typer.Option("--rate", help="SETPOINT rate in Hz (10-500).")] = 100.0,
    baud: Annotated[int, typer.Option("--baud", help="115200, 460800, 921600 or 1000000.")] = 1_000_000,
    state_rate: Annotated[int, typer.Option("--state-rate", help="STATE rate asked of the device, Hz.")] = 50,
    watchdog_ms: Annotated[
        int | None, typer.Option("--watchdog-ms", help="Device watchdog (default 250, >= 5 periods).")
    ] = None,
    release_at_end: Annotated[bool, typer.Option("--release-at-end", help="Open the hand at the end.")] = (
        False
    ),
    release_only: Annotated[
        bool, typer.Option("--release-only", help="No plan: HELLO, RELEASE, BYE (open a holding hand).")
    ] = False,
    log: Annotated[Path | None, typer.Option("--log", help="JSONL run log (never overwritten).")] = None,
    on_link_loss: Annotated[
        str, typer.Option("--on-link-loss", help="Device safe action when the link is lost: hold|open.")
    ] = "hold",
    wait_for_device: Annotated[
        float, typer.Option("--wait-for-device", help="Retry opening the port for S seconds.")
    ] = 0.0,
    expect_model: Annotated[
        str | None, typer.Option("--expect-model", help="Accept only this IDENT model.")
    ] = None,
    current_cap: Annotated[
        int | None, typer.Option("--current-cap", help="Current cap in mA for every motor.")
    ] = None,
    approach_vel: Annotated[
        float, typer.Option("--approach-vel", help="Peak speed of the approach and moves, rad/s.")
    ] = 0.5,
    max_duration: Annotated[float, typer.Option("--max-duration", help="Longest stream, s.")] = 60.0,
    clear_faults: Annotated[
        bool, typer.Option("--clear-faults", help="Clear latched device faults before moving.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar or notes on stderr.")] = False,
) -> None:
    """Stream a plan to a HERI II over HSP/1; by default the hand then holds the grasp."""
    from eegrasp.driver.session import SendOptions, run_send

    if not port:
        raise InputError.at("send", "--port", "no serial port given", "add --port /dev/ttyUSB0")
    if plan is None and not release_only:
        raise InputError.at("send", "PLAN", "no plan given", "give a plan file, -, or --release-only")
    opts = SendOptions(
        port=port, plan=None if release_only else plan, rate=rate, baud=baud, state_rate=state_rate,
        watchdog_ms=watchdog_ms, release_at_end=release_at_end, release_only=release_only, log=log,
        on_link_loss=on_link_loss, wait_for_device=wait_for_device, expect_model=expect_model,
        current_cap=current_cap, approach_vel=approach_vel, max_duration=max_duration,
        clear_faults=clear_faults, quiet=quiet, argv=sys.argv[1:],
    )
    run_send(opts)


@app.command()
def emulate(
    link: Annotated[Path | None, typer.Option("--link", help="Also make PATH a symlink to the pty.")] = None,
    log: Annotated[Path | None, typer.Option("--log", help="JSONL log of frames and modes.")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of boot_id and fault injection.")] = 0,
    contact: Annotated[
        list[str] | None, typer.Option("--contact", help="Contact angle of motor i: i:ANGLE (repeatable).")
    ] = None,
    contact_plan: Annotated[
        Path | None, typer.Option("--contact-plan", help="Contact angles from a plan's motors_at_contact.")
    ] = None,
    initial: Annotated[
        list[str] | None, typer.Option("--initial", help="Initial angle of motor i: i:ANGLE (repeatable).")
    ] = None,
    sensors: Annotated[int, typer.Option("--sensors", help="Number of pressure sensors (0-11).")] = 0,
    watchdog_ms: Annotated[int, typer.Option("--watchdog-ms", help="Default watchdog, ms.")] = 250,
    drop_rx: Annotated[float, typer.Option("--drop-rx", help="Drop each received byte with prob. P.")] = 0.0,
    drop_tx: Annotated[float, typer.Option("--drop-tx", help="Drop each sent byte with prob. P.")] = 0.0,
    corrupt_rx: Annotated[
        float, typer.Option("--corrupt-rx", help="Flip one bit of each received byte with probability P.")
    ] = 0.0,
    corrupt_tx: Annotated[
        float, typer.Option("--corrupt-tx", help="Flip one bit of each sent byte with probability P.")
    ] = 0.0,
    delay_ms: Annotated[float, typer.Option("--delay-ms", help="Delay every device frame by D ms.")] = 0.0,
    throughput: Annotated[
        int | None, typer.Option("--throughput", help="Pace device output to BPS bits/s (10 bits a byte).")
    ] = None,
    stall_after: Annotated[
        float | None, typer.Option("--stall-after", help="S s after the first host frame, go deaf and mute.")
    ] = None,
    reset_after: Annotated[
        int | None, typer.Option("--reset-after", help="Reboot after N valid host frames.")
    ] = None,
    vanish_after: Annotated[
        float | None, typer.Option("--vanish-after", help="S s after the first host frame, close and exit.")
    ] = None,
    fault_at: Annotated[
        tuple[float, str] | None,
        typer.Option("--fault-at", help="S CODE: raise a hardware fault S s after the first SETPOINT."),
    ] = None,
    fault_persist: Annotated[
        bool, typer.Option("--fault-persist", help="The fault's cause stays (CLEAR_FAULT is refused).")
    ] = False,
    proto: Annotated[int, typer.Option("--proto", help="Protocol version announced.")] = 1,
    motors: Annotated[int, typer.Option("--motors", help="Motor count announced.")] = 4,
    model: Annotated[str, typer.Option("--model", help="Model announced in IDENT.")] = "HERI-II-SIM",
    silent: Annotated[bool, typer.Option("--silent", help="Never reply.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="No human log lines on stderr.")] = False,
) -> None:
    """Run an emulated HERI II on a pseudo-terminal; prints `PORT <path>` on stdout, runs until stopped."""
    from eegrasp.driver.emulator import EmulatorConfig, run_emulator

    cfg = EmulatorConfig.from_cli(
        link=link, log=log, seed=seed, contact=contact or [], contact_plan=contact_plan,
        initial=initial or [],
        sensors=sensors, watchdog_ms=watchdog_ms, drop_rx=drop_rx, drop_tx=drop_tx, corrupt_rx=corrupt_rx,
        corrupt_tx=corrupt_tx, delay_ms=delay_ms, throughput=throughput, stall_after=stall_after,
        reset_after=reset_after, vanish_after=vanish_after, fault_at=fault_at, fault_persist=fault_persist,
        proto=proto, motors=motors, model=model, silent=silent, quiet=quiet,
    )
    run_emulator(cfg)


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
