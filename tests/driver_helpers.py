"""Helpers for the driver end-to-end tests: an `eegrasp emulate` subprocess and JSONL log readers."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from tests.conftest import REPO, run_cli

PLAN = REPO / "tests" / "data" / "plan_heri_ok.json"
FAST = ("--rate", "200", "--approach-vel", "1.0", "--quiet")


def env() -> dict[str, str]:
    """Environment that imports this worktree's eegrasp."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    return e


def read_jsonl(path: Path) -> list[dict]:
    """All records of a JSONL log."""
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def sha256(path: Path) -> str:
    """Hash of a file."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass
class Emu:
    """A running emulator subprocess."""

    port: str
    log: Path
    proc: subprocess.Popen

    def records(self) -> list[dict]:
        """Its log so far."""
        return read_jsonl(self.log)

    def stop(self) -> list[dict]:
        """Terminate it (if still running) and return its complete log."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        return self.records()


@contextmanager
def emulator(tmp_path: Path, *args: str, name: str = "emu") -> Iterator[Emu]:
    """Start `eegrasp emulate --log ... ARGS`, wait for its PORT line, stop it afterwards."""
    log = tmp_path / f"{name}.jsonl"
    proc = subprocess.Popen(
        [sys.executable, "-m", "eegrasp", "emulate", "--quiet", "--log", str(log), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(),
        cwd=REPO,
    )
    line = proc.stdout.readline() if proc.stdout else ""
    if not line.startswith("PORT "):
        proc.kill()
        raise RuntimeError(f"emulator did not start: {line!r} {proc.stderr.read() if proc.stderr else ''}")
    emu = Emu(line.split(None, 1)[1].strip(), log, proc)
    try:
        yield emu
    finally:
        emu.stop()


SHORT_MOTORS = {
    "pregrasp": [0.05, 0.05, 0.05, 0.06],
    "grasp": [0.1, 0.1, 0.1, 0.12],
    "final": [0.12, 0.12, 0.12, 0.15],
}


def short_plan(tmp_path: Path) -> Path:
    """The fixture plan with small motions (≈0.35 s at 1 rad/s), for quick fault runs."""
    doc = json.loads(PLAN.read_text())
    doc["motors"].update(SHORT_MOTORS)
    for i, c in enumerate(doc["contacts"]):
        c["motors_at_contact"] = [SHORT_MOTORS["grasp"][i] if j == i else 0.0 for j in range(4)]
    path = tmp_path / "plan_short.json"
    path.write_text(json.dumps(doc, indent=1))
    return path


@dataclass
class InEmu:
    """An emulator serving from a thread of the test process."""

    port: str
    log: Path
    emu: object

    def records(self) -> list[dict]:
        """Its log so far."""
        return read_jsonl(self.log)

    def stop(self) -> list[dict]:
        """Stop it and return its complete log."""
        self.emu.stop()
        return self.records()


@contextmanager
def inproc_emulator(tmp_path: Path, name: str = "emu", **knobs) -> Iterator[InEmu]:
    """An in-process emulator with `eegrasp emulate` knobs given as keyword arguments."""
    from eegrasp.driver.emulator import Emulator, EmulatorConfig

    opts = dict(
        link=None,
        log=tmp_path / f"{name}.jsonl",
        seed=0,
        contact=[],
        contact_plan=None,
        initial=[],
        sensors=0,
        watchdog_ms=250,
        drop_rx=0.0,
        drop_tx=0.0,
        corrupt_rx=0.0,
        corrupt_tx=0.0,
        delay_ms=0.0,
        throughput=None,
        stall_after=None,
        reset_after=None,
        vanish_after=None,
        fault_at=None,
        fault_persist=False,
        proto=1,
        motors=4,
        model="HERI-II-SIM",
        silent=False,
        quiet=True,
    )
    opts.update(knobs)
    emu = Emulator(EmulatorConfig.from_cli(**opts))
    port = emu.start()
    h = InEmu(port, opts["log"], emu)
    try:
        yield h
    finally:
        emu.stop()


def send(port: str, log: Path, *args: str, plan: Path | str = PLAN, input: str | None = None):
    """Run `eegrasp send PLAN --port PORT --log LOG ARGS` and return the CompletedProcess."""
    return run_cli("send", str(plan), "--port", port, "--log", str(log), *args, input=input, timeout=30)


def assert_complete_log(path: Path, code: int) -> list[dict]:
    """The run log starts with `start`, ends with `end` carrying the exit code; every line has ts and ev."""
    recs = read_jsonl(path)
    assert recs[0]["ev"] == "start" and recs[-1]["ev"] == "end", (recs[0], recs[-1])
    assert recs[-1]["exit_code"] == code
    assert all("ts" in r and "ev" in r for r in recs)
    ts = [r["ts"] for r in recs]
    assert ts == sorted(ts)
    if code != 0:
        assert any(r["ev"] == "error" and r["exit_code"] == code for r in recs)
    return recs


def tx(recs: list[dict], msg: str) -> list[dict]:
    """Host frames of one message type."""
    return [r for r in recs if r["ev"] == "tx" and r["msg"] == msg]


def device_rx(recs: list[dict], msg: str) -> list[dict]:
    """Host frames the emulator received, of one type."""
    return [r for r in recs if r["ev"] == "rx" and r["msg"] == msg]
