"""HSP/1 frame codec: COBS framing, CRC-16/CCITT-FALSE, message ids and payload structs.

Pure functions of bytes (protocol-hsp1.md §2–§4), shared by the host session and the emulator so
both sides speak exactly the same wire format.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass
from enum import IntEnum, IntFlag

from cobs import cobs

VERSION = 1
MAX_PAYLOAD = 512
MAX_WIRE = 524  # largest encoded frame including the 0x00 delimiter
N_MOTORS = 4
MOTORS = ("motor_finger1", "motor_finger2", "motor_finger3", "motor_thumb")
FINGERS = ("finger_1", "finger_2", "finger_3", "thumb")


class Msg(IntEnum):
    """Message ids: host→device 0x01–0x7F, device→host 0x80–0xFF."""

    HELLO = 0x01
    GET_STATE = 0x02
    GET_LIMITS = 0x03
    SET_LIMITS = 0x04
    SET_STREAM = 0x05
    ENABLE = 0x06
    SETPOINT = 0x07
    HEARTBEAT = 0x08
    STOP = 0x09
    RELEASE = 0x0A
    DISABLE = 0x0B
    CLEAR_FAULT = 0x0C
    BYE = 0x0D
    ACK = 0x80
    IDENT = 0x81
    STATE = 0x82
    LIMITS = 0x83
    EVENT = 0x8E
    NAK = 0x8F


class NakError(IntEnum):
    """NAK error codes."""

    UNKNOWN_MSG = 1
    BAD_LENGTH = 2
    BAD_VERSION = 3
    RANGE = 4
    WRONG_MODE = 5
    FAULT_ACTIVE = 6
    BUSY = 7
    RATE = 8


class Mode(IntEnum):
    """Device modes reported in STATE.mode."""

    BOOT = 0
    IDLE = 1
    ENABLED = 2
    STREAMING = 3
    HOLD = 4
    RELEASING = 5
    FAULT = 6


class Fault(IntFlag):
    """Fault flags (u16), all latched until CLEAR_FAULT."""

    WATCHDOG = 1 << 0
    LINK = 1 << 1
    OVERCURRENT = 1 << 2
    TRACKING = 1 << 3
    OVERTEMP = 1 << 4
    ENCODER = 1 << 5
    UNDERVOLTAGE = 1 << 6
    ESTOP = 1 << 7
    POSITION_LIMIT = 1 << 8
    RATE_LIMIT = 1 << 9


LINK_FLAGS = int(Fault.WATCHDOG | Fault.LINK)
HARDWARE_FLAGS = 0b1111_1100
WARNING_FLAGS = int(Fault.POSITION_LIMIT | Fault.RATE_LIMIT)
ALL_FLAGS = 0x03FF
RELAXING_FAULTS = int(Fault.OVERCURRENT | Fault.TRACKING | Fault.OVERTEMP)


class Event(IntEnum):
    """EVENT codes."""

    BOOT = 1
    FAULT_RAISED = 2
    FAULT_CLEARED = 3
    WATCHDOG = 4
    RELEASE_DONE = 5


COMMANDS = frozenset(
    {
        Msg.HELLO,
        Msg.GET_STATE,
        Msg.GET_LIMITS,
        Msg.SET_LIMITS,
        Msg.SET_STREAM,
        Msg.ENABLE,
        Msg.STOP,
        Msg.RELEASE,
        Msg.DISABLE,
        Msg.CLEAR_FAULT,
        Msg.BYE,
    }
)


def flag_names(flags: int) -> list[str]:
    """Names of the set fault bits, lowest first (unknown bits as BITn)."""
    out = []
    for bit in range(16):
        if flags & (1 << bit):
            try:
                out.append(Fault(1 << bit).name or f"BIT{bit}")
            except ValueError:
                out.append(f"BIT{bit}")
    return out


def msg_name(msg: int) -> str:
    """The name of a message id, or its hex value when unknown."""
    try:
        return Msg(msg).name
    except ValueError:
        return f"0x{msg:02X}"


# ------------------------------------------------------------------------------------- framing
def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) via the stdlib."""
    return binascii.crc_hqx(data, 0xFFFF)


