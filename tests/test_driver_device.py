"""The emulated HERI II device logic, driven frame by frame and tick by tick (no pty, no clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eegrasp.driver import frames as hsp
from eegrasp.driver.device import MA_PER_RAD, Device, DeviceConfig
from eegrasp.driver.frames import Event, Fault, Mode, Msg, NakError

pytestmark = pytest.mark.timeout(30)


class Host:
    """A scripted host talking to one Device."""

    def __init__(self, **cfg) -> None:
        self.dev = Device(DeviceConfig(**cfg), np.random.default_rng(0))
        self.seq = 0
        self.dev.tick()  # BOOT -> IDLE
        self.dev.outbox.clear()

    def send(self, msg: int, payload: bytes = b"", seq: int | None = None) -> list[tuple[int, bytes]]:
        """Deliver one frame; return what the device queued in response."""
        if seq is None:
            self.seq += 1
            seq = self.seq
        self.dev.handle(hsp.Frame(1, msg, seq, payload))
        out = list(self.dev.outbox)
        self.dev.outbox.clear()
        return out

    def run(self, ms: int, feed: bool = True) -> list[tuple[int, bytes]]:
        """Tick the device (feeding its watchdog with a HEARTBEAT every 20 ms); return what it queued."""
        for k in range(ms):
            if feed and k % 20 == 19:
                self.seq += 1
                self.dev.handle(hsp.Frame(1, Msg.HEARTBEAT, self.seq, b""))
            self.dev.tick()
        out = list(self.dev.outbox)
        self.dev.outbox.clear()
        return out

    def state(self) -> hsp.DeviceState:
        """GET_STATE."""
        ((msg, p),) = self.send(Msg.GET_STATE)
        assert msg == Msg.STATE
        return hsp.DeviceState.unpack(p)

    def setpoint(self, refs, t_ms: int = 0, caps=(0, 0, 0, 0), seq: int | None = None):
        """SETPOINT in radians."""
        return self.send(Msg.SETPOINT, hsp.pack_setpoint(t_ms, [hsp.to_urad(r) for r in refs], caps), seq)

    def stream(self, rate: int = 50, watchdog: int = 250, safe: int = 0) -> None:
        """SET_STREAM + ENABLE, both ACKed."""
        assert self.send(Msg.SET_STREAM, hsp.SET_STREAM.pack(rate, watchdog, safe))[0][0] == Msg.ACK
        assert self.send(Msg.ENABLE)[0][0] == Msg.ACK


def nak(out) -> tuple[int, int]:
    """(error, detail) of the single NAK in out."""
    ((msg, p),) = out
    assert msg == Msg.NAK
    return hsp.NAK.unpack(p)[2:]


def events(out) -> list[tuple[int, int]]:
    """(code, detail) of the EVENTs in out."""
    return [hsp.EVENT.unpack(p)[:2] for m, p in out if m == Msg.EVENT]


def test_boot_event_and_idle() -> None:
    """Power-up: BOOT, then IDLE with EVENT BOOT carrying the boot_id."""
    dev = Device(DeviceConfig(), np.random.default_rng(0))
    assert dev.mode == Mode.BOOT
    dev.tick()
    assert dev.mode == Mode.IDLE
    ((msg, p),) = dev.outbox
    assert msg == Msg.EVENT and hsp.EVENT.unpack(p) == (Event.BOOT, 0, dev.boot_id)


def test_hello_ident_and_version_negotiation() -> None:
    """HELLO → IDENT echoing the nonce; a host without a common version gets NAK BAD_VERSION."""
    h = Host(n_sensors=11)
    ((msg, p),) = h.send(Msg.HELLO, hsp.HELLO.pack(1, 1, 0xCAFE))
    ident = hsp.Ident.unpack(p)
    assert msg == Msg.IDENT and ident.nonce == 0xCAFE and ident.model == "HERI-II-SIM"
    assert (ident.proto, ident.motor_count, ident.n_sensors) == (1, 4, 11)
    assert nak(h.send(Msg.HELLO, hsp.HELLO.pack(2, 3, 1))) == (NakError.BAD_VERSION, 1 | 1 << 8)


def test_unknown_message_and_bad_length() -> None:
    """A good frame with an unknown msg → UNKNOWN_MSG; a wrong payload length → BAD_LENGTH."""
    h = Host()
    assert nak(h.send(0x30))[0] == NakError.UNKNOWN_MSG
    assert nak(h.send(0x81))[0] == NakError.UNKNOWN_MSG
    assert nak(h.send(Msg.STOP, b"\x00"))[0] == NakError.BAD_LENGTH


def test_limits_and_stream_ranges() -> None:
    """SET_LIMITS may only narrow the hard limits (RANGE names the motor); SET_STREAM checks rate/watchdog."""
    h = Host()
    rows = [(0, 900000, 1000, 636)] * 3 + [(0, 2_100_000, 1000, 636)]
    assert nak(h.send(Msg.SET_LIMITS, hsp.pack_set_limits(rows))) == (NakError.RANGE, 3)
    rows[3] = (0, 1_300_000, 1000, 636)
    assert h.send(Msg.SET_LIMITS, hsp.pack_set_limits(rows))[0][0] == Msg.ACK
    lim = hsp.unpack_limits(h.send(Msg.GET_LIMITS)[0][1])
    assert (lim[3].hard_max, lim[3].max, lim[3].max_current, lim[3].hard_max_current) == (
        2_000_000,
        1_300_000,
        636,
        1021,
    )
    assert nak(h.send(Msg.SET_STREAM, hsp.SET_STREAM.pack(1000, 250, 0)))[0] == NakError.RATE
    assert nak(h.send(Msg.SET_STREAM, hsp.SET_STREAM.pack(50, 20, 0)))[0] == NakError.RANGE


def test_setpoint_outside_streaming_modes_is_refused_at_most_10_per_second() -> None:
    """SETPOINT in IDLE: NAK WRONG_MODE, at most 10 NAKs per second."""
    h = Host()
    naks = sum(len(h.setpoint([0.1] * 4)) for _ in range(30))
    assert naks == 10
    h.run(1001)
    assert nak(h.setpoint([0.1] * 4))[0] == NakError.WRONG_MODE


def test_duplicate_command_answered_from_cache() -> None:
    """A retried command (same seq) is answered from the cache, not executed again."""
    h = Host()
    h.stream()
    enable_seq = h.seq
    h.setpoint([0.1] * 4)
    assert h.dev.mode == Mode.STREAMING
    out = h.send(Msg.ENABLE, seq=enable_seq)  # re-executing would be NAK WRONG_MODE
    assert out[0][0] == Msg.ACK and hsp.ACK.unpack(out[0][1]) == (enable_seq, Msg.ENABLE)
    assert h.dev.mode == Mode.STREAMING
    assert nak(h.send(Msg.ENABLE))[0] == NakError.WRONG_MODE  # a new ENABLE is executed


def test_first_order_response_and_ack_seq() -> None:
    """A 0.02 rad step: after τ = 50 ms the motor has covered 1 − 1/e of it; ack_seq = newest applied seq."""
    h = Host()
    h.stream()
    enable_seq = h.seq
    assert h.state().ack_seq == enable_seq  # before any SETPOINT: the ENABLE's seq
    h.setpoint([0.02, 0.0, 0.0, 0.0])
    sp_seq = h.seq
    h.setpoint([0.5] * 4, seq=sp_seq - 1)  # older: ignored
    h.run(50)
    st = h.state()
    assert st.ack_seq == sp_seq and st.mode == Mode.STREAMING
    assert st.ref[0] == 20000 and st.ref[1] == 0
    # the ref reaches 0.02 within the first 20 ticks (1 mrad/ms) and then the lag decays with τ
    assert abs(st.pos[0] / 1e6 - 0.02 * (1 - math.exp(-1))) < 0.002


def test_clamp_and_rate_limit_warnings() -> None:
    """A reference above max is clamped (POSITION_LIMIT); a too fast step is limited (RATE_LIMIT)."""
    h = Host()
    rows = [(0, 900000, 1000, 636)] * 4
    h.send(Msg.SET_LIMITS, hsp.pack_set_limits(rows))
    h.stream()
    h.setpoint([1.5, 0.0, 0.0, 0.0])
    h.run(10)
    st = h.state()
    assert st.faults & Fault.POSITION_LIMIT and st.ref[0] == 10000  # 10 ms at 1 rad/s
    h.setpoint([0.9, 0.0, 0.0, 0.0])
    assert h.dev.faults & Fault.RATE_LIMIT and h.dev.mode == Mode.STREAMING  # warnings change no mode
    h.run(1000)
    assert h.state().ref[0] == 900000


def test_contact_stops_motor_and_current_is_proportional_to_depth() -> None:
    """With a contact angle c the position stops at c; current = 381.7 mA/rad · (ref − c), capped."""
    h = Host(contact={1: 0.2})
    h.stream()
    h.setpoint([0.0, 0.3, 0.0, 0.0])
    h.run(600)
    st = h.state()
    assert st.pos[1] == 200000 and st.ref[1] == 300000
    assert abs(st.cur[1] - MA_PER_RAD * 0.1) <= 1
    h.setpoint([0.0, 0.3, 0.0, 0.0], caps=(0, 20, 0, 0))
    h.run(5)
    assert h.state().cur[1] == 20


def test_sensors_report_contact_force() -> None:
    """11 sensors: STATE is 64 + 22 B; only the touching finger's channels report counts."""
    h = Host(n_sensors=11, contact={3: 0.1})
    h.stream()
    h.setpoint([0.0, 0.0, 0.0, 0.3])
    h.run(500)
    st = h.state()
    assert len(st.sensors) == 11 and st.sensors[:9] == (0,) * 9 and all(s > 0 for s in st.sensors[9:])


