"""Fault injection through the emulator's knobs: each fault ends with its §8 exit code, a complete log,
the plan file unchanged, and the hand told STOP wherever the link still allows it."""

from __future__ import annotations

import itertools
import json
import re
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import REPO
from tests.driver_helpers import (
    FAST,
    PLAN,
    assert_complete_log,
    device_rx,
    env,
    inproc_emulator,
    read_jsonl,
    send,
    sha256,
    short_plan,
    tx,
)

pytestmark = pytest.mark.timeout(60)


@pytest.fixture
def plan(tmp_path):
    """A short plan; every fault must leave it byte-identical."""
    path = short_plan(tmp_path)
    h0 = sha256(path)
    yield path
    assert sha256(path) == h0


@pytest.fixture(autouse=True)
def fixture_unchanged():
    """The shared fixture plan is never written either."""
    h0 = sha256(PLAN)
    yield
    assert sha256(PLAN) == h0


def after(recs: list[dict], ev_text: str) -> list[dict]:
    """Records after the first warn whose text contains ev_text."""
    i = next(i for i, r in enumerate(recs) if r["ev"] == "warn" and ev_text in r["text"])
    return recs[i + 1 :]


def test_light_corruption_completes_and_counts_bad_frames(tmp_path) -> None:
    """Bit flips on ≈3.7 % of host frames and ≈7 % of device frames: the run completes (exit 0) and both
    sides count the bad frames."""
    with inproc_emulator(tmp_path, corrupt_rx=0.001, corrupt_tx=0.001, seed=3) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST)
        elog = emu.stop()
    assert r.returncode == 0, r.stderr
    recs = assert_complete_log(tmp_path / "run.jsonl", 0)
    c = recs[-1]["counters"]
    assert elog[-1]["rx_bad"] > 0 and c["device_rx_bad"] > 0
    assert c["bad_rx"] + c["device_frames_lost"] > 0


def test_one_percent_corrupted_bytes_is_an_unreliable_link(tmp_path) -> None:
    """1 % of bytes flipped both ways spoils ≈32 % of SETPOINTs and ≈52 % of STATEs: above §8's 10 %, so
    the host STOPs and exits 5 (the device's LINK detection would hold the grasp anyway)."""
    with inproc_emulator(tmp_path, corrupt_rx=0.01, corrupt_tx=0.01, seed=1) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", "--rate", "200", "--quiet")  # 2 s: whole 1 s windows
        emu.stop()
    assert r.returncode == 5, r.stderr
    recs = assert_complete_log(tmp_path / "run.jsonl", 5)
    assert "unreliable" in r.stderr or "link fault" in r.stderr
    assert tx(recs, "STOP")
    c = recs[-1]["counters"]
    assert c["bad_rx"] > 0 and c["device_rx_bad"] > 0


def test_dropped_bytes_complete(tmp_path) -> None:
    """Rare dropped bytes both ways: frames lost and counted, absolute SETPOINTs supersede them, exit 0."""
    with inproc_emulator(tmp_path, drop_rx=0.001, drop_tx=0.0005, seed=5) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST)
        elog = emu.stop()
    assert r.returncode == 0, r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 0)
    assert elog[-1]["rx_bad"] > 0
    assert elog[-1]["mode"] == "HOLD" and elog[-1]["ref_urad"] == [350000, 350000, 350000, 480000]


def test_heavy_drops_exit_5_with_stop(tmp_path) -> None:
    """1 % of device bytes dropped: over half the STATEs lost, exit 5 after a best-effort STOP."""
    with inproc_emulator(tmp_path, drop_tx=0.01, seed=2) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", "--rate", "200", "--quiet")  # 2 s: whole 1 s windows
        elog = emu.stop()
    assert r.returncode == 5, r.stderr
    recs = assert_complete_log(tmp_path / "run.jsonl", 5)
    assert tx(recs, "STOP") and device_rx(elog, "STOP")
    assert elog[-1]["mode"] == "HOLD"


