"""The whole pipeline: `eegrasp plan … | eegrasp send - --port …` against the emulated HERI II."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import OBJECTS, PROFILES, REPO
from tests.driver_helpers import FAST, assert_complete_log, device_rx, inproc_emulator, tx

pytestmark = pytest.mark.timeout(120)


def test_plan_piped_into_send_moves_the_hand_to_the_plan(tmp_path) -> None:
    """A real plan for the paper's object 01, piped through a shell pipe into `send -`: exit 0, and the
    hand holds exactly the plan's final motor references, stopped at the planned contact angles."""
    plan_path = tmp_path / "plan.json"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with inproc_emulator(tmp_path) as emu:
        cmd = (f"{sys.executable} -m eegrasp plan {PROFILES / 'heri_ii.yaml'} {OBJECTS / 'object01.yaml'}"
               f" | tee {plan_path} | {sys.executable} -m eegrasp send - --port {emu.port}"
               f" --log {tmp_path / 'run.jsonl'} {' '.join(FAST)}")
        r = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True, env=env,
                           cwd=REPO, timeout=100)
        assert r.returncode == 0, r.stderr
        assert r.stdout == ""
        elog = emu.stop()
    assert device_rx(elog, "SETPOINT"), "the emulator received the stream"
    plan = json.loads(plan_path.read_text())
    assert plan["status"] == "ok" and plan["force_closure"]["holds"] is True
    recs = assert_complete_log(tmp_path / "run.jsonl", 0)
    final_urad = [round(v * 1e6) for v in plan["motors"]["final"]]
    assert tx(recs, "SETPOINT")[-1]["ref_urad"] == final_urad
    assert recs[-1]["device_mode"] == "HOLD"


def test_send_refuses_a_no_grasp_plan_from_the_planner(tmp_path) -> None:
    """Object 03 with point contacts is a no_grasp answer: send exits 2 and sends nothing."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with inproc_emulator(tmp_path) as emu:
        cmd = (f"{sys.executable} -m eegrasp plan {PROFILES / 'heri_ii.yaml'} {OBJECTS / 'object03.yaml'}"
               f" | {sys.executable} -m eegrasp send - --port {emu.port} --log {tmp_path / 'run.jsonl'}")
        r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, cwd=REPO, timeout=100)
        assert r.returncode == 2, r.stderr
        assert "no_grasp" in r.stderr
        elog = emu.stop()
    assert not device_rx(elog, "SETPOINT") and not device_rx(elog, "HELLO")
