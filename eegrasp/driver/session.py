"""The `eegrasp send` host session (protocol-hsp1.md §6–§9): validate, handshake, set up, stream, end.

Every run writes a complete JSONL log (its `end` record in a `finally`), ends the hand in a safe
state where the link allows (STOP = hold, or RELEASE), and maps the first failure to the exit
codes of §8 through the `eegrasp.errors` classes.
"""

from __future__ import annotations

import bisect
import hashlib
import math
import queue
import secrets
import signal
import sys
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType

import numpy as np

from eegrasp import __version__
from eegrasp.driver import frames as hsp
from eegrasp.driver.frames import Event, Mode, Msg, NakError
from eegrasp.driver.link import Link, VanishedError
from eegrasp.driver.plan_input import PlanInput, read_plan_bytes, validate_plan
from eegrasp.driver.runlog import RunLog, default_log_path
from eegrasp.driver.stream import Stream, build_stream, plan_duration
from eegrasp.errors import (
    DeviceFaultError,
    DeviceResetError,
    EegraspError,
    HandshakeError,
    InputError,
    Interrupted,
    LinkError,
    Terminated,
)

BAUDS = (115200, 460800, 921600, 1_000_000)
MODELS = ("HERI-II", "HERI-II-SIM")
DEFAULT_MAX_VEL = 1.0  # rad/s, HERI II hard_max_vel: the speed bound checked offline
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
    on_link_loss: str = "hold"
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