def test_stall_exit_5(tmp_path, plan) -> None:
    """A device that stops reading and writing mid-stream: STATE gap, STOP attempted, exit 5."""
    with inproc_emulator(tmp_path, stall_after=0.15) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
        elog = emu.stop()
    assert r.returncode == 5, r.stderr
    recs = assert_complete_log(tmp_path / "run.jsonl", 5)
    assert "no STATE" in r.stderr and "plan t reached" in r.stderr and "last told" in r.stderr
    assert tx(recs, "STOP")
    assert any(x["ev"] == "stall" for x in elog)
    assert elog[-1]["mode"] == "HOLD"  # the device's own watchdog held the grasp


def test_reset_after_n_frames_exit_7_no_resume(tmp_path, plan) -> None:
    """A reboot mid-stream: exit 7 "hand rebooted at plan t = …", and nothing more is sent after it."""
    with inproc_emulator(tmp_path, reset_after=30) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
        elog = emu.stop()
    assert r.returncode == 7, r.stderr
    assert "hand rebooted at plan t = " in r.stderr
    t_reboot = float(re.search(r"rebooted at plan t = ([0-9.]+) s", r.stderr).group(1))
    assert 0.0 < t_reboot < 0.5  # 23 SETPOINTs at 200 Hz were applied before the reboot
    recs = assert_complete_log(tmp_path / "run.jsonl", 7)
    rest = after(recs, "rebooted")
    assert not [x for x in rest if x["ev"] == "tx" and x["msg"] in ("SETPOINT", "STOP", "ENABLE")]
    assert elog[-1]["boots"] == 2 and elog[-1]["mode"] == "IDLE"


def test_vanish_exit_5(tmp_path, plan) -> None:
    """The device disappears mid-stream: exit 5, the message says its watchdog holds the safe state."""
    with inproc_emulator(tmp_path, vanish_after=0.15) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
        elog = emu.stop()
    assert r.returncode == 5, r.stderr
    assert "vanished" in r.stderr and "watchdog" in r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 5)
    assert elog[-1]["ev"] == "exit" and elog[-1]["vanished"]


@pytest.mark.parametrize("code", ["OVERCURRENT"])
def test_injected_fault_exit_6_then_latched_then_cleared(tmp_path, plan, code) -> None:
    """An injected hardware fault: exit 6 with BYE; the next run finds it latched (exit 6, nothing moves);
    `--clear-faults` clears it (the cause is gone) and the run completes."""
    with inproc_emulator(tmp_path, fault_at=(0.1, code)) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
        assert r.returncode == 6, r.stderr
        assert code in r.stderr
        recs = assert_complete_log(tmp_path / "run.jsonl", 6)
        assert tx(recs, "BYE")
        r2 = send(emu.port, tmp_path / "run2.jsonl", *FAST, plan=plan)
        assert r2.returncode == 6 and "latched" in r2.stderr
        assert not tx(read_jsonl(tmp_path / "run2.jsonl"), "SETPOINT")
        r3 = send(emu.port, tmp_path / "run3.jsonl", *FAST, "--clear-faults", plan=plan)
        assert r3.returncode == 0, r3.stderr
        elog = emu.stop()
    assert any(x["ev"] == "event" and x["code"] == "FAULT_CLEARED" for x in elog)


def test_persistent_fault_cannot_be_cleared(tmp_path, plan) -> None:
    """`--fault-persist`: CLEAR_FAULT gets NAK FAULT_ACTIVE, so `--clear-faults` still exits 6."""
    with inproc_emulator(tmp_path, fault_at=(0.1, "ESTOP"), fault_persist=True) as emu:
        assert send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan).returncode == 6
        r = send(emu.port, tmp_path / "run2.jsonl", *FAST, "--clear-faults", plan=plan)
    assert r.returncode == 6 and "still active" in r.stderr
    assert not tx(read_jsonl(tmp_path / "run2.jsonl"), "SETPOINT")


