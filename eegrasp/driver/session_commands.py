"""Commands of a `send` session (send, await the matching reply, retry) and the best-effort endings."""

from __future__ import annotations

import queue
import time

from eegrasp.driver import frames as hsp
from eegrasp.driver.frames import Msg, NakError
from eegrasp.driver.link import VanishedError
from eegrasp.driver.session_base import answers, nak_name
from eegrasp.driver.session_reader import ReaderSide
from eegrasp.errors import (
    DeviceFaultError,
    EegraspError,
    HandshakeError,
    InputError,
    Interrupted,
    LinkError,
    Terminated,
)


class Commands(ReaderSide):
    """Commands and their replies (§5), and the best-effort endings (STOP, BYE)."""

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
                if answers(fr, msg, seq, self._nonce if msg == Msg.HELLO else None):
                    return fr
        return None

    def _expect_ack(self, msg: int, payload: bytes = b"", name: str | None = None) -> None:
        """Command that must be ACKed; NAKs map to the §8 exit codes."""
        fr = self._command(msg, payload)
        if fr.msg == Msg.ACK:
            return
        _seq, _m, err, detail = hsp.NAK.unpack(fr.payload)
        what = f"{name or hsp.msg_name(msg)} refused: NAK {nak_name(err)} (detail {detail})"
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

    def _get_state(self) -> hsp.DeviceState:
        """GET_STATE round trip."""
        fr = self._command(Msg.GET_STATE)
        if fr.msg != Msg.STATE:
            raise LinkError(f"GET_STATE answered by {hsp.msg_name(fr.msg)}")
        return hsp.DeviceState.unpack(fr.payload)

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
