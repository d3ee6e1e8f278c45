"""`eegrasp send`'s options and their usage checks (rates, link budget, watchdog, speeds; exit 2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from eegrasp.driver import frames as hsp
from eegrasp.driver import heri
from eegrasp.errors import (
    InputError,
)

LinkLossPolicy = Literal["hold", "open"]  # the device's safe action when the link is lost
BAUDS = (115200, 460800, 921600, 1_000_000)
MODELS = ("HERI-II", "HERI-II-SIM")
DEFAULT_MAX_VEL = heri.HARD_MAX_VEL_MRAD / 1000.0  # rad/s, HERI II hard_max_vel: the speed bound checked offline
BUDGET = 0.70  # largest share of either direction of the line
HOLD_ACK_S = 0.5


@dataclass
class SendOptions:
    """Everything `eegrasp send` takes (defaults as in §7 and §10)."""

    port: str
    plan: str | None = None
    rate: float = 100.0
    baud: int = 1_000_000
    state_rate: int = 50
    watchdog_ms: int | None = None
    release_at_end: bool = False
    release_only: bool = False
    log: Path | None = None
    on_link_loss: LinkLossPolicy = "hold"
    wait_for_device: float = 0.0
    expect_model: str | None = None
    current_cap: int | None = None
    approach_vel: float = 0.5
    max_duration: float = 60.0
    clear_faults: bool = False
    quiet: bool = False
    hello_timeout: float = 0.2
    cmd_timeout: float = 0.1
    argv: list[str] = field(default_factory=list)

    @property
    def watchdog(self) -> int:
        """Device watchdog in ms: 250 by default, and at least 5 SETPOINT periods."""
        if self.watchdog_ms is not None:
            return self.watchdog_ms
        return max(250, math.ceil(5000.0 / self.rate))


def check_options(o: SendOptions, n_sensors: int = 0) -> None:
    """Usage checks of rates, budget, watchdog and speeds (exit 2)."""
    if o.baud not in BAUDS:
        raise InputError.at(
            "--baud", str(o.baud), "not an HSP/1 rate", "use 115200, 460800, 921600 or 1000000"
        )
    if not 10 <= o.rate <= 500:
        raise InputError.at("--rate", str(o.rate), "outside 10–500 Hz", "use e.g. --rate 100")
    if not 1 <= o.state_rate <= 500:
        raise InputError.at("--state-rate", str(o.state_rate), "outside 1–500 Hz", "use e.g. --state-rate 50")
    if not 50 <= o.watchdog <= 2000 or o.watchdog < 5000.0 / o.rate:
        raise InputError.at(
            "--watchdog-ms",
            str(o.watchdog),
            "must be 50–2000 ms and ≥ 5 SETPOINT periods",
            f"use at least {math.ceil(5000.0 / o.rate)}",
        )
    if o.on_link_loss not in ("hold", "open"):
        raise InputError.at("--on-link-loss", o.on_link_loss, "expected hold or open", "--on-link-loss hold")
    if not 0 < o.approach_vel <= DEFAULT_MAX_VEL:
        raise InputError.at(
            "--approach-vel", str(o.approach_vel), f"must be in (0, {DEFAULT_MAX_VEL}] rad/s", "use e.g. 0.5"
        )
    if not o.max_duration > 0:
        raise InputError.at("--max-duration", str(o.max_duration), "must be > 0 s", "use e.g. 60")
    up = hsp.wire_size(hsp.SETPOINT.size) * 10 * o.rate / o.baud
    down = hsp.wire_size(hsp.STATE.size + 2 * n_sensors) * 10 * o.state_rate / o.baud
    if up > BUDGET:
        raise InputError.at(
            "--rate",
            str(o.rate),
            f"SETPOINTs would use {up:.0%} of the line at {o.baud} baud (limit {BUDGET:.0%})",
            "lower --rate or raise --baud",
        )
    if down > BUDGET:
        raise InputError.at(
            "--state-rate",
            str(o.state_rate),
            f"STATE would use {down:.0%} of the line at {o.baud} baud (limit {BUDGET:.0%})",
            "lower --state-rate or raise --baud",
        )