@pytest.mark.parametrize(
    "knob, needle",
    [
        ({"model": "OTHER-HAND"}, "identity mismatch"),
        ({"motors": 3}, "identity mismatch"),
        ({"proto": 2}, "BAD_VERSION"),
        ({"silent": True}, "no valid IDENT"),
    ],
    ids=["model", "motors", "proto", "silent"],
)
def test_identity_mismatch_exit_4(tmp_path, plan, knob, needle) -> None:
    """Wrong model, motor count or protocol, or no reply at all: exit 4, no SETPOINT."""
    with inproc_emulator(tmp_path, **knob) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
        ok = (
            send(emu.port, tmp_path / "run2.jsonl", *FAST, "--expect-model", "OTHER-HAND", plan=plan)
            if "model" in knob
            else None
        )
        elog = emu.stop()
    assert r.returncode == 4, r.stderr
    assert needle in r.stderr
    assert_complete_log(tmp_path / "run.jsonl", 4)
    assert not [x for x in read_jsonl(tmp_path / "run.jsonl") if x["ev"] == "tx" and x["msg"] == "SETPOINT"]
    if ok is not None:
        assert ok.returncode == 0, ok.stderr  # --expect-model accepts that model
    else:
        assert not device_rx(elog, "SETPOINT")


def test_ctrl_c_exit_130_hand_told_stop(tmp_path) -> None:
    """SIGINT mid-stream: one STOP, exit 130, complete log; the device holds."""
    log = tmp_path / "run.jsonl"
    with inproc_emulator(tmp_path) as emu:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "eegrasp",
                "send",
                str(PLAN),
                "--port",
                emu.port,
                "--log",
                str(log),
                "--quiet",
                "--approach-vel",
                "0.05",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env(),
            cwd=REPO,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if log.exists() and '"SETPOINT"' in log.read_text():
                break
            time.sleep(0.05)
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=10)
        elog = emu.stop()
    assert proc.returncode == 130, err
    recs = assert_complete_log(log, 130)
    assert "interrupted" in err and "last told STOP" in err
    assert len(tx(recs, "STOP")) == 1
    assert device_rx(elog, "STOP") and elog[-1]["mode"] == "HOLD"


def test_watchdog_holds_when_host_dies(tmp_path) -> None:
    """A host killed mid-stream (SIGKILL, nothing sent): the device's watchdog fires and it holds."""
    log = tmp_path / "run.jsonl"
    with inproc_emulator(tmp_path) as emu:
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "eegrasp",
                "send",
                str(PLAN),
                "--port",
                emu.port,
                "--log",
                str(log),
                "--quiet",
                "--approach-vel",
                "0.05",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env(),
            cwd=REPO,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and not (log.exists() and '"SETPOINT"' in log.read_text()):
            time.sleep(0.05)
        proc.kill()
        proc.wait()
        time.sleep(0.5)
        elog = emu.stop()
    events = [x for x in elog if x["ev"] == "event"]
    assert any(e["code"] == "WATCHDOG" and e["detail"] >= 250 for e in events)
    assert elog[-1]["mode"] == "HOLD" and "WATCHDOG" in elog[-1]["faults"]


def test_approach_starts_at_the_active_reference(tmp_path, plan) -> None:
    """A hand left at 0.6 rad: the first SETPOINT is its active reference, then a smooth ramp down."""
    with inproc_emulator(tmp_path, initial=["0:0.6"]) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
    assert r.returncode == 0, r.stderr
    recs = tx(read_jsonl(tmp_path / "run.jsonl"), "SETPOINT")
    sps = [s["ref_urad"][0] for s in recs]
    assert sps[0] == 600000 and min(sps) == 50000 and sps[-1] == 120000
    down = sps[: sps.index(50000) + 1]
    assert all(b <= a for a, b in itertools.pairwise(down))
    # never faster than --approach-vel 1 rad/s, measured against plan time (samples may be skipped under load)
    for a, b in itertools.pairwise(recs):
        dt = (b["plan_t_ms"] - a["plan_t_ms"]) / 1000
        assert abs(b["ref_urad"][0] - a["ref_urad"][0]) <= 1.0e6 * dt + 1


def test_delayed_replies_complete(tmp_path, plan) -> None:
    """Every device frame 20 ms late: still within the ack-lag and STATE-gap limits, exit 0."""
    with inproc_emulator(tmp_path, delay_ms=20.0) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
    assert r.returncode == 0, r.stderr


def test_slow_line_exit_5(tmp_path, plan) -> None:
    """Device output paced to 20 kbit/s (STATE at 50 Hz needs 37 kbit/s): replies fall behind, exit 5."""
    with inproc_emulator(tmp_path, throughput=20000) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
    assert r.returncode == 5, r.stderr
    assert tx(assert_complete_log(tmp_path / "run.jsonl", 5), "STOP")


