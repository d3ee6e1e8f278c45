"""The `eegrasp send` host session (protocol-hsp1.md §6–§9): validate, handshake, set up, stream, end.

Every run writes a complete JSONL log (its `end` record in a `finally`), ends the hand in a safe
state where the link allows (STOP = hold, or RELEASE), and maps the first failure to the exit
codes of §8 through the `eegrasp.errors` classes.
"""

from __future__ import annotations

import hashlib
import signal
import threading
import time
import traceback
from types import FrameType

from eegrasp import __version__
from eegrasp.driver import frames as hsp
from eegrasp.driver.frames import Mode
from eegrasp.driver.link import Link
from eegrasp.driver.plan_input import read_plan_bytes, validate_plan
from eegrasp.driver.runlog import RunLog, default_log_path
from eegrasp.driver.send_options import DEFAULT_MAX_VEL, SendOptions, check_options
from eegrasp.driver.session_steps import Steps
from eegrasp.driver.stream import plan_duration
from eegrasp.errors import (
    DeviceFaultError,
    DeviceResetError,
    EegraspError,
    InputError,
    Interrupted,
)

__all__ = ["DEFAULT_MAX_VEL", "SendOptions", "Session", "check_options", "run_send"]


class Session(Steps):
    """One run of `eegrasp send` (or `--release-only`): the layers are
    SessionBase (state) → ReaderSide (§9) → Commands (§5) → Steps (§6) → Session (top level, the run)."""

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


def run_send(opts: SendOptions) -> int:
    """Entry point used by the CLI."""
    return Session(opts).run()
