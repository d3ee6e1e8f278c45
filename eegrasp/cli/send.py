"""`eegrasp send` and `eegrasp emulate`: stream a plan over HSP/1; an emulated HERI II."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, cast

import typer

from eegrasp.cli.app import app
from eegrasp.errors import InputError

if TYPE_CHECKING:
    from eegrasp.driver.send_options import LinkLossPolicy

MAX_WAIT_S = 3600.0


def _check_numbers(rate: float, wait_for_device: float) -> None:
    """Options that must be finite before anything divides by them or waits on them (exit 2, no log)."""
    import math

    if not (math.isfinite(rate) and 10 <= rate <= 500):
        raise InputError.at("--rate", str(rate), "outside 10–500 Hz", "use e.g. --rate 100")
    if not (math.isfinite(wait_for_device) and 0 <= wait_for_device <= MAX_WAIT_S):
        raise InputError.at("--wait-for-device", str(wait_for_device), f"not a time from 0 to {MAX_WAIT_S:g} s",
                            "give the seconds to keep retrying, e.g. 10")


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

    _check_numbers(rate, wait_for_device)
    if not port:
        raise InputError.at("send", "--port", "no serial port given", "add --port /dev/ttyUSB0")
    if plan is None and not release_only:
        raise InputError.at("send", "PLAN", "no plan given", "give a plan file, -, or --release-only")
    opts = SendOptions(
        port=port, plan=None if release_only else plan, rate=rate, baud=baud, state_rate=state_rate,
        watchdog_ms=watchdog_ms, release_at_end=release_at_end, release_only=release_only, log=log,
        on_link_loss=cast("LinkLossPolicy", on_link_loss), wait_for_device=wait_for_device,
        expect_model=expect_model,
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
