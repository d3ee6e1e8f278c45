"""Shared test fixtures: paths to the repository, the shipped profiles and ../shared references."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("EEGRASP_SHARED", REPO.parent / "shared"))
ROSEE = SHARED / "reference" / "rosee"
ROSEE_CONFIGS = ROSEE / "configs"
PROFILES = REPO / "profiles"
OBJECTS = REPO / "objects"


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory: pytest.TempPathFactory):
    """The suite's own cache folder (primitives, meshes, Sobol samples): results never depend on what a
    developer's ~/.cache holds, and the suite leaves nothing there. Subprocesses inherit it."""
    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("xdg-cache"))
    yield
    if old is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = old


def rosee_or_skip() -> Path:
    """Return the ROSEE reference folder, or skip the test with a clear reason when it is absent."""
    if not (ROSEE_CONFIGS / "urdf").is_dir():
        pytest.skip(f"reference hands not found at {ROSEE_CONFIGS} (set EEGRASP_SHARED to the shared/ folder)")
    return ROSEE


@pytest.fixture
def rosee() -> Path:
    """The ROSEE reference folder (skips when absent)."""
    return rosee_or_skip()


def sigint_default() -> None:
    """`preexec_fn` for a child that a test interrupts with SIGINT: Ctrl-C at its default. A shell starts
    background jobs (`pytest … &`, `nohup`) with SIGINT ignored, children inherit that, and Python then
    never raises KeyboardInterrupt — the interrupt tests would fail for how pytest was started."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_cli(*args: str, input: str | bytes | None = None, timeout: float = 120, cwd: Path | None = None):
    """Run `python -m eegrasp ARGS` in a subprocess and return the CompletedProcess (text mode)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run(
        [sys.executable, "-m", "eegrasp", *args],
        input=input,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd or REPO,
        env=env,
    )