class Session:
    """One run of `eegrasp send` (or `--release-only`)."""

    def __init__(self, opts: SendOptions) -> None:
        self.o = opts
        self.log: RunLog | None = None
        self.link: Link | None = None
        self.plan: PlanInput | None = None
        self.plan_name = (
            opts.plan if opts.plan not in (None, "-") else ("<stdin>" if opts.plan else "--release-only")
        )
        self.replies: queue.Queue[hsp.Frame] = queue.Queue()
        self.want_state = threading.Event()
        self.failure: EegraspError | None = None
        self.ident: hsp.Ident | None = None
        self.state: hsp.State | None = None
        self.state_time = 0.0
        self.phase = "setup"
        self.enabled = False
        self.watchdog_armed = False
        self.interrupted = 0
        self.terminated = False
        self.last_told = "nothing (no frame sent)"
        self.last_sent_seq: int | None = None
        self.last_setpoint_seq: int | None = None
        self.sent_plan_t: dict[int, int] = {}
        self.skips = 0
        self.baseline_faults = 0
        self.warning_flags = 0
        self.released = False
        self.dev_seq: int | None = None
        self.dev_lost = 0
        self.win: deque[tuple[float, int, int, int]] = deque()  # (t, frames, lost, rx_bad)
        self.need_mode_check = False
        self.first_hold_seq: int | None = None
        self.stopped = False
        self._nonce = 0
        self.max_vel = DEFAULT_MAX_VEL
        self.start_state: hsp.State | None = None
        self.stream_t0 = math.inf
        self.acked_plan_t = 0

    # ---------------------------------------------------------------------------- top level
    def run(self) -> int:
        """Run the session; return 0 or raise an EegraspError carrying the exit code."""
        o = self.o
        self.log = RunLog(o.log or default_log_path())
        code = 1
        old_handler = old_term = None
        if threading.current_thread() is threading.main_thread():
            old_handler = signal.signal(signal.SIGINT, self._on_sigint)
            old_term = signal.signal(signal.SIGTERM, self._on_sigterm)
        try:
            self._run()
            code = 0
            return 0
        except EegraspError as exc:
            code = exc.exit_code
            self._safe_end(exc)
            exc.message = self._describe(exc)
            self.log.write("error", text=exc.message, exit_code=code)
            raise
        except KeyboardInterrupt:
            code = 130
            self.log.write("error", text="interrupted twice: quit at once", exit_code=130)
            raise Interrupted(self._describe(Interrupted("interrupted twice: quit at once"))) from None
        except Exception as exc:
            code = 1
            self.log.write(
                "error", text=f"internal error: {exc!r}", exit_code=1, traceback=traceback.format_exc()
            )
            if self.enabled and self.link is not None:
                self._best_effort_stop()
            err = EegraspError(
                f"internal error ({exc!r}); this is a bug, please report it with the log {self.log.path}"
            )
            err.exit_code = 1
            raise err from None
        finally:
            if old_handler is not None:
                signal.signal(signal.SIGINT, old_handler)
            if old_term is not None:
                signal.signal(signal.SIGTERM, old_term)
            self._end(code)

    def _safe_end(self, exc: EegraspError) -> None:
        """Leave the hand safe where the link allows (§8): STOP, BYE, or nothing after a reset."""
        if not self.enabled or self.stopped or isinstance(exc, (DeviceResetError, InputError)):
            return
        if self.phase == "releasing" and not isinstance(exc, Interrupted):
            return  # the device finishes the release on its own; a STOP would keep it closed
        if isinstance(exc, Interrupted):
            self._stop_once()
        elif isinstance(exc, DeviceFaultError):
            self._bye()
        else:
            self._best_effort_stop()

    def _describe(self, exc: EegraspError) -> str:
        """The stderr line: plan, plan time reached, what the hand was last told."""
        msg = exc.message
        if isinstance(exc, InputError) and not self.enabled:
            return msg
        return (
            f"{self.plan_name}: {msg}; plan t reached = {self._plan_t_reached() / 1000:.3f} s; "
            f"the hand was last told {self.last_told}"
        )

    def _plan_t_reached(self) -> int:
        """Plan time (ms) of the newest SETPOINT the device acknowledged (0 before any)."""
        return self.acked_plan_t

    def _end(self, code: int) -> None:
        """Write the `end` record and close port and log."""
        if self.link is not None:
            self.link.close()
        st = self.state
        lk = self.link
        if self.log is not None:
            self.log.write(
                "end",
                outcome="ok" if code == 0 else "error",
                exit_code=code,
                last_sent_seq=self.last_sent_seq,
                last_acked_seq=None if st is None else st.ack_seq,
                plan_t_reached_ms=self._plan_t_reached(),
                device_mode=None if st is None else Mode(st.mode).name,
                faults=[] if st is None else hsp.flag_names(st.faults),
                warnings=hsp.flag_names(self.warning_flags),
                counters={
                    "frames_tx": 0 if lk is None else lk.frames_tx,
                    "frames_rx": 0 if lk is None else lk.frames_rx,
                    "bad_rx": 0 if lk is None else lk.decoder.bad,
                    "device_rx_bad": None if st is None else st.rx_bad,
                    "device_frames_lost": self.dev_lost,
                    "skips": self.skips,
                },
            )
            self.log.close()

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        """First Ctrl-C: stop cleanly (STOP, exit 130); second: quit at once."""
        self.interrupted += 1
        if self.interrupted > 1:
            raise KeyboardInterrupt

    def _on_sigterm(self, signum: int, frame: FrameType | None) -> None:
        """SIGTERM: like a first Ctrl-C (tell the hand STOP, close the log with its end record), exit 143."""
        self.terminated = True
        self._on_sigint(signum, frame)

    # ------------------------------------------------------------------------------ the run
    def _run(self) -> None:
        """§6 steps 1–8."""
        o = self.o
        assert self.log is not None
        data: bytes | None = None
        read_error: InputError | None = None
        if not o.release_only and o.plan is not None:
            try:
                self.plan_name, data = read_plan_bytes(o.plan)
            except InputError as exc:
                read_error = exc
        self.log.write(
            "start",
            wall=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            version=__version__,
            argv=o.argv,
            plan=self.plan_name,
            plan_sha256=None if data is None else hashlib.sha256(data).hexdigest(),
            port=o.port,
            baud=o.baud,
            rate_hz=o.rate,
            state_rate_hz=o.state_rate,
            watchdog_ms=o.watchdog,
            end_action="release" if o.release_at_end or o.release_only else "hold",
            on_link_loss=o.on_link_loss,
        )
        if read_error is not None:
            raise read_error
        check_options(o)
        if not o.release_only:
            if data is None:
                raise InputError.at(
                    "send", "PLAN", "no plan given", "give a plan file, - for stdin, or --release-only"
                )
            name = self.plan_name
            self.plan = validate_plan(name, data, max_vel=DEFAULT_MAX_VEL, current_cap=o.current_cap)
            self.log.write(
                "plan",
                path=name,
                sha256=self.plan.sha256,
                caps_ma=list(self.plan.caps_ma),
                warnings=list(self.plan.warnings),
            )
            d = plan_duration(self.plan.path, o.approach_vel)
            if d > o.max_duration:
                raise InputError.at(
                    name,
                    "motors",
                    f"the plan lasts {d:.1f} s, above --max-duration {o.max_duration:g} s",
                    "raise --max-duration or --approach-vel",
                )
        self.link = Link(o.port, o.baud, self.log)
        self.link.open(o.wait_for_device)
        self.link.start_reader(self._on_frame)
        self._handshake()
        if o.release_only:
            self._release_only()
            return
        self._check_device()
        self._setup()
        stream = self._build()
        self._stream(stream)
        self._finish()

    # ---------------------------------------------------------------------------- reader side
    def _fail(self, err: EegraspError) -> None:
        """Record the first failure (a reset overrides the link loss it causes)."""
        if self.failure is None or (
            isinstance(err, DeviceResetError) and isinstance(self.failure, LinkError)
        ):
            self.failure = err
            assert self.log is not None
            self.log.write("warn", text=f"detected: {err.message}")

    def _on_frame(self, fr: hsp.Frame, t: float) -> None:
        """Reader thread: log, check and route one device frame."""
        assert self.log is not None
        if self.dev_seq is not None:
            gap = (fr.seq - self.dev_seq - 1) & 0xFFFF
            if gap < 32768 and hsp.newer(fr.seq, self.dev_seq):
                self.dev_lost += gap
                lost = gap
            else:
                lost = 0
        else:
            lost = 0
        if self.dev_seq is None or hsp.newer(fr.seq, self.dev_seq):
            self.dev_seq = fr.seq
        msg = fr.msg
        if msg == Msg.STATE:
            st = hsp.State.unpack(fr.payload)
            self.log.write(
                "rx",
                msg="STATE",
                seq=fr.seq,
                ack_seq=st.ack_seq,
                mode=Mode(st.mode).name,
                faults=st.faults,
                pos_urad=list(st.pos),
                ref_urad=list(st.ref),
                cur_ma=list(st.cur),
                rx_bad=st.rx_bad,
                tick_ms=st.tick_ms,
            )
            self._check_state(st, t, lost)
            if self.want_state.is_set():
                self.replies.put(fr)
            return
        if msg == Msg.EVENT:
            code, detail, boot = hsp.EVENT.unpack(fr.payload)
            self.log.write("rx", msg="EVENT", seq=fr.seq, code=_event_name(code), detail=detail, boot_id=boot)
            self._check_event(code, detail, boot)
            return
        if msg == Msg.NAK:
            seq, m, err, detail = hsp.NAK.unpack(fr.payload)
            self.log.write(
                "rx",
                msg="NAK",
                seq=fr.seq,
                echoed_seq=seq,
                echoed_msg=hsp.msg_name(m),
                error=_nak_name(err),
                detail=detail,
            )
            if m == Msg.SETPOINT and self.phase == "streaming":
                if err == NakError.FAULT_ACTIVE:
                    self._fail(DeviceFaultError(f"the hand refused a SETPOINT: fault active ({detail:#x})"))
                else:
                    self.need_mode_check = True
                return
        elif msg == Msg.ACK:
            seq, m = hsp.ACK.unpack(fr.payload)
            self.log.write("rx", msg="ACK", seq=fr.seq, echoed_seq=seq, echoed_msg=hsp.msg_name(m))
        elif msg == Msg.IDENT:
            self.log.write("rx", msg="IDENT", seq=fr.seq)
        elif msg == Msg.LIMITS:
            self.log.write("rx", msg="LIMITS", seq=fr.seq)
        else:
            self.log.write("rx", msg=hsp.msg_name(msg), seq=fr.seq, note="unexpected")
            return
        self.replies.put(fr)

    def _check_state(self, st: hsp.State, t: float, lost: int) -> None:
        """§8 checks of one STATE: reset, hardware fault, link fault, warnings, loss windows."""
        prev = self.state
        self.state = st
        self.state_time = t
        if self.ident is None:
            return
        if st.boot_id == self.ident.boot_id and st.ack_seq in self.sent_plan_t:
            self.acked_plan_t = self.sent_plan_t[st.ack_seq]
        if st.boot_id != self.ident.boot_id or (prev is not None and st.tick_ms < prev.tick_ms):
            self._fail(
                DeviceResetError(
                    f"hand rebooted at plan t = {self._plan_t_reached() / 1000:.3f} s "
                    "(new boot_id); not resuming"
                )
            )
            return
        new = st.faults & ~self.baseline_faults
        warn = new & hsp.WARNING_FLAGS & ~self.warning_flags
        if warn:
            self.warning_flags |= warn
            assert self.log is not None
            self.log.write("warn", text=f"device warning: {', '.join(hsp.flag_names(warn))}")
        if not self.enabled:
            return
        if new & hsp.HARDWARE_FLAGS or st.mode == Mode.FAULT:
            self._fail(
                DeviceFaultError(f"device fault {', '.join(hsp.flag_names(st.faults & hsp.HARDWARE_FLAGS))}")
            )
        elif (
            st.mode in (Mode.BOOT, Mode.IDLE) and self.phase in ("streaming", "ending") and not self.released
        ):
            self._fail(
                DeviceResetError(
                    f"hand rebooted at plan t = {self._plan_t_reached() / 1000:.3f} s "
                    f"(mode {Mode(st.mode).name}); not resuming"
                )
            )
        elif self.phase == "streaming" and (new & hsp.LINK_FLAGS or st.mode in (Mode.HOLD, Mode.RELEASING)):
            what = ", ".join(hsp.flag_names(new & hsp.LINK_FLAGS)) or f"mode {Mode(st.mode).name} unasked"
            self._fail(
                LinkError(
                    f"the device detected a link fault ({what}) and ran its safe action "
                    f"({self.o.on_link_loss})"
                )
            )
        if self.phase == "streaming":
            self._loss_window(t, lost, st.rx_bad)

    def _loss_window(self, t: float, lost: int, rx_bad: int) -> None:
        """> 10 % lost in 1 s: device seq gaps, or device rx_bad against host frames sent."""
        assert self.link is not None
        self.win.append((t, 1, lost, rx_bad))
        while self.win and self.win[0][0] < t - 1.0:
            self.win.popleft()
        if self.link.decoder.consecutive_bad > 20:
            self._fail(
                LinkError(
                    f"the link is unreliable: {self.link.decoder.consecutive_bad} consecutive bad frames"
                )
            )
        if t - self.stream_t0 < 1.0:
            return  # the loss ratios are judged over whole 1 s windows
        got = sum(w[1] for w in self.win)
        gone = sum(w[2] for w in self.win)
        if gone > 0.10 * (got + gone):
            self._fail(LinkError(f"the link is unreliable: {gone} of {got + gone} device frames lost in 1 s"))
            return
        t_first = self.win[0][0]
        times = self.link.sent_times
        sent = len(times) - bisect.bisect_left(times, t_first)
        bad = (rx_bad - self.win[0][3]) & 0xFFFF
        if bad > 0.10 * sent:
            self._fail(
                LinkError(f"the link is unreliable: the device dropped {bad} of {sent} host frames in 1 s")
            )

    def _check_event(self, code: int, detail: int, boot: int) -> None:
        """§8 checks of one EVENT."""
        if code == Event.BOOT or (self.ident is not None and boot != self.ident.boot_id):
            if self.ident is not None:
                self._fail(
                    DeviceResetError(
                        f"hand rebooted at plan t = {self._plan_t_reached() / 1000:.3f} s "
                        "(EVENT BOOT); not resuming"
                    )
                )
        elif code == Event.FAULT_RAISED and detail & hsp.HARDWARE_FLAGS and self.enabled:
            self._fail(
                DeviceFaultError(f"device fault {', '.join(hsp.flag_names(detail & hsp.HARDWARE_FLAGS))}")
            )
        elif self.phase == "streaming" and (
            code == Event.WATCHDOG or (code == Event.FAULT_RAISED and detail & hsp.LINK_FLAGS)
        ):
            self._fail(
                LinkError(
                    f"the device detected a link fault ({_event_name(code)}) and ran its safe "
                    f"action ({self.o.on_link_loss})"
                )
            )
        elif code == Event.RELEASE_DONE:
            self.released = True

    # ------------------------------------------------------------------------------ commands
    def _raise_pending(self) -> None:
        """Raise a failure found by the reader, a vanished port or an interrupt."""
        if self.interrupted:
            if self.terminated:
                raise Terminated("terminated (SIGTERM)")
            raise Interrupted("interrupted (Ctrl-C)")
        if self.failure is not None:
            raise self.failure
        if self.link is not None and self.link.lost is not None:
            self._fail(self.link.lost)
            raise self.failure  # type: ignore[misc]

    def _command(
        self,
        msg: int,
        payload: bytes = b"",
        *,
        attempts: int = 3,
        timeout: float | None = None,
        check: bool = True,
    ) -> hsp.Frame:
        """Send a command, retrying with the same seq and bytes; return its reply (ACK, NAK or data)."""
        assert self.link is not None
        timeout = self.o.cmd_timeout if timeout is None else timeout
        for _busy in range(4):
            seq = self.link.next_seq()
            if msg == Msg.GET_STATE:
                self.want_state.set()
            try:
                reply = self._exchange(msg, payload, seq, attempts, timeout, check)
            finally:
                self.want_state.clear()
            if (
                reply is not None
                and reply.msg == Msg.NAK
                and hsp.NAK.unpack(reply.payload)[2] == NakError.BUSY
            ):
                time.sleep(0.05)
                continue
            if reply is None:
                raise LinkError(
                    f"no reply to {hsp.msg_name(msg)} after {attempts} attempts {timeout * 1000:.0f} ms apart"
                )
            return reply
        raise LinkError(f"the device stayed BUSY for {hsp.msg_name(msg)}")

    def _exchange(
        self, msg: int, payload: bytes, seq: int, attempts: int, timeout: float, check: bool
    ) -> hsp.Frame | None:
        """Up to `attempts` sends of one frame; heartbeats while the watchdog is armed."""
        assert self.link is not None
        period = 1.0 / self.o.rate
        for attempt in range(attempts):
            if check:
                self._raise_pending()
            self.link.send(msg, payload, seq=seq, attempt=attempt + 1)
            self.last_sent_seq = seq
            deadline = time.monotonic() + timeout
            next_hb = time.monotonic() + period
            while True:
                now = time.monotonic()
                if now >= deadline:
                    break
                if self.watchdog_armed and now >= next_hb:
                    self.link.send(Msg.HEARTBEAT, seq=self.link.next_seq())
                    next_hb += period
                try:
                    fr = self.replies.get(timeout=max(0.0, min(deadline, next_hb) - now))
                except queue.Empty:
                    if check:
                        self._raise_pending()
                    continue
                if _answers(fr, msg, seq, self._nonce if msg == Msg.HELLO else None):
                    return fr
        return None

    def _expect_ack(self, msg: int, payload: bytes = b"", name: str | None = None) -> None:
        """Command that must be ACKed; NAKs map to the §8 exit codes."""
        fr = self._command(msg, payload)
        if fr.msg == Msg.ACK:
            return
        _seq, _m, err, detail = hsp.NAK.unpack(fr.payload)
        what = f"{name or hsp.msg_name(msg)} refused: NAK {_nak_name(err)} (detail {detail})"
        if err in (NakError.RANGE, NakError.RATE) and self.phase == "setup":
            self._bye()
            raise InputError.at(
                self.plan_name, None, what, "send a plan inside the device's limits and rates"
            )
        if err == NakError.FAULT_ACTIVE:
            raise DeviceFaultError(what)
        if err in (NakError.BAD_VERSION, NakError.UNKNOWN_MSG, NakError.BAD_LENGTH):
            raise HandshakeError(what)
        raise LinkError(what)

    def _get_state(self) -> hsp.State:
        """GET_STATE round trip."""
        fr = self._command(Msg.GET_STATE)
        if fr.msg != Msg.STATE:
            raise LinkError(f"GET_STATE answered by {hsp.msg_name(fr.msg)}")
        return hsp.State.unpack(fr.payload)

    # ----------------------------------------------------------------------------- §6 steps
    def _handshake(self) -> None:
        """Step 3: HELLO, identity checks."""
        assert self.link is not None and self.log is not None
        self._nonce = secrets.randbits(32)
        try:
            fr = self._command(Msg.HELLO, hsp.HELLO.pack(1, 1, self._nonce), timeout=self.o.hello_timeout)
        except LinkError as exc:
            if isinstance(exc, VanishedError):
                raise
            raise HandshakeError(
                f"{self.o.port}: no valid IDENT after 3 HELLOs "
                f"{self.o.hello_timeout * 1000:.0f} ms apart (is it an HSP/1 device?)"
            ) from None
        self.last_told = "HELLO"
        if fr.msg == Msg.NAK:
            _s, _m, err, detail = hsp.NAK.unpack(fr.payload)
            raise HandshakeError(
                f"{self.o.port}: HELLO refused: NAK {_nak_name(err)} (device protocols "
                f"{detail & 0xFF}–{detail >> 8}, eegrasp speaks 1)"
            )
        try:
            ident = hsp.Ident.unpack(fr.payload)
        except ValueError as exc:
            raise HandshakeError(f"{self.o.port}: malformed IDENT ({exc})") from None
        self.log.write(
            "ident",
            proto=ident.proto,
            fw=list(ident.fw),
            motor_count=ident.motor_count,
            n_sensors=ident.n_sensors,
            boot_id=ident.boot_id,
            max_rate_hz=ident.max_rate_hz,
            model=ident.model,
        )
        accepted = (self.o.expect_model,) if self.o.expect_model else MODELS
        if ident.proto != 1 or ident.motor_count != 4 or ident.model not in accepted:
            raise HandshakeError(
                f"{self.o.port}: device identity mismatch: model {ident.model!r} "
                f"(expected {' or '.join(accepted)}), proto {ident.proto} (expected 1), "
                f"{ident.motor_count} motors (expected 4) (fix: connect a HERI II, or "
                "--expect-model for another model)"
            )
        self.ident = ident
        if self.o.rate > ident.max_rate_hz or self.o.state_rate > ident.max_rate_hz:
            self._bye()
            raise InputError.at(
                "--rate",
                str(self.o.rate),
                f"above the device's max rate {ident.max_rate_hz} Hz",
                f"use --rate ≤ {ident.max_rate_hz}",
            )
        try:
            check_options(self.o, ident.n_sensors)
        except InputError:
            self._bye()
            raise

    def _check_device(self) -> None:
        """Step 4: GET_STATE; latched hardware fault → exit 6 unless --clear-faults."""
        assert self.log is not None
        st = self._get_state()
        if st.faults & hsp.HARDWARE_FLAGS:
            names = ", ".join(hsp.flag_names(st.faults & hsp.HARDWARE_FLAGS))
            if not self.o.clear_faults:
                self._bye()
                raise DeviceFaultError(
                    f"the device has a latched fault ({names}); nothing moved (fix: remove "
                    "the cause, then rerun with --clear-faults)"
                )
            fr = self._command(Msg.CLEAR_FAULT, hsp.CLEAR_FAULT.pack(hsp.ALL_FLAGS))
            if fr.msg == Msg.NAK:
                detail = hsp.NAK.unpack(fr.payload)[3]
                self._bye()
                raise DeviceFaultError(
                    f"CLEAR_FAULT refused: {', '.join(hsp.flag_names(detail))} still active; nothing moved"
                )
            self.log.write("warn", text=f"cleared latched faults: {names}")
            st = self._get_state()
        elif st.faults:
            self._command(
                Msg.CLEAR_FAULT, hsp.CLEAR_FAULT.pack(st.faults & (hsp.LINK_FLAGS | hsp.WARNING_FLAGS))
            )
            self.log.write(
                "warn", text=f"cleared flags left by an earlier session: {hsp.flag_names(st.faults)}"
            )
            st = self._get_state()
        if st.mode == Mode.HOLD:
            self.log.write("warn", text="the device holds a previous grasp; it will move from there")
            self._note("warning: the hand holds a previous grasp; starting from it")
        self.baseline_faults = st.faults

    def _setup(self) -> None:
        """Step 5: limits, stream settings, ENABLE, GET_STATE."""
        assert self.plan is not None and self.log is not None
        fr = self._command(Msg.GET_LIMITS)
        if fr.msg != Msg.LIMITS:
            raise LinkError(f"GET_LIMITS answered by {hsp.msg_name(fr.msg)}")
        lim = hsp.unpack_limits(fr.payload)
        self.log.write("limits", motors=[vars(m) for m in lim])
        rows = []
        for i, m in enumerate(lim):
            lo, hi = (hsp.to_urad(x) for x in self.plan.limits[i])
            problem = None
            if lo < m.hard_min or hi > m.hard_max:
                problem = (
                    f"{hsp.MOTORS[i]} limits [{lo / 1e6}, {hi / 1e6}] rad exceed the device's hard limits "
                    f"[{m.hard_min / 1e6}, {m.hard_max / 1e6}]"
                )
            elif self.plan.caps_ma[i] > m.hard_max_current:
                problem = (
                    f"{hsp.MOTORS[i]} current cap {self.plan.caps_ma[i]} mA exceeds {m.hard_max_current} mA"
                )
            elif self.o.approach_vel * 1000 > m.hard_max_vel:
                problem = f"--approach-vel exceeds the device's max_vel {m.hard_max_vel / 1000} rad/s"
            if problem:
                self._bye()
                raise InputError.at(self.plan_name, "hand.motor_limits", problem, "plan for this device")
            rows.append(
                (
                    lo,
                    hi,
                    min(m.hard_max_vel, round(DEFAULT_MAX_VEL * 1000)),
                    min(m.hard_max_current, self.plan.max_current_ma[i]),
                )
            )
        self.max_vel = min(r[2] for r in rows) / 1000.0
        self._expect_ack(Msg.SET_LIMITS, hsp.pack_set_limits(rows))
        self._expect_ack(
            Msg.SET_STREAM,
            hsp.SET_STREAM.pack(
                self.o.state_rate, self.o.watchdog, 1 if self.o.on_link_loss == "open" else 0
            ),
        )
        self.enabled = True  # from here on every failure ends with a best-effort STOP
        self._expect_ack(Msg.ENABLE)
        self.last_told = "ENABLE (servo on, not moving)"
        self.start_state = self._get_state()

    def _build(self) -> Stream:
        """Step 6: the stream from the active reference; too long or too fast → BYE, exit 2."""
        assert self.plan is not None and self.log is not None and self.start_state is not None
        start = np.array(self.start_state.ref, float) / 1e6
        s = build_stream(
            start, self.plan.path, self.o.rate, self.o.approach_vel, self.o.approach_vel, self.plan.limits
        )
        problem = None
        if s.duration > self.o.max_duration:
            problem = f"the stream lasts {s.duration:.1f} s, above --max-duration {self.o.max_duration:g} s"
        elif s.max_speed() > self.max_vel + 1e-6:
            problem = (
                f"a reference step reaches {s.max_speed():.3f} rad/s, above max_vel {self.max_vel} rad/s"
            )
        if problem:
            self._best_effort_stop()
            self._bye()
            self.enabled = False
            raise InputError.at(
                self.plan_name, "trajectory", problem, "slow the plan or raise --max-duration"
            )
        self.log.write(
            "stream",
            samples=s.n,
            duration_s=s.duration,
            segments=dict(s.segments),
            start_ref_urad=list(self.start_state.ref),
            final_ref_urad=s.ref_urad[-1].tolist(),
        )
        return s

    def _stream(self, s: Stream) -> None:
        """Step 7: SETPOINTs on the absolute schedule t0 + k/R until a hold sample is acknowledged."""
        assert self.link is not None and self.plan is not None
        o = self.o
        caps = list(self.plan.caps_ma)
        period = 1.0 / o.rate
        gap_limit = max(5.0 / o.state_rate, 0.2)
        lag_limit = max(1, int(o.rate / 2))
        progress = _Progress(s.n, o.quiet)
        self.phase = "streaming"
        self.watchdog_armed = True
        self.state_time = time.monotonic()
        t0 = self.stream_t0 = time.monotonic()
        hold_sent_at: float | None = None
        k = 0
        try:
            while True:
                self._raise_pending()
                if self.need_mode_check:
                    self._mode_check()
                now = time.monotonic()
                due = int((now - t0) * o.rate)
                if due > k:
                    self.skips += due - k
                    k = due
                idx = min(k, s.n - 1)
                ref = s.ref_urad[idx].tolist()
                pt = int(s.plan_t_ms[idx])
                seq = self.link.next_seq()
                self.link.send(
                    Msg.SETPOINT,
                    hsp.pack_setpoint(pt, ref, caps),
                    seq=seq,
                    plan_t_ms=pt,
                    ref_urad=ref,
                    cap_ma=caps,
                )
                self.last_sent_seq = self.last_setpoint_seq = seq
                self.sent_plan_t[seq] = pt
                if len(self.sent_plan_t) > 4096:
                    self.sent_plan_t.pop(next(iter(self.sent_plan_t)))
                self.last_told = f"SETPOINT seq {seq} (plan t {pt / 1000:.3f} s)"
                if idx >= s.hold_start and self.first_hold_seq is None:
                    self.first_hold_seq = seq
                    hold_sent_at = now
                st = self.state
                if (
                    st is not None
                    and self.first_hold_seq is not None
                    and (st.ack_seq == self.first_hold_seq or hsp.newer(st.ack_seq, self.first_hold_seq))
                ):
                    # the device acknowledged the first hold setpoint
                    progress.update(s.n)
                    break
                now = time.monotonic()
                if self.link.decoder.consecutive_bad > 20:
                    raise LinkError(
                        f"the link is unreliable: {self.link.decoder.consecutive_bad} consecutive bad frames"
                    )
                if now - self.state_time > gap_limit:
                    raise LinkError(
                        f"no STATE for {(now - self.state_time) * 1000:.0f} ms (limit "
                        f"{gap_limit * 1000:.0f} ms)"
                    )
                if st is not None and ((seq - st.ack_seq) & 0xFFFF) > lag_limit:
                    raise LinkError(
                        f"the device acknowledges too slowly: {(seq - st.ack_seq) & 0xFFFF} frames "
                        f"behind (limit {lag_limit})"
                    )
                if hold_sent_at is not None and now - hold_sent_at > HOLD_ACK_S:
                    raise LinkError(
                        f"the hold segment was not acknowledged within {HOLD_ACK_S * 1000:.0f} ms"
                    )
                if k % 5 == 0:
                    progress.update(min(k, s.n))
                k += 1
                delay = t0 + k * period - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
        finally:
            self.phase = "ending"
            progress.close()

    def _mode_check(self) -> None:
        """A WRONG_MODE NAK to a SETPOINT: GET_STATE tells a reset (7) from a link fault (5)."""
        self.need_mode_check = False
        try:
            st = self._get_state()
        except LinkError:
            self._raise_pending()
            raise
        self._raise_pending()
        raise LinkError(f"the device refused SETPOINTs (WRONG_MODE, mode {Mode(st.mode).name})")

    def _finish(self) -> None:
        """Step 8: STOP (hold) or RELEASE, then BYE."""
        o = self.o
        self.phase = "ending"
        fr = self._command(Msg.STOP)
        self.watchdog_armed = False
        if fr.msg != Msg.ACK:
            raise LinkError(f"STOP refused: NAK {_nak_name(hsp.NAK.unpack(fr.payload)[2])}")
        self.stopped = True
        self.last_told = "STOP (holding the final grasp)"
        self._get_state()  # the final state for the log's end record
        if o.release_at_end:
            self._release()
            self._bye()
            self._note("the hand is open (released)")
        else:
            self._bye()
            self._note(
                f"the hand holds the grasp with its watchdog disarmed; it stays closed after eegrasp "
                f"exits (open it with: eegrasp send --release-only --port {o.port})"
            )

    def _release(self) -> None:
        """RELEASE, then wait for RELEASE_DONE or mode IDLE."""
        assert self.log is not None
        fr = self._command(Msg.GET_LIMITS)
        lim = hsp.unpack_limits(fr.payload) if fr.msg == Msg.LIMITS else None
        self.released = False
        self.phase = "releasing"
        self._expect_ack(Msg.RELEASE, hsp.RELEASE.pack(0))
        self.last_told = "RELEASE (opening to the minimum)"
        st = self.state
        dist, speed = 2.5, 1.0
        if lim is not None and st is not None:
            dist = max((st.ref[i] - lim[i].min) / 1e6 for i in range(4))
            speed = max(1e-3, min(m.max_vel for m in lim) / 1000.0)
        deadline = time.monotonic() + max(0.0, dist) / speed + 2.0
        while time.monotonic() < deadline:
            self._raise_pending()
            st = self._get_state()  # also the final state for the log's end record
            if self.released or st.mode == Mode.IDLE:
                self.released = True
                return
            time.sleep(0.05)
        raise LinkError("the release did not finish in time")

    def _release_only(self) -> None:
        """`--release-only`: HELLO, RELEASE, wait, BYE."""
        st = self._get_state()
        if st.mode == Mode.FAULT:
            raise DeviceFaultError(
                f"the device is in FAULT ({', '.join(hsp.flag_names(st.faults))}); it cannot "
                "release (its motors are relaxed or off)"
            )
        self.enabled = True  # fault checks on the STATEs from here on
        self._release()
        self._bye()
        self._note("the hand is open (released)")

    # ---------------------------------------------------------------------------- endings
    def _best_effort_stop(self) -> None:
        """STOP with retries, ignoring every failure (the link may be gone)."""
        if self.link is None or isinstance(self.link.lost, VanishedError):
            return
        try:
            fr = self._command(Msg.STOP, check=False)
            self.watchdog_armed = False
            self.stopped = fr.msg == Msg.ACK
            self.last_told = "STOP (acknowledged: holding)" if fr.msg == Msg.ACK else "STOP (refused)"
        except (EegraspError, OSError):
            self.last_told = (
                f"STOP (not acknowledged; the device watchdog holds the safe state '{self.o.on_link_loss}')"
            )

    def _stop_once(self) -> None:
        """Ctrl-C: one STOP with 100 ms for its ACK."""
        if self.link is None or isinstance(self.link.lost, VanishedError):
            return
        try:
            fr = self._command(Msg.STOP, attempts=1, timeout=0.1, check=False)
            self.stopped = fr.msg == Msg.ACK
            self.last_told = "STOP (acknowledged: holding)" if fr.msg == Msg.ACK else "STOP (refused)"
        except (EegraspError, OSError):
            self.last_told = "STOP (not acknowledged within 100 ms; the device watchdog holds the safe state)"

    def _bye(self) -> None:
        """BYE, best effort."""
        if self.link is None or isinstance(self.link.lost, VanishedError):
            return
        try:
            self._command(Msg.BYE, check=False)
        except (EegraspError, OSError):
            pass

    def _note(self, text: str) -> None:
        """One informational line on stderr (unless --quiet)."""
        assert self.log is not None
        self.log.write("note", text=text)
        if not self.o.quiet:
            sys.stderr.write(f"eegrasp: {text}\n")


