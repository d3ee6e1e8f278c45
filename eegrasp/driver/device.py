"""The emulated HERI II device logic: HSP/1 mode rules, reply cache, watchdog, faults, motor model.

No I/O and no clock: `Device.handle(frame)` consumes one good host frame, `Device.tick()` advances
the model by 1 ms, and both queue outgoing (msg, payload) pairs in `Device.outbox`. The pty,
timing and byte-level fault injection live in `emulator.py` (protocol-hsp1.md §4, §5, §11).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from eegrasp.driver import frames as hsp
from eegrasp.driver import heri
from eegrasp.driver.frames import Event, Fault, Mode, Msg, NakError

if TYPE_CHECKING:
    import numpy as np

TAU_S = heri.TAU_S
MA_PER_RAD = heri.MA_PER_RAD  # K_p / R_M: 381.7 mA per rad of error
MAX_RATE_HZ = 500
FW = (0, 1, 0)


@dataclass
class DeviceConfig:
    """Identity, defaults and model setup of the emulated hand."""

    seed: int = 0
    proto: int = 1
    motors: int = 4
    model: str = "HERI-II-SIM"
    n_sensors: int = 0
    watchdog_ms: int = 250
    contact: dict[int, float] = field(default_factory=dict)
    initial: dict[int, float] = field(default_factory=dict)
    hard_max: tuple[float, ...] = heri.HARD_MAX
    hard_max_vel_mrad: int = heri.HARD_MAX_VEL_MRAD
    hard_max_current_ma: int = heri.HARD_MAX_CURRENT_MA
    max_current_ma: int = heri.MAX_CURRENT_MA
    reset_after: int | None = None
    fault_at: tuple[float, str] | None = None
    fault_persist: bool = False


class Device:
    """State machine and motor model of one emulated HERI II (1 kHz tick)."""

    def __init__(self, cfg: DeviceConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        self.pos = [float(cfg.initial.get(i, 0.0)) for i in range(4)]
        self.outbox: list[tuple[int, bytes]] = []
        self.log: list[dict] = []  # records for the JSONL log, drained by the emulator
        self.valid_frames = 0
        self.boots = 0
        self._boot()

    # ------------------------------------------------------------------------------ lifecycle
    def _boot(self) -> None:
        """Power-up / reboot: new boot_id, defaults, motors off, cache and sequence state lost."""
        c = self.cfg
        self.boot_id = int(self.rng.integers(1, 2**32 - 1))
        self.boots += 1
        self.tick_ms = 0
        self.seq = 0
        self.mode = Mode.BOOT
        self.faults = 0
        self.fault_cause = 0  # hardware flags whose cause is still present
        self.vel = [0.0] * 4
        self.cur = [0.0] * 4
        self.ref = list(self.pos)
        self.cmd_ref = list(self.pos)
        self.cap = [0] * 4
        self.lim_min = [0.0] * 4
        self.lim_max = list(c.hard_max)
        self.max_vel = [c.hard_max_vel_mrad / 1000.0] * 4
        self.max_current = [float(c.max_current_ma)] * 4
        self.state_rate = 0
        self.watchdog_ms = c.watchdog_ms
        self.safe_action = 0
        self.cache: tuple[int, int, int, bytes] | None = None
        self.ack_seq = 0
        self.last_host_ms = 0
        self.bad_times: deque[int] = deque()
        self.rx_bad = 0
        self.next_state_ms = 0.0
        self.nak_times: deque[int] = deque()
        self.first_setpoint_ms: int | None = None
        self.release_vel = 0.0
        self.release_done_ms: int | None = None
        self.over_ms = [0] * 4
        self.track_ms = [0] * 4
        self.fault_injected = False
        self._record("boot", boot_id=self.boot_id)

    def _record(self, ev: str, **kw: Any) -> None:
        """Queue one log record for the emulator."""
        self.log.append({"ev": ev, "tick_ms": self.tick_ms, **kw})

    def _send(self, msg: int, payload: bytes = b"") -> None:
        """Queue one outgoing frame."""
        self.outbox.append((msg, payload))

    def _event(self, code: Event, detail: int = 0) -> None:
        """Queue an EVENT."""
        self._send(Msg.EVENT, hsp.EVENT.pack(code, detail & 0xFFFF, self.boot_id))
        self._record("event", code=code.name, detail=detail)

    def _set_mode(self, mode: Mode) -> None:
        """Change mode and log it."""
        if mode != self.mode:
            self._record("mode", old=Mode(self.mode).name, new=mode.name)
            self.mode = mode

    # ------------------------------------------------------------------------------------ rx
    def bad_frame(self) -> None:
        """Count one bad host frame (link detection while STREAMING)."""
        self.rx_bad = (self.rx_bad + 1) & 0xFFFF
        if self.mode == Mode.STREAMING:
            self.bad_times.append(self.tick_ms)
            while self.bad_times and self.bad_times[0] <= self.tick_ms - 1000:
                self.bad_times.popleft()
            if len(self.bad_times) >= 20:
                self._link_fault(Fault.LINK, len(self.bad_times))

    def handle(self, fr: hsp.Frame) -> None:
        """Process one good host frame."""
        self.valid_frames += 1
        self.last_host_ms = self.tick_ms
        self._record("rx", msg=hsp.msg_name(fr.msg), seq=fr.seq)
        try:
            self._dispatch(fr)
        finally:
            if self.cfg.reset_after is not None and self.valid_frames == self.cfg.reset_after:
                self._record("reset", after_frames=self.valid_frames)
                self._boot()

    def _reply(self, fr: hsp.Frame, msg: int, payload: bytes) -> None:
        """Send a command reply and cache it (duplicates are answered from the cache)."""
        self._send(msg, payload)
        self.cache = (fr.seq, fr.msg, msg, payload)

    def _ack(self, fr: hsp.Frame) -> None:
        """ACK a command."""
        self._reply(fr, Msg.ACK, hsp.ACK.pack(fr.seq, fr.msg))

    def _nak(self, fr: hsp.Frame, err: NakError, detail: int = 0, cache: bool = True) -> None:
        """NAK a frame."""
        payload = hsp.NAK.pack(fr.seq, fr.msg, err, detail & 0xFFFF)
        self._record("nak", msg=hsp.msg_name(fr.msg), seq=fr.seq, error=err.name, detail=detail)
        if cache:
            self._reply(fr, Msg.NAK, payload)
        else:
            self._send(Msg.NAK, payload)

    def _dispatch(self, fr: hsp.Frame) -> None:
        """Apply the mode rules of §4 to one frame."""
        msg = fr.msg
        if msg < 0x01 or msg > 0x7F or msg not in hsp.PAYLOAD_SIZE:
            self._nak(fr, NakError.UNKNOWN_MSG, cache=False)
            return
        if len(fr.payload) != hsp.PAYLOAD_SIZE[msg]:
            self._nak(fr, NakError.BAD_LENGTH, cache=False)
            return
        if msg == Msg.HELLO:
            self._hello(fr)
            return
        if msg in hsp.COMMANDS and self.cache is not None and self.cache[:2] == (fr.seq, fr.msg):
            self._send(self.cache[2], self.cache[3])
            self._record("cached_reply", msg=hsp.msg_name(msg), seq=fr.seq)
            return
        m = self.mode
        if msg == Msg.SETPOINT:
            self._setpoint(fr)
        elif msg == Msg.HEARTBEAT:
            pass
        elif msg == Msg.GET_STATE:
            payload = self._state_payload()
            self._reply(fr, Msg.STATE, payload)
        elif msg == Msg.GET_LIMITS:
            self._reply(fr, Msg.LIMITS, self._limits_payload())
        elif msg in (Msg.SET_LIMITS, Msg.SET_STREAM, Msg.ENABLE):
            if m == Mode.STREAMING:
                self._nak(fr, NakError.WRONG_MODE)
            elif m == Mode.RELEASING:
                self._nak(fr, NakError.BUSY)
            elif msg == Msg.ENABLE and m == Mode.FAULT:
                self._nak(fr, NakError.FAULT_ACTIVE, self.faults & hsp.HARDWARE_FLAGS)
            elif msg == Msg.SET_LIMITS:
                self._set_limits(fr)
            elif msg == Msg.SET_STREAM:
                self._set_stream(fr)
            else:
                self._enable(fr)
        elif msg == Msg.STOP:
            if m in (Mode.ENABLED, Mode.STREAMING, Mode.RELEASING, Mode.HOLD):
                self._set_mode(Mode.HOLD)
            self._ack(fr)
        elif msg == Msg.BYE:
            if m == Mode.STREAMING:
                self._set_mode(Mode.HOLD)
            self._ack(fr)
        elif msg == Msg.RELEASE:
            if m == Mode.FAULT:
                self._nak(fr, NakError.FAULT_ACTIVE, self.faults & hsp.HARDWARE_FLAGS)
                return
            if m in (Mode.ENABLED, Mode.STREAMING, Mode.HOLD):
                (v,) = hsp.RELEASE.unpack(fr.payload)
                self.release_vel = v / 1000.0 if v else 0.0
                self.release_done_ms = None
                self._set_mode(Mode.RELEASING)
            self._ack(fr)
        elif msg == Msg.DISABLE:
            if m != Mode.FAULT:
                self._set_mode(Mode.IDLE)
            self._ack(fr)
        elif msg == Msg.CLEAR_FAULT:
            self._clear_fault(fr)

    def _hello(self, fr: hsp.Frame) -> None:
        """HELLO: always executes, clears the cache, resets the session."""
        pmin, pmax, nonce = hsp.HELLO.unpack(fr.payload)
        self.cache = None
        if self.mode == Mode.STREAMING:
            self._set_mode(Mode.HOLD)
        p = self.cfg.proto
        if not pmin <= p <= pmax:
            self._nak(fr, NakError.BAD_VERSION, p | (p << 8), cache=False)
            return
        ident = hsp.Ident(
            p, FW, self.cfg.motors, self.cfg.n_sensors, self.boot_id, MAX_RATE_HZ, nonce, self.cfg.model
        )
        self._send(Msg.IDENT, ident.pack())

    def _set_limits(self, fr: hsp.Frame) -> None:
        """SET_LIMITS: narrow the active limits; RANGE when it would widen the hard ones."""
        rows = hsp.unpack_set_limits(fr.payload)
        c = self.cfg
        for i, (lo, hi, vel, cur) in enumerate(rows):
            if (
                lo > hi
                or lo < 0
                or hi > hsp.to_urad(c.hard_max[i])
                or vel > c.hard_max_vel_mrad
                or cur > c.hard_max_current_ma
            ):
                self._nak(fr, NakError.RANGE, i)
                return
        for i, (lo, hi, vel, cur) in enumerate(rows):
            self.lim_min[i], self.lim_max[i] = lo / 1e6, hi / 1e6
            self.max_vel[i] = vel / 1000.0
            self.max_current[i] = float(cur)
        self._record("limits", rows=[list(r) for r in rows])
        self._ack(fr)

    def _set_stream(self, fr: hsp.Frame) -> None:
        """SET_STREAM: STATE rate, watchdog and safe action."""
        rate, wd, action = hsp.SET_STREAM.unpack(fr.payload)
        if rate > MAX_RATE_HZ:
            self._nak(fr, NakError.RATE, MAX_RATE_HZ)
            return
        if not 50 <= wd <= 2000 or action not in (0, 1):
            self._nak(fr, NakError.RANGE)
            return
        self.state_rate, self.watchdog_ms, self.safe_action = rate, wd, action
        self.next_state_ms = float(self.tick_ms)
        self._record("stream", state_rate=rate, watchdog_ms=wd, safe_action=action)
        self._ack(fr)

    def _enable(self, fr: hsp.Frame) -> None:
        """ENABLE: servo on; from IDLE the reference starts at the measured position."""
        if self.mode == Mode.IDLE:
            self.ref = list(self.pos)
        self.cmd_ref = list(self.ref)
        self.ack_seq = fr.seq
        self._set_mode(Mode.ENABLED)
        self._ack(fr)

    def _setpoint(self, fr: hsp.Frame) -> None:
        """SETPOINT: applied in ENABLED/STREAMING when newer than the last applied one."""
        if self.mode not in (Mode.ENABLED, Mode.STREAMING):
            while self.nak_times and self.nak_times[0] <= self.tick_ms - 1000:
                self.nak_times.popleft()
            if len(self.nak_times) < 10:
                self.nak_times.append(self.tick_ms)
                err = NakError.FAULT_ACTIVE if self.mode == Mode.FAULT else NakError.WRONG_MODE
                self._nak(fr, err, self.faults if err == NakError.FAULT_ACTIVE else self.mode, cache=False)
            return
        if not hsp.newer(fr.seq, self.ack_seq):
            self._record("setpoint_ignored", seq=fr.seq, ack_seq=self.ack_seq)
            return
        plan_t, ref, cap = hsp.unpack_setpoint(fr.payload)
        self.ack_seq = fr.seq
        target = []
        for i, r in enumerate(ref):
            x = r / 1e6
            if not self.lim_min[i] <= x <= self.lim_max[i]:
                x = min(max(x, self.lim_min[i]), self.lim_max[i])
                self._warn(Fault.POSITION_LIMIT)
            # the previous step must have been reachable at max_vel (2 ticks of arrival jitter allowed)
            if abs(self.cmd_ref[i] - self.ref[i]) > 2e-3 * self.max_vel[i] + 1e-9:
                self._warn(Fault.RATE_LIMIT)
            target.append(x)
        self.cmd_ref = target
        self.cap = list(cap)
        if self.mode == Mode.ENABLED:
            self._set_mode(Mode.STREAMING)
            if self.first_setpoint_ms is None:
                self.first_setpoint_ms = self.tick_ms
        self._record("setpoint", seq=fr.seq, plan_t_ms=plan_t, ref_urad=list(ref), cap_ma=list(cap))

    def _clear_fault(self, fr: hsp.Frame) -> None:
        """CLEAR_FAULT: clear masked flags whose cause is gone."""
        (mask,) = hsp.CLEAR_FAULT.unpack(fr.payload)
        still = self.faults & mask & self.fault_cause
        if still:
            self._nak(fr, NakError.FAULT_ACTIVE, still)
            return
        cleared = self.faults & mask
        self.faults &= ~mask
        if cleared:
            self._event(Event.FAULT_CLEARED, cleared)
        if self.mode == Mode.FAULT and not self.faults & hsp.HARDWARE_FLAGS:
            self.ref = list(self.pos)
            self._set_mode(Mode.IDLE)
        self._ack(fr)

    # --------------------------------------------------------------------------------- faults
    def _link_fault(self, flag: Fault, detail: int) -> None:
        """A link flag: latch it and run safe_action."""
        self.faults |= int(flag)
        self._event(Event.FAULT_RAISED, int(flag))
        if flag == Fault.WATCHDOG:
            self._event(Event.WATCHDOG, detail)
        if self.safe_action == 1:
            self.release_vel = 0.0
            self.release_done_ms = None
            self._set_mode(Mode.RELEASING)
        else:
            self._set_mode(Mode.HOLD)

    def raise_hardware(self, flag: int, cause: bool = False) -> None:
        """A hardware flag: latch it, go to FAULT (relaxed or motors off)."""
        new = flag & ~self.faults
        self.faults |= flag
        if cause:
            self.fault_cause |= flag
        if new:
            self._event(Event.FAULT_RAISED, new)
            self._record("fault", flags=hsp.flag_names(flag))
        self.ref = list(self.pos)
        self.cmd_ref = list(self.pos)
        self._set_mode(Mode.FAULT)

    # ---------------------------------------------------------------------------------- model
    def motors_on(self) -> bool:
        """Whether the servo runs in the current mode."""
        if self.mode in (Mode.BOOT, Mode.IDLE):
            return False
        if self.mode == Mode.FAULT:
            return not (self.faults & ~hsp.RELAXING_FAULTS & hsp.HARDWARE_FLAGS)
        return True

    def tick(self) -> None:
        """Advance the device by 1 ms: mode progress, motor model, faults, STATE emission."""
        dt = 0.001
        self.tick_ms += 1
        if self.mode == Mode.BOOT:
            self._set_mode(Mode.IDLE)
            self._event(Event.BOOT, 0)
        self._tick_faults()
        m = self.mode
        on = self.motors_on()
        releasing_done = True
        for i in range(4):
            if not self._advance_ref(i, m, on, dt):
                releasing_done = False
            if on:
                self._motor_step(i, dt)
            else:
                self.vel[i] = 0.0
                self.cur[i] = 0.0
                self.over_ms[i] = self.track_ms[i] = 0
        if on and self.mode != Mode.FAULT:
            if max(self.over_ms) > 500:
                self.raise_hardware(int(Fault.OVERCURRENT))
            elif max(self.track_ms) > 1000:
                self.raise_hardware(int(Fault.TRACKING))
        if self.mode == Mode.RELEASING:
            self._release_progress(releasing_done)
        if self.state_rate and self.tick_ms >= self.next_state_ms:
            self._send(Msg.STATE, self._state_payload())
            self.next_state_ms += 1000.0 / self.state_rate
            if self.next_state_ms < self.tick_ms:
                self.next_state_ms = self.tick_ms + 1000.0 / self.state_rate

    def _tick_faults(self) -> None:
        """The watchdog while streaming, then the injected fault once its time has come."""
        if self.mode == Mode.STREAMING and self.tick_ms - self.last_host_ms >= self.watchdog_ms:
            self._link_fault(Fault.WATCHDOG, self.tick_ms - self.last_host_ms)
        fa = self.cfg.fault_at
        if (
            fa is not None
            and not self.fault_injected
            and self.first_setpoint_ms is not None
            and self.tick_ms - self.first_setpoint_ms >= fa[0] * 1000
        ):
            self.fault_injected = True
            self.raise_hardware(int(Fault[fa[1]]), cause=self.cfg.fault_persist)

    def _advance_ref(self, i: int, m: Mode, on: bool, dt: float) -> bool:
        """Move motor i's reference for mode m (velocity-limited); False while it is still releasing."""
        if m in (Mode.ENABLED, Mode.STREAMING):
            step = self.cmd_ref[i] - self.ref[i]  # cmd_ref is already clamped to [min, max]
            lim = self.max_vel[i] * dt
            if abs(step) > lim:
                step = math.copysign(lim, step)
            self.ref[i] += step
        elif m == Mode.RELEASING:
            v = self.release_vel or self.max_vel[i]
            lo = self.lim_min[i]
            self.ref[i] = max(lo, self.ref[i] - v * dt) if self.ref[i] > lo else lo
            if self.ref[i] > lo + 1e-9 or abs(self.pos[i] - lo) > 0.01:
                return False
        elif not on:
            self.ref[i] = self.pos[i]
        return True

    def _motor_step(self, i: int, dt: float) -> None:
        """Motor i: first order towards its reference, speed capped, stopped at the contact angle."""
        err = self.ref[i] - self.pos[i]
        v = err / TAU_S
        vmax = self.cfg.hard_max_vel_mrad / 1000.0
        v = max(-vmax, min(vmax, v))
        p = self.pos[i] + v * dt
        c = self.cfg.contact.get(i)
        if c is not None and p > c >= self.pos[i] - 1e-12:
            p = c  # the object stops the finger
        self.vel[i] = (p - self.pos[i]) / dt
        self.pos[i] = p
        demand = MA_PER_RAD * (self.ref[i] - self.pos[i])
        cap = self.max_current[i]
        if self.cap[i]:
            cap = min(cap, float(self.cap[i]))
        self.cur[i] = max(-cap, min(cap, demand))
        self.over_ms[i] = self.over_ms[i] + 1 if abs(demand) > self.max_current[i] else 0
        self.track_ms[i] = self.track_ms[i] + 1 if abs(self.ref[i] - self.pos[i]) > 1.8 else 0

    def _release_progress(self, releasing_done: bool) -> None:
        """RELEASING ends (RELEASE_DONE, IDLE) once every motor has been open for 500 ms."""
        if releasing_done:
            if self.release_done_ms is None:
                self.release_done_ms = self.tick_ms
            elif self.tick_ms - self.release_done_ms >= 500:
                self._event(Event.RELEASE_DONE, 0)
                self._set_mode(Mode.IDLE)
        else:
            self.release_done_ms = None

    def _warn(self, flag: Fault) -> None:
        """Latch a warning flag (no mode change)."""
        if not self.faults & flag:
            self.faults |= int(flag)
            self._record("warning", flag=flag.name)

    # ------------------------------------------------------------------------------- payloads
    def _state_payload(self) -> bytes:
        """Current STATE payload."""
        n = self.cfg.n_sensors
        sensors: list[int] = []
        if n:
            per_finger = [3, 3, 3, n - 9] if n >= 9 else [n // 4 + (1 if i < n % 4 else 0) for i in range(4)]
            for i, k in enumerate(per_finger):
                c = self.cfg.contact.get(i)
                touching = c is not None and self.pos[i] >= c - 1e-6
                val = int(min(65535, max(0.0, self.cur[i]) * 40)) if touching else 0
                sensors.extend([val] * max(k, 0))
            sensors = sensors[:n] + [0] * (n - len(sensors[:n]))
        st = hsp.DeviceState(
            self.boot_id,
            self.tick_ms & 0xFFFFFFFF,
            self.ack_seq & 0xFFFF,
            int(self.mode),
            self.faults,
            tuple(_clip_i32(hsp.to_urad(p)) for p in self.pos),
            tuple(_clip_i32(hsp.to_urad(r)) for r in self.ref),
            tuple(_clip_i16(round(v * 1000)) for v in self.vel),
            tuple(_clip_i16(round(c)) for c in self.cur),
            self.rx_bad,
            tuple(sensors),
        )
        return st.pack()

    def _limits_payload(self) -> bytes:
        """Current LIMITS payload."""
        c = self.cfg
        rows = [
            hsp.MotorLimits(
                0,
                hsp.to_urad(c.hard_max[i]),
                hsp.to_urad(self.lim_min[i]),
                hsp.to_urad(self.lim_max[i]),
                c.hard_max_vel_mrad,
                round(self.max_vel[i] * 1000),
                c.hard_max_current_ma,
                round(self.max_current[i]),
            )
            for i in range(4)
        ]
        return hsp.pack_limits(rows)

    def snapshot(self) -> dict:
        """The state for the log's final record."""
        return {
            "mode": Mode(self.mode).name,
            "faults": hsp.flag_names(self.faults),
            "boot_id": self.boot_id,
            "pos_urad": [hsp.to_urad(p) for p in self.pos],
            "ref_urad": [hsp.to_urad(r) for r in self.ref],
            "cur_ma": [round(c) for c in self.cur],
            "rx_bad": self.rx_bad,
            "ack_seq": self.ack_seq,
        }


def _clip_i32(v: int) -> int:
    """Saturate to i32."""
    return max(-(2**31), min(2**31 - 1, v))


def _clip_i16(v: int) -> int:
    """Saturate to i16."""
    return max(-32768, min(32767, v))