@pytest.mark.parametrize("safe, mode", [(0, Mode.HOLD), (1, Mode.RELEASING)])
def test_watchdog_runs_safe_action(safe, mode) -> None:
    """No host frame for watchdog_ms while STREAMING: WATCHDOG latched, EVENTs, safe action."""
    h = Host()
    h.stream(watchdog=100, safe=safe)
    h.setpoint([0.2] * 4)
    out = h.run(99, feed=False)
    assert h.dev.mode == Mode.STREAMING and not events(out)
    out = h.run(1, feed=False)
    assert h.dev.mode == mode and h.dev.faults & Fault.WATCHDOG
    assert (Event.FAULT_RAISED, int(Fault.WATCHDOG)) in events(out) and (Event.WATCHDOG, 100) in events(out)
    if safe:
        out = h.run(2000)
        assert h.dev.mode == Mode.IDLE and (Event.RELEASE_DONE, 0) in events(out)


def test_link_detection_holds() -> None:
    """≥ 20 bad host frames within 1 s while STREAMING: LINK latched, HOLD with the last reference."""
    h = Host()
    h.stream()
    h.setpoint([0.2] * 4)
    h.run(300)
    for _ in range(19):
        h.dev.bad_frame()
        h.run(10)
    assert h.dev.mode == Mode.STREAMING
    h.dev.bad_frame()
    assert h.dev.mode == Mode.HOLD and h.dev.faults & Fault.LINK
    h.run(500)
    assert h.state().ref == (200000,) * 4  # frozen reference: the grasp is kept