def _answers(fr: hsp.Frame, msg: int, seq: int, nonce: int | None) -> bool:
    """Whether a reply frame answers the command (msg, seq)."""
    if fr.msg in (Msg.ACK, Msg.NAK):
        echoed = hsp.ACK.unpack_from(fr.payload)[:2] if fr.msg == Msg.ACK else hsp.NAK.unpack(fr.payload)[:2]
        return tuple(echoed) == (seq, msg)
    if msg == Msg.HELLO:
        if fr.msg != Msg.IDENT:
            return False
        try:
            return hsp.Ident.unpack(fr.payload).nonce == nonce
        except ValueError:
            return False
    return (msg, fr.msg) in ((Msg.GET_STATE, Msg.STATE), (Msg.GET_LIMITS, Msg.LIMITS))


def _nak_name(err: int) -> str:
    """NAK error name."""
    try:
        return NakError(err).name
    except ValueError:
        return str(err)


def _event_name(code: int) -> str:
    """EVENT code name."""
    try:
        return Event(code).name
    except ValueError:
        return str(code)


class _Progress:
    """A rich progress bar on stderr, only when stderr is a terminal and not --quiet."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.bar = None
        if quiet or not sys.stderr.isatty():
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        self.bar = Progress(
            TextColumn("send"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total}"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        self.bar.start()
        self.task = self.bar.add_task("send", total=total)

    def update(self, done: int) -> None:
        """Move the bar."""
        if self.bar is not None:
            self.bar.update(self.task, completed=done)

    def close(self) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


def run_send(opts: SendOptions) -> int:
    """Entry point used by the CLI."""
    return Session(opts).run()