def encode_body(msg: int, seq: int, payload: bytes = b"", ver: int = VERSION) -> bytes:
    """The frame body: header, payload and little-endian CRC."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} B exceeds {MAX_PAYLOAD} B")
    head = struct.pack("<BBHH", ver, msg, seq & 0xFFFF, len(payload)) + payload
    return head + struct.pack("<H", crc16(head))


def encode_frame(msg: int, seq: int, payload: bytes = b"", ver: int = VERSION) -> bytes:
    """The wire bytes of one frame: COBS(body) followed by the 0x00 delimiter."""
    return cobs.encode(encode_body(msg, seq, payload, ver)) + b"\x00"


@dataclass(frozen=True)
class Frame:
    """One good decoded frame."""

    ver: int
    msg: int
    seq: int
    payload: bytes


def decode_body(body: bytes) -> Frame | None:
    """Check and split a decoded body; None when it is bad (short, length, CRC or version)."""
    if len(body) < 8:
        return None
    ver, msg, seq, length = struct.unpack_from("<BBHH", body)
    if length != len(body) - 8 or length > MAX_PAYLOAD:
        return None
    (crc,) = struct.unpack_from("<H", body, 6 + length)
    if crc != crc16(body[: 6 + length]):
        return None
    if ver != VERSION:
        return None
    return Frame(ver, msg, seq, bytes(body[6 : 6 + length]))


def decode_wire(chunk: bytes) -> Frame | None:
    """Decode one COBS chunk (without its delimiter); None when it is bad."""
    try:
        body = cobs.decode(chunk)
    except cobs.DecodeError:
        return None
    return decode_body(body)


class Decoder:
    """Incremental stream decoder: feed bytes, get good frames; bad frames are dropped and counted."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.overflow = False
        self.good = 0
        self.bad = 0
        self.consecutive_bad = 0

    def feed(self, data: bytes) -> list[Frame]:
        """Consume bytes and return the good frames completed by them, in order."""
        out: list[Frame] = []
        start = 0
        while True:
            end = data.find(b"\x00", start)
            if end < 0:
                piece = data[start:]
                if not self.overflow:
                    self.buf += piece
                    if len(self.buf) > MAX_WIRE - 1:
                        self.overflow = True
                        self.buf.clear()
                return out
            piece = data[start:end]
            start = end + 1
            if self.overflow:
                self.overflow = False
                self._bad()
                continue
            if len(self.buf) + len(piece) > MAX_WIRE - 1:
                self.buf.clear()
                self._bad()
                continue
            chunk = bytes(self.buf) + piece
            self.buf.clear()
            if not chunk:
                continue  # empty frames are ignored
            frame = decode_wire(chunk)
            if frame is None:
                self._bad()
            else:
                self.good += 1
                self.consecutive_bad = 0
                out.append(frame)

    def _bad(self) -> None:
        """Count one bad frame."""
        self.bad += 1
        self.consecutive_bad += 1


def newer(a: int, b: int) -> bool:
    """Sequence order: a is newer than b (mod 65536)."""
    return 0 < ((a - b) & 0xFFFF) < 32768


def to_urad(rad: float) -> int:
    """Radians to integer µrad, ties to even."""
    return round(rad * 1e6)


# ------------------------------------------------------------------------------------ payloads
HELLO = struct.Struct("<BBI")
LIMIT_SET = struct.Struct("<iiHH")
SET_STREAM = struct.Struct("<HHB")
SETPOINT = struct.Struct("<I4i4H")
RELEASE = struct.Struct("<H")
CLEAR_FAULT = struct.Struct("<H")
ACK = struct.Struct("<HB")
IDENT = struct.Struct("<6BIHIB")
STATE = struct.Struct("<IIHBH4i4i4h4hHB")
LIMIT_GET = struct.Struct("<iiiiHHHH")
EVENT = struct.Struct("<BHI")
NAK = struct.Struct("<HBBH")

PAYLOAD_SIZE: dict[int, int] = {
    Msg.HELLO: HELLO.size,
    Msg.GET_STATE: 0,
    Msg.GET_LIMITS: 0,
    Msg.SET_LIMITS: 4 * LIMIT_SET.size,
    Msg.SET_STREAM: SET_STREAM.size,
    Msg.ENABLE: 0,
    Msg.SETPOINT: SETPOINT.size,
    Msg.HEARTBEAT: 0,
    Msg.STOP: 0,
    Msg.RELEASE: RELEASE.size,
    Msg.DISABLE: 0,
    Msg.CLEAR_FAULT: CLEAR_FAULT.size,
    Msg.BYE: 0,
}


