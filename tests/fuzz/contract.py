"""The contract every eegrasp command keeps on hostile input, checked in a bounded subprocess.

Exit 0 or 2; on exit 2 exactly one stderr line `eegrasp: error: …` and nothing on stdout; the
working folder unchanged on error (no new file, existing outputs byte-identical, no MUJOCO_LOG.TXT);
no marker file written by injected code; bounded wall time (timeout) and memory (RLIMIT_AS).
"""

from __future__ import annotations

import hashlib
import os
import resource
import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO

MARKER = "PWNED"
MEMORY_LIMIT = 3 * 2**30  # address space: imports of numpy/coal/mujoco fit; bombs do not


def snapshot(folder: Path) -> dict[str, tuple[str, int]]:
    """Every file under `folder` (not following FIFOs): content hash and permission bits."""
    out: dict[str, tuple[str, int]] = {}
    for p in sorted(folder.rglob("*")):
        st = p.lstat()
        if p.is_symlink() or not p.is_file():
            out[str(p.relative_to(folder))] = ("special", st.st_mode)
        else:
            out[str(p.relative_to(folder))] = (hashlib.sha256(p.read_bytes()).hexdigest(), st.st_mode)
    return out


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run_cli_bounded(args: list[str], cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """`python -m eegrasp ARGS` in `cwd` under the memory limit; TimeoutExpired means a hang."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("EEGRASP_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "eegrasp", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout, preexec_fn=_limits, stdin=subprocess.DEVNULL)


def assert_contract(r: subprocess.CompletedProcess[str], cwd: Path, before: dict[str, tuple[str, int]],
                    expect_error: bool = True) -> None:
    """The contract on one finished run (see the module docstring)."""
    assert r.returncode in (0, 2), f"exit {r.returncode}: {r.stderr[-800:]}"
    if expect_error:
        assert r.returncode == 2, f"accepted hostile input: {r.stderr[-400:]}"
    if r.returncode == 2:
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1, r.stderr[-1500:]
        assert lines[0].startswith("eegrasp: error: "), lines[0]
        assert r.stdout == "", r.stdout[:300]
        assert snapshot(cwd) == before, "files changed on error"
    assert not (cwd / MARKER).exists() and not Path("/tmp", MARKER).exists(), "injected code ran"
    assert not (cwd / "MUJOCO_LOG.TXT").exists()
