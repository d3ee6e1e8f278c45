"""The reader side of a `send` session: frames, STATE checks, loss windows, device events (§9)."""

from __future__ import annotations

import bisect

from eegrasp.driver import frames as hsp
from eegrasp.driver.frames import Event, Mode, Msg, NakError
from eegrasp.driver.session_base import SessionBase, event_name, nak_name
from eegrasp.errors import (
    DeviceFaultError,
    DeviceResetError,
    LinkError,
)


class ReaderSide(SessionBase):
    """Reader-thread side (§9): every frame from the device, STATE checks, loss windows, events."""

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
            st = hsp.DeviceState.unpack(fr.payload)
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
            self.log.write("rx", msg="EVENT", seq=fr.seq, code=event_name(code), detail=detail, boot_id=boot)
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
                error=nak_name(err),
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

    def _check_state(self, st: hsp.DeviceState, t: float, lost: int) -> None:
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
                    f"the device detected a link fault ({event_name(code)}) and ran its safe "
                    f"action ({self.o.on_link_loss})"
                )
            )
        elif code == Event.RELEASE_DONE:
            self.released = True
