"""End to end: `eegrasp send` against `eegrasp emulate` in subprocesses, on pseudo-terminals."""

from __future__ import annotations

import itertools

import pytest

from eegrasp.driver.device import MA_PER_RAD
from tests.driver_helpers import (
    FAST,
    PLAN,
    assert_complete_log,
    device_rx,
    emulator,
    inproc_emulator,
    read_jsonl,
    send,
    sha256,
    tx,
)

pytestmark = pytest.mark.timeout(60)

FINAL = [0.35, 0.35, 0.35, 0.48]
CONTACT = [0.3, 0.3, 0.3, 0.4]


def test_full_plan_holds_at_planned_references_then_release_only(tmp_path) -> None:
    """Default rate and approach speed: exit 0, complete log, device holds refs = motors.final, stopped at
    the contact angles with current ∝ the depth beyond contact; `--release-only` then opens the hand."""
    h0 = sha256(PLAN)
    with emulator(tmp_path, "--contact-plan", str(PLAN)) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", "--quiet")
        assert r.returncode == 0, r.stderr
        assert r.stdout == ""
        recs = assert_complete_log(tmp_path / "run.jsonl", 0)
        kinds = {r["ev"] for r in recs}
        assert {"start", "plan", "ident", "limits", "stream", "tx", "rx", "end"} <= kinds
        start = recs[0]
        assert start["rate_hz"] == 100 and start["watchdog_ms"] == 250 and start["end_action"] == "hold"
        assert start["plan_sha256"] == h0 and start["plan"] == str(PLAN)
        sps = tx(recs, "SETPOINT")
        assert sps[-1]["ref_urad"] == [350000, 350000, 350000, 480000]
        limits = [900000] * 3 + [1300000]
        assert all(0 <= v <= hi for s in sps for v, hi in zip(s["ref_urad"], limits, strict=True))
        # never overshoots: each motor's references rise monotonically to the final value
        for i in range(4):
            seq = [s["ref_urad"][i] for s in sps]
            assert all(b >= a for a, b in itertools.pairwise(seq))
        assert tx(recs, "STOP") and tx(recs, "BYE")
        end = recs[-1]
        assert end["device_mode"] == "HOLD" and end["outcome"] == "ok"
        assert end["last_acked_seq"] is not None and end["counters"]["bad_rx"] == 0
        assert "holds the grasp" in r.stderr or r.stderr == ""
        # the hand itself: inspect the emulator after a short settle
        r2 = send(emu.port, tmp_path / "rel.jsonl", "--quiet", "--release-only", plan="")
        assert r2.returncode == 0, r2.stderr
        elog = emu.stop()
    held = [x for x in elog if x["ev"] == "tx" and x["msg"] == "STATE" and x["mode"] == "HOLD"]
    assert held, "the device never reported HOLD"
    last_hold = held[-1]
    assert last_hold["ref_urad"] == [350000, 350000, 350000, 480000]
    for i in range(4):
        assert abs(last_hold["pos_urad"][i] - CONTACT[i] * 1e6) <= 2000  # stopped at the object
    end = elog[-1]
    assert end["ev"] == "exit" and end["mode"] == "IDLE"
    assert all(abs(p) <= 10000 for p in end["pos_urad"])  # released to the minimum (0 rad)
    assert sha256(PLAN) == h0


def test_stdin_plan_current_matches_depth(tmp_path) -> None:
    """`send -` reads the plan from stdin; beyond contact the current is 381.7 mA/rad · depth."""
    with inproc_emulator(tmp_path, contact_plan=PLAN) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan="-", input=PLAN.read_text())
        assert r.returncode == 0, r.stderr
        recs = assert_complete_log(tmp_path / "run.jsonl", 0)
        assert recs[0]["plan"] == "<stdin>"
        final_state = [x for x in recs if x["ev"] == "rx" and x["msg"] == "STATE"][-1]
        # a second send finds the hand holding: accepted with a warning, it moves on from there
        r2 = send(emu.port, tmp_path / "run2.jsonl", *FAST)
        assert r2.returncode == 0, r2.stderr
        warns = [x["text"] for x in read_jsonl(tmp_path / "run2.jsonl") if x["ev"] == "warn"]
        assert any("holds a previous grasp" in w for w in warns)
    assert final_state["mode"] == "HOLD"
    for i in range(4):
        expected = MA_PER_RAD * (FINAL[i] - CONTACT[i])  # 19.1 mA fingers, 30.5 mA thumb
        assert abs(final_state["cur_ma"][i] - expected) <= 2.0


