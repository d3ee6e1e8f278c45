"""HSP/1 frame codec: the golden vectors of protocol-hsp1.md §12, payload layouts, decoder fuzzing."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.driver import frames as hsp
from eegrasp.driver.frames import Msg

pytestmark = pytest.mark.timeout(60)

HELLO_BODY = bytes.fromhex("01 01 01 00 06 00 01 01 78 56 34 12 40 8F")
HELLO_WIRE = bytes.fromhex("04 01 01 01 02 06 09 01 01 78 56 34 12 40 8F 00")
SETPOINT_BODY = bytes.fromhex(
    "01 07 2A 00 1C 00 D2 04 00 00 00 00 00 00 20 A1 07 00 D0 12 13 00 80 84 1E 00 00 00 00 00"
    " 00 00 00 00 46 1B"
)
SETPOINT_WIRE = bytes.fromhex(
    "04 01 07 2A 02 1C 03 D2 04 01 01 01 01 01 04 20 A1 07 04 D0 12 13 04 80 84 1E 01 01 01 01"
    " 01 01 01 01 03 46 1B 00"
)


def test_crc_check_value() -> None:
    """CRC-16/CCITT-FALSE check value."""
    assert hsp.crc16(b"123456789") == 0x29B1


def test_golden_hello() -> None:
    """HELLO seq 1, proto 1..1, nonce 0x12345678: body and wire bytes, both ways."""
    payload = hsp.HELLO.pack(1, 1, 0x12345678)
    assert hsp.encode_body(Msg.HELLO, 1, payload) == HELLO_BODY
    assert hsp.encode_frame(Msg.HELLO, 1, payload) == HELLO_WIRE
    assert len(HELLO_WIRE) == 16
    frames = hsp.Decoder().feed(HELLO_WIRE)
    assert frames == [hsp.Frame(1, Msg.HELLO, 1, payload)]
    assert hsp.HELLO.unpack(frames[0].payload) == (1, 1, 0x12345678)


def test_golden_setpoint() -> None:
    """SETPOINT seq 42 with refs 0/0.5/1.25/2.0 rad: µrad conversion, body, wire, decode."""
    refs = [hsp.to_urad(x) for x in (0.0, 0.5, 1.25, 2.0)]
    assert refs == [0, 500000, 1250000, 2000000]
    payload = hsp.pack_setpoint(1234, refs, [0, 0, 0, 0])
    assert hsp.encode_body(Msg.SETPOINT, 42, payload) == SETPOINT_BODY
    wire = hsp.encode_frame(Msg.SETPOINT, 42, payload)
    assert wire == SETPOINT_WIRE and len(wire) == 38
    (fr,) = hsp.Decoder().feed(wire)
    assert (fr.msg, fr.seq) == (Msg.SETPOINT, 42)
    assert hsp.unpack_setpoint(fr.payload) == (1234, tuple(refs), (0, 0, 0, 0))


def test_urad_rounds_ties_to_even() -> None:
    """round(rad·1e6) with ties to even."""
    assert hsp.to_urad(0.0000025) == 2
    assert hsp.to_urad(0.0000035) == 4
    assert hsp.to_urad(-0.5) == -500000


def test_wire_sizes_match_link_budget() -> None:
    """§10 wire sizes: SETPOINT 38 B, STATE 74 B (96 B with 11 sensors), HEARTBEAT 10 B, ACK 13 B."""
    assert hsp.wire_size(hsp.SETPOINT.size) == 38
    assert hsp.wire_size(hsp.STATE.size) == 74
    assert hsp.wire_size(hsp.STATE.size + 22) == 96
    assert hsp.wire_size(0) == 10
    assert hsp.wire_size(hsp.ACK.size) == 13
    for n in (0, 3, 64, 200, 245):
        assert hsp.wire_size(n) == len(hsp.encode_frame(0x80, 0, b"\x01" * n))
    assert hsp.wire_size(512) >= len(hsp.encode_frame(0x80, 0x0101, b"\x01" * 512)) == 524


def test_payload_sizes() -> None:
    """Payload layouts of §4 have the stated sizes."""
    assert hsp.PAYLOAD_SIZE[Msg.SET_LIMITS] == 48
    assert hsp.STATE.size == 64
    assert 4 * hsp.LIMIT_GET.size == 96
    st_ = hsp.DeviceState(7, 1000, 3, 3, 0, (1, 2, 3, 4), (5, 6, 7, 8), (-1, 0, 1, 2), (10, 20, -30, 40), 5, (9, 8))
    assert len(st_.pack()) == 64 + 4
    assert hsp.DeviceState.unpack(st_.pack()) == st_
    ident = hsp.Ident(1, (0, 1, 0), 4, 11, 0xDEADBEEF, 500, 42, "HERI-II")
    assert hsp.Ident.unpack(ident.pack()) == ident


def test_bad_frames_dropped_and_counted() -> None:
    """Wrong CRC, short body, wrong len field, unknown version: each dropped and counted."""
    good = hsp.encode_body(Msg.STOP, 5)
    bad_crc = good[:-1] + bytes([good[-1] ^ 1])
    bad_len = good[:4] + struct.pack("<H", 3) + good[6:]
    v2_head = struct.pack("<BBHH", 2, Msg.STOP, 5, 0)
    v2 = v2_head + struct.pack("<H", hsp.crc16(v2_head))
    from cobs import cobs

    dec = hsp.Decoder()
    stream = b"".join(cobs.encode(b) + b"\x00" for b in (bad_crc, b"\x01\x02", bad_len, v2))
    assert dec.feed(stream) == []
    assert dec.bad == 4 and dec.consecutive_bad == 4
    assert dec.feed(cobs.encode(good) + b"\x00")[0].seq == 5
    assert dec.consecutive_bad == 0


def test_overlong_frame_discarded_until_delimiter() -> None:
    """Anything longer than 524 B is discarded up to the next 0x00, then decoding resumes."""
    dec = hsp.Decoder()
    assert dec.feed(b"\x05" * 600) == []
    assert dec.feed(b"\x05" * 10 + b"\x00" + hsp.encode_frame(Msg.BYE, 9)) == [hsp.Frame(1, Msg.BYE, 9, b"")]
    assert dec.bad == 1


def test_largest_frame_and_trailing_01() -> None:
    """A 512-byte payload frame (524 B on the wire) decodes; a final 0x01 after a full block is accepted."""
    wire = hsp.encode_frame(0x80, 1, b"\xaa" * 512)
    assert len(wire) == 524
    assert hsp.Decoder().feed(wire)[0].payload == b"\xaa" * 512
    # a body whose last 254 bytes contain no zero ends on a full COBS block: some encoders add 0x01
    from cobs import cobs

    for k in range(1, 255):
        payload = b"\x11" * 4 + b"\x00" + bytes([k]) * 252  # len 257 = 0x0101: no zero in the header
        body = hsp.encode_body(0x80, 0x0101, payload)
        if b"\x00" not in body[-254:]:
            break
    assert len(body) == 265 and body.index(0) == 10
    enc = cobs.encode(body)
    assert enc[-255] == 0xFF
    assert hsp.Decoder().feed(enc + b"\x01\x00")[0].payload == payload


def test_empty_frames_ignored() -> None:
    """Runs of delimiters are not frames and not bad frames."""
    dec = hsp.Decoder()
    assert dec.feed(b"\x00\x00\x00") == []
    assert dec.bad == 0


def test_sequence_order() -> None:
    """a newer than b ⇔ 0 < (a − b) mod 65536 < 32768."""
    assert hsp.newer(1, 0) and hsp.newer(0, 65535) and not hsp.newer(5, 5)
    assert not hsp.newer(0, 1) and not hsp.newer(32768, 0) and hsp.newer(32767, 0)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=2000), st.lists(st.integers(1, 2000), max_size=8))
def test_fuzz_decoder_never_raises_never_yields_bad_crc(data: bytes, cuts: list[int]) -> None:
    """Arbitrary bytes, fed in arbitrary chunks: no exception, and every frame out has a valid CRC."""
    dec = hsp.Decoder()
    pos = 0
    out = []
    for c in [*sorted(cuts), len(data)]:
        out += dec.feed(data[pos:c])
        pos = max(pos, c)
    for fr in out:
        body = hsp.encode_body(fr.msg, fr.seq, fr.payload, fr.ver)
        assert hsp.crc16(body[:-2]) == struct.unpack("<H", body[-2:])[0]
        assert fr.ver == 1 and len(fr.payload) <= 512
        # the frame must literally appear in the input (the decoder does not invent frames)
        from cobs import cobs

        assert cobs.encode(body) in data


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=1500), st.integers(0, 0xFF), st.integers(0, 0xFFFF), st.binary(max_size=512))
def test_fuzz_valid_frame_after_garbage_is_recovered(
    garbage: bytes, msg: int, seq: int, payload: bytes
) -> None:
    """Whatever garbage precedes it, a valid frame after the next delimiter is decoded intact."""
    dec = hsp.Decoder()
    dec.feed(garbage)
    frames = dec.feed(b"\x00" + hsp.encode_frame(msg, seq, payload))
    assert frames and frames[-1] == hsp.Frame(1, msg, seq, payload)
