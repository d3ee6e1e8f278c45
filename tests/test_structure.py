"""Structure: the CLI module stays light, so `eegrasp --help` starts fast."""

from __future__ import annotations

import json
import subprocess
import sys

from tests.conftest import REPO

HEAVY = ["numpy", "scipy", "cvxpy", "yourdfpy", "trimesh", "mujoco", "pydantic", "serial", "lxml"]


def test_cli_import_is_light() -> None:
    code = ("import sys, json; import eegrasp.cli; "
            f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True)
    assert json.loads(out.stdout) == []


def test_help_lists_every_command() -> None:
    out = subprocess.run([sys.executable, "-m", "eegrasp", "--help"], capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0
    listed = out.stdout.split("Commands:")[1].split()
    for cmd in ("check", "extract", "plan", "send", "emulate", "simulate", "model"):
        assert cmd in listed, cmd
