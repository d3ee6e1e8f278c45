"""Run many CLI cases in ONE bounded process (imports paid once), each with the streams captured at
the file-descriptor level (C libraries' writes included) and an alarm against hangs.

`python -m tests.fuzz.runner CASES.json RESULTS.json`: CASES is a list of {name, cwd, args}; RESULTS
maps each name to {code, stdout, stderr, changed, seconds, hung}. The caller applies the contract.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from tests.fuzz.contract import MEMORY_LIMIT, snapshot

CASE_SECONDS = 30


class Hung(BaseException):
    """Raised by the alarm: the case did not finish in time."""


def _alarm(_signum: int, _frame: Any) -> None:
    raise Hung()


def run_case(args: list[str], cwd: Path) -> dict[str, Any]:
    """One `eegrasp ARGS` call in-process with fds 1 and 2 captured; never raises."""
    from eegrasp.cli import main

    before = snapshot(cwd)
    out_f, err_f = tempfile.TemporaryFile(), tempfile.TemporaryFile()
    saved = os.dup(1), os.dup(2)
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(out_f.fileno(), 1)
    os.dup2(err_f.fileno(), 2)
    old_argv, old_cwd = sys.argv, os.getcwd()
    hung = False
    code: int = 0
    t0 = time.perf_counter()
    try:
        os.chdir(cwd)
        sys.argv = ["eegrasp", *args]
        signal.alarm(CASE_SECONDS)
        try:
            main()
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except Hung:
            hung, code = True, -1
        except BaseException as exc:
            sys.stderr.write(f"runner: escaped {type(exc).__name__}: {exc}\n")
            code = -2
        finally:
            signal.alarm(0)
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        sys.argv = old_argv
        os.chdir(old_cwd)
    seconds = time.perf_counter() - t0
    out_f.seek(0)
    err_f.seek(0)
    after = snapshot(cwd)
    return {"code": code, "stdout": out_f.read().decode(errors="replace"),
            "stderr": err_f.read().decode(errors="replace"), "changed": after != before, "seconds": seconds,
            "hung": hung}


def main() -> None:
    """Entry point (see the module docstring)."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    signal.signal(signal.SIGALRM, _alarm)
    cases = json.loads(Path(sys.argv[1]).read_text())
    results: dict[str, Any] = {}
    progress = Path(sys.argv[2] + ".progress")
    for case in cases:
        progress.write_text(case["name"])  # names the culprit if a case kills the process
        results[case["name"]] = run_case(case["args"], Path(case["cwd"]))
    Path(sys.argv[2]).write_text(json.dumps(results))


if __name__ == "__main__":
    main()