def test_stop_holds_then_release_then_idle() -> None:
    """STOP → HOLD (frozen ref, watchdog off); RELEASE → ramp to min, 0.5 s settle, RELEASE_DONE → IDLE."""
    h = Host()
    h.stream(watchdog=100)
    h.setpoint([0.3] * 4)
    h.run(400)
    assert h.send(Msg.STOP)[0][0] == Msg.ACK and h.dev.mode == Mode.HOLD
    h.run(1000, feed=False)  # no watchdog in HOLD
    assert h.dev.mode == Mode.HOLD and not h.dev.faults & Fault.WATCHDOG
    assert h.send(Msg.RELEASE, hsp.RELEASE.pack(500))[0][0] == Msg.ACK and h.dev.mode == Mode.RELEASING
    assert nak(h.send(Msg.ENABLE))[0] == NakError.BUSY
    out = h.run(600)  # 0.3 rad at 0.5 rad/s
    assert h.dev.mode == Mode.RELEASING
    out += h.run(1000)
    assert h.dev.mode == Mode.IDLE and (Event.RELEASE_DONE, 0) in events(out)
    assert abs(h.dev.pos[0]) < 0.01


def test_overcurrent_relaxes_and_clear_fault() -> None:
    """Demand above max_current for > 500 ms → OVERCURRENT, FAULT with ref := measured; CLEAR_FAULT → IDLE."""
    h = Host(contact={0: 0.05})
    h.stream()
    h.setpoint([1.8, 0.0, 0.0, 0.0])  # 1.75 rad past contact: 668 mA > 636 mA
    out = h.run(2400)
    assert h.dev.mode == Mode.FAULT and h.dev.faults & Fault.OVERCURRENT
    assert (Event.FAULT_RAISED, int(Fault.OVERCURRENT)) in events(out)
    st = h.state()
    assert st.ref[0] == st.pos[0]  # force relaxes
    assert nak(h.setpoint([0.1] * 4))[0] == NakError.FAULT_ACTIVE
    assert nak(h.send(Msg.ENABLE))[0] == NakError.FAULT_ACTIVE
    out = h.send(Msg.CLEAR_FAULT, hsp.CLEAR_FAULT.pack(hsp.ALL_FLAGS))
    assert out[-1][0] == Msg.ACK and h.dev.mode == Mode.IDLE and h.dev.faults == 0