@dataclass(frozen=True)
class Ident:
    """IDENT payload."""

    proto: int
    fw: tuple[int, int, int]
    motor_count: int
    n_sensors: int
    boot_id: int
    max_rate_hz: int
    nonce: int
    model: str

    def pack(self) -> bytes:
        """Payload bytes."""
        m = self.model.encode("ascii")[:32]
        return (
            IDENT.pack(
                self.proto,
                *self.fw,
                self.motor_count,
                self.n_sensors,
                self.boot_id,
                self.max_rate_hz,
                self.nonce,
                len(m),
            )
            + m
        )

    @classmethod
    def unpack(cls, p: bytes) -> Ident:
        """Parse; raises ValueError when malformed."""
        if len(p) < IDENT.size:
            raise ValueError("IDENT too short")
        proto, a, b, c, mc, ns, boot, rate, nonce, mlen = IDENT.unpack_from(p)
        if len(p) != IDENT.size + mlen or mlen > 32:
            raise ValueError("IDENT model length mismatch")
        return cls(
            proto, (a, b, c), mc, ns, boot, rate, nonce, p[IDENT.size :].decode("ascii", errors="replace")
        )


@dataclass(frozen=True)
class DeviceState:
    """STATE payload (positions and references in µrad, velocity mrad/s, current mA)."""

    boot_id: int
    tick_ms: int
    ack_seq: int
    mode: int
    faults: int
    pos: tuple[int, ...]
    ref: tuple[int, ...]
    vel: tuple[int, ...]
    cur: tuple[int, ...]
    rx_bad: int
    sensors: tuple[int, ...] = ()

    def pack(self) -> bytes:
        """Payload bytes."""
        return STATE.pack(
            self.boot_id,
            self.tick_ms,
            self.ack_seq,
            self.mode,
            self.faults,
            *self.pos,
            *self.ref,
            *self.vel,
            *self.cur,
            self.rx_bad,
            len(self.sensors),
        ) + struct.pack(f"<{len(self.sensors)}H", *self.sensors)

    @classmethod
    def unpack(cls, p: bytes) -> DeviceState:
        """Parse; raises ValueError when malformed."""
        if len(p) < STATE.size:
            raise ValueError("STATE too short")
        v = STATE.unpack_from(p)
        n = v[-1]
        if len(p) != STATE.size + 2 * n:
            raise ValueError("STATE sensor count mismatch")
        sensors = struct.unpack_from(f"<{n}H", p, STATE.size)
        return cls(
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            tuple(v[5:9]),
            tuple(v[9:13]),
            tuple(v[13:17]),
            tuple(v[17:21]),
            v[21],
            tuple(sensors),
        )


@dataclass(frozen=True)
class MotorLimits:
    """One motor's LIMITS entry (µrad, mrad/s, mA)."""

    hard_min: int
    hard_max: int
    min: int
    max: int
    hard_max_vel: int
    max_vel: int
    hard_max_current: int
    max_current: int


def pack_limits(limits: list[MotorLimits]) -> bytes:
    """LIMITS payload."""
    return b"".join(
        LIMIT_GET.pack(
            m.hard_min, m.hard_max, m.min, m.max, m.hard_max_vel, m.max_vel, m.hard_max_current, m.max_current
        )
        for m in limits
    )


def unpack_limits(p: bytes) -> list[MotorLimits]:
    """Parse a LIMITS payload; raises ValueError when malformed."""
    if len(p) != 4 * LIMIT_GET.size:
        raise ValueError("LIMITS length")
    return [MotorLimits(*LIMIT_GET.unpack_from(p, i * LIMIT_GET.size)) for i in range(4)]


def pack_set_limits(rows: list[tuple[int, int, int, int]]) -> bytes:
    """SET_LIMITS payload: per motor (min µrad, max µrad, max_vel mrad/s, max_current mA)."""
    return b"".join(LIMIT_SET.pack(*r) for r in rows)


def unpack_set_limits(p: bytes) -> list[tuple[int, int, int, int]]:
    """Parse a SET_LIMITS payload."""
    return [LIMIT_SET.unpack_from(p, i * LIMIT_SET.size) for i in range(4)]


def pack_setpoint(
    plan_t_ms: int, ref: list[int] | tuple[int, ...], cap: list[int] | tuple[int, ...]
) -> bytes:
    """SETPOINT payload."""
    return SETPOINT.pack(plan_t_ms & 0xFFFFFFFF, *ref, *cap)


def unpack_setpoint(p: bytes) -> tuple[int, tuple[int, ...], tuple[int, ...]]:
    """Parse a SETPOINT payload: (plan_t_ms, ref, cap)."""
    v = SETPOINT.unpack(p)
    return v[0], tuple(v[1:5]), tuple(v[5:9])


def wire_size(payload_len: int) -> int:
    """Largest wire size of a frame with this payload (COBS: +1 byte per started 254-byte block; 0x00)."""
    body = 8 + payload_len
    return body + 1 + body // 254 + 1