def test_release_at_end_opens_the_hand(tmp_path) -> None:
    """`--release-at-end`: RELEASE after the hold is acknowledged, wait for RELEASE_DONE/IDLE, exit 0."""
    with inproc_emulator(tmp_path) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, "--release-at-end")
        assert r.returncode == 0, r.stderr
        recs = assert_complete_log(tmp_path / "run.jsonl", 0)
        assert tx(recs, "RELEASE") and recs[-1]["device_mode"] == "IDLE"
        elog = emu.stop()
    assert elog[-1]["mode"] == "IDLE" and all(abs(p) <= 10000 for p in elog[-1]["pos_urad"])


@pytest.mark.parametrize(
    "plan_text, what",
    [
        (
            lambda d: d.update(status="no_grasp", reason="thumb reaches no contact region", contacts=[]),
            "no_grasp",
        ),
        (lambda d: d["motors"].update(final=[0.35, 0.35, 0.35, 1.5]), "outside its limits"),
        (
            lambda d: d["hand"].update(
                motors=["motor_thumb", "motor_finger1", "motor_finger2", "motor_finger3"]
            ),
            "motor order",
        ),
        (lambda d: d.update(schema="eegrasp/plan@2"), "schema"),
    ],
    ids=["no_grasp", "limits", "order", "schema"],
)
def test_bad_plan_exit_2_nothing_sent(tmp_path, plan_text, what) -> None:
    """A bad or no_grasp plan: exit 2, the port is never opened (the emulator sees no frame at all)."""
    import json

    doc = json.loads(PLAN.read_text())
    plan_text(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    h0 = sha256(bad)
    with inproc_emulator(tmp_path) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=bad)
        elog = emu.stop()
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("eegrasp: error: ") and len(r.stderr.strip().splitlines()) == 1
    assert str(bad) in r.stderr and "Traceback" not in r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 2)
    assert not device_rx(elog, "SETPOINT") and not device_rx(elog, "HELLO")
    assert sha256(bad) == h0


def test_existing_log_is_never_overwritten(tmp_path) -> None:
    """The run log is exclusive-create: an existing file gives exit 2 and stays untouched."""
    log = tmp_path / "run.jsonl"
    log.write_text("keep\n")
    r = send("/dev/null", log, *FAST)
    assert r.returncode == 2 and "never overwritten" in r.stderr
    assert log.read_text() == "keep\n"


def test_nonexistent_port_exit_3(tmp_path) -> None:
    """A port that does not exist: exit 3, complete log, nothing else."""
    r = send(str(tmp_path / "no-such-tty"), tmp_path / "run.jsonl", *FAST)
    assert r.returncode == 3, r.stderr
    assert "cannot open" in r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 3)


def test_busy_port_exit_3(tmp_path) -> None:
    """A port another program holds (exclusive open): exit 3."""
    import serial

    with inproc_emulator(tmp_path) as emu:
        holder = serial.Serial(emu.port, exclusive=True)
        try:
            r = send(emu.port, tmp_path / "run.jsonl", *FAST)
        finally:
            holder.close()
    assert r.returncode == 3, r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 3)


def test_link_symlink(tmp_path) -> None:
    """`emulate --link PATH` makes PATH a symlink to the pty, usable as --port."""
    link = tmp_path / "heri"
    with emulator(tmp_path, "--link", str(link)) as emu:
        assert link.is_symlink() and str(link.resolve()) == emu.port
        r = send(str(link), tmp_path / "run.jsonl", *FAST)
        assert r.returncode == 0, r.stderr
    assert not link.exists()


def test_log_records_every_setpoint_and_state(tmp_path) -> None:
    """Every SETPOINT the device received is in the host log with the same seq and refs."""
    with inproc_emulator(tmp_path) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST)
        assert r.returncode == 0, r.stderr
        elog = emu.stop()
    recs = read_jsonl(tmp_path / "run.jsonl")
    host = {s["seq"]: s["ref_urad"] for s in tx(recs, "SETPOINT")}
    dev = [x for x in elog if x["ev"] == "setpoint"]
    assert len(dev) == len(host) and all(host[d["seq"]] == d["ref_urad"] for d in dev)
    states_sent = [x["seq"] for x in elog if x["ev"] == "tx" and x["msg"] == "STATE"]
    states_logged = {x["seq"] for x in recs if x["ev"] == "rx" and x["msg"] == "STATE"}
    assert states_logged and states_logged <= set(states_sent)