def test_persistent_fault_refuses_clear() -> None:
    """An injected fault whose cause stays: CLEAR_FAULT → NAK FAULT_ACTIVE naming the flag; motors off."""
    h = Host(fault_at=(0.05, "ESTOP"), fault_persist=True)
    h.stream()
    h.setpoint([0.2] * 4)
    h.run(60)
    assert h.dev.mode == Mode.FAULT and not h.dev.motors_on()
    assert nak(h.send(Msg.CLEAR_FAULT, hsp.CLEAR_FAULT.pack(hsp.ALL_FLAGS))) == (
        NakError.FAULT_ACTIVE,
        int(Fault.ESTOP),
    )


def test_reset_after_n_frames() -> None:
    """After N valid host frames the device reboots: new boot_id, IDLE, EVENT BOOT, seq and cache lost."""
    h = Host(reset_after=4)
    boot0 = h.dev.boot_id
    h.stream()  # frames 1, 2
    h.setpoint([0.1] * 4)  # 3
    h.setpoint([0.1] * 4)  # 4: reboot
    assert h.dev.boot_id != boot0 and h.dev.mode == Mode.BOOT and h.dev.seq == 0
    out = h.run(1)
    assert h.dev.mode == Mode.IDLE and (Event.BOOT, 0) in events(out)


def test_initial_position_and_enable_without_jump() -> None:
    """`--initial`: ENABLE takes ref := measured, so nothing moves before a SETPOINT."""
    h = Host(initial={2: 0.4})
    h.stream()
    h.run(200)
    st = h.state()
    assert st.pos[2] == 400000 and st.ref[2] == 400000 and st.mode == Mode.ENABLED


def test_seeded_determinism() -> None:
    """Same --seed, same boot_id and the same injected byte faults; another seed differs."""
    from eegrasp.driver.emulator import Emulator, EmulatorConfig

    def run(seed: int):
        emu = Emulator(EmulatorConfig(device=DeviceConfig(seed=seed), corrupt_rx=0.05, drop_rx=0.05))
        data = bytes(range(256)) * 8
        return emu.device.boot_id, emu._mangle(data, 0.05, 0.05)

    assert run(7) == run(7)
    assert run(7) != run(8)
    boot, mangled = run(7)
    assert 0.9 * 2048 < len(mangled) < 2048  # ≈5 % of the bytes dropped
