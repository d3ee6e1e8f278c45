"""`send` under signals and bad numeric options: SIGTERM stops the hand and closes the log (exit 143);
NaN/zero rates and waits are usage errors before any log is created; default log names never collide."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import REPO, run_cli, sigint_default
from tests.driver_helpers import PLAN, assert_complete_log, device_rx, env, inproc_emulator, tx

pytestmark = pytest.mark.timeout(60)


def test_sigterm_tells_stop_closes_log_exit_143(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    with inproc_emulator(tmp_path) as emu:
        proc = subprocess.Popen(
            [sys.executable, "-m", "eegrasp", "send", str(PLAN), "--port", emu.port, "--log", str(log), "--quiet",
             "--approach-vel", "0.05"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(), cwd=REPO,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if log.exists() and '"SETPOINT"' in log.read_text():
                break
            time.sleep(0.05)
        time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=10)
        elog = emu.stop()
    assert proc.returncode == 143, err
    recs = assert_complete_log(log, 143)  # the `end` record is there
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "terminated (SIGTERM)" in lines[0] and "last told STOP" in lines[0], err
    assert len(tx(recs, "STOP")) == 1
    assert device_rx(elog, "STOP") and elog[-1]["mode"] == "HOLD"


@pytest.mark.parametrize(("option", "value"), [("--rate", "0"), ("--rate", "nan"), ("--wait-for-device", "nan"),
                                               ("--wait-for-device", "inf"), ("--wait-for-device", "-1")])
def test_bad_numbers_are_usage_errors_without_a_log(tmp_path: Path, option: str, value: str) -> None:
    r = run_cli("send", str(PLAN), "--port", str(tmp_path / "noport"), option, value, cwd=tmp_path, timeout=30)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.splitlines()) == 1 and option in r.stderr and r.stdout == ""
    assert list(tmp_path.iterdir()) == []  # no run log for a usage error


def test_default_log_names_differ_between_processes(tmp_path: Path) -> None:
    code = "from eegrasp.driver.runlog import default_log_path; print(default_log_path())"
    names = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env(),
                            cwd=tmp_path).stdout.strip() for _ in range(3)}
    assert len(names) == 3 and all(n.startswith("eegrasp-send-") and n.endswith(".jsonl") for n in names)


def test_ctrl_c_in_any_command_is_one_line_exit_130(tmp_path: Path) -> None:
    """Ctrl-C during a long `extract`: exit 130 with one line, nothing on stdout, no output file."""
    out = tmp_path / "p.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "eegrasp", "extract", str(REPO / "profiles" / "heri_ii.yaml"), "--quiet", "-o", str(out),
         "--samples-tight", "200000", "--samples-loose", "200000", "--samples-multi", "200000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(), cwd=tmp_path, preexec_fn=sigint_default,
    )
    time.sleep(2.5)  # inside the hand loading or the sampling
    proc.send_signal(signal.SIGINT)
    stdout, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert err.splitlines() == ["eegrasp: interrupted"] and stdout == ""
    assert not out.exists()