def test_eleven_sensors(tmp_path, plan) -> None:
    """A device with 11 pressure sensors (96-byte STATE) works the same."""
    with inproc_emulator(tmp_path, sensors=11) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=plan)
    assert r.returncode == 0, r.stderr
    ident = next(x for x in read_jsonl(tmp_path / "run.jsonl") if x["ev"] == "ident")
    assert ident["n_sensors"] == 11


def test_on_link_loss_open_releases(tmp_path, plan) -> None:
    """`--on-link-loss open`: when the link dies the device's watchdog opens the hand."""
    with inproc_emulator(tmp_path, stall_after=0.15) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, "--on-link-loss", "open", plan=plan)
        time.sleep(0.8)
        elog = emu.stop()
    assert r.returncode == 5, r.stderr
    modes = [x["new"] for x in elog if x["ev"] == "mode"]
    assert "RELEASING" in modes and elog[-1]["mode"] == "IDLE"


def test_wait_for_device(tmp_path, plan) -> None:
    """`--wait-for-device`: the port appears 0.5 s after send starts; send retries the open and completes."""
    link = tmp_path / "late-heri"
    log = tmp_path / "run.jsonl"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "eegrasp",
            "send",
            str(plan),
            "--port",
            str(link),
            "--log",
            str(log),
            "--wait-for-device",
            "5",
            *FAST,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(),
        cwd=REPO,
    )
    time.sleep(0.5)
    with inproc_emulator(tmp_path, link=link):
        _out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert_complete_log(log, 0)


def test_internal_error_exit_1_stops_and_logs_traceback(tmp_path, plan, monkeypatch) -> None:
    """A bug after ENABLE: exit 1, best-effort STOP, the traceback in the log's error record."""
    from eegrasp.driver import session as session_mod
    from eegrasp.driver import session_steps
    from eegrasp.errors import EegraspError

    def broken(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(session_steps, "build_stream", broken)
    log = tmp_path / "run.jsonl"
    with inproc_emulator(tmp_path) as emu:
        opts = session_mod.SendOptions(port=emu.port, plan=str(plan), log=log, quiet=True)
        with pytest.raises(EegraspError) as e:
            session_mod.Session(opts).run()
        elog = emu.stop()
    assert e.value.exit_code == 1 and "internal error" in e.value.message
    recs = assert_complete_log(log, 1)
    err = next(r for r in recs if r["ev"] == "error")
    assert "RuntimeError: boom" in err["traceback"]
    assert device_rx(elog, "STOP")


def test_plan_checks_come_before_the_port(tmp_path) -> None:
    """A plan longer than --max-duration is exit 2 even when the port does not exist (never opened)."""
    r = send(str(tmp_path / "no-such-tty"), tmp_path / "run.jsonl", "--max-duration", "0.2", "--quiet")
    assert r.returncode == 2 and "--max-duration" in r.stderr


def test_plan_trajectory_is_streamed(tmp_path) -> None:
    """A plan with a timed `trajectory`: streamed through PCHIP, ending at its last row, exit 0."""
    doc = json.loads(PLAN.read_text())
    doc["trajectory"] = {"t": [0.0, 0.1, 0.2, 0.3], "q": [[0.0] * 4, [0.05] * 4, [0.1] * 4, [0.1, 0.1, 0.1, 0.12]]}
    path = tmp_path / "plan_traj.json"
    path.write_text(json.dumps(doc))
    with inproc_emulator(tmp_path) as emu:
        r = send(emu.port, tmp_path / "run.jsonl", *FAST, plan=path)
        elog = emu.stop()
    assert r.returncode == 0, r.stderr
    sps = tx(read_jsonl(tmp_path / "run.jsonl"), "SETPOINT")
    assert sps[0]["ref_urad"] == [0, 0, 0, 0] and sps[-1]["ref_urad"] == [100000, 100000, 100000, 120000]
    assert elog[-1]["mode"] == "HOLD" and elog[-1]["ref_urad"] == [100000, 100000, 100000, 120000]
