"""The `eegrasp` command line: argument parsing, exit codes, stdout/stderr discipline.

Thin by design: every command parses its options, calls into the library and prints. One module
per command (group) registers on the typer `app` (`eegrasp/cli/app.py`); the import order below is
the order `eegrasp --help` lists them. Heavy modules (numpy, scipy, cvxpy, yourdfpy, mujoco) are
imported inside the commands so that `eegrasp --help` stays fast. stdout carries data (JSON/YAML)
only; people read stderr.
"""

from __future__ import annotations

import os
import sys
from typing import Any

# One BLAS thread: the planner's products are small ((N, 3) @ (3, 3)), and OpenBLAS's thread start-up
# made them 5-12x slower on the 2-core test machine (measured: benchmarks/bench_search.py). Set before
# numpy is imported (every command imports it lazily); a user's explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import typer  # noqa: E402
from click import exceptions as click_exc  # noqa: E402  (typer < 0.26 runs on click; pyproject pins both)

from eegrasp.cli import check, dataset, extract, fit, init, plan, search, send, show, simulate  # noqa: E402, F401  (register the commands)
from eegrasp.cli.app import app  # noqa: E402
from eegrasp.cli.stdio import GuardedStdout, StdoutClosed, StdoutError, silence_stdout  # noqa: E402
from eegrasp.errors import EegraspError  # noqa: E402

__all__ = ["app", "main"]


def _one_line_warning(message: Any, category: type[Warning], filename: str, lineno: int, file: Any = None,
                      line: str | None = None) -> None:
    """Python warnings (numpy RuntimeWarnings, library deprecations) as one eegrasp line, no source path."""
    text = " ".join(str(message).split())
    key = (category.__name__, text)
    if key in _SEEN_WARNINGS:
        return
    _SEEN_WARNINGS.add(key)
    sys.stderr.write(f"eegrasp: warning: {text} ({category.__name__})\n")


_SEEN_WARNINGS: set[tuple[str, str]] = set()


def _usage_line(exc: click_exc.UsageError) -> str:
    """A click usage error as one line naming the command and the fix."""
    ctx = getattr(exc, "ctx", None)
    cmd = ctx.command_path if ctx is not None else "eegrasp"
    msg = " ".join(exc.format_message().split())
    return f"{cmd}: {msg} (fix: see '{cmd} --help')"


def main() -> None:
    """Entry point: run the app; every failure is one stderr line and a documented exit code."""
    import warnings

    sys.argv[1:] = dataset.expand_argv(sys.argv[1:])  # --hands H1 H2 … --objects O1 O2 …
    warnings.showwarning = _one_line_warning
    stdout = sys.stdout
    sys.stdout = GuardedStdout(stdout)  # a TextIO in all but name (writes, flushes; the rest delegated)
    try:
        code = _run()
    finally:
        sys.stdout = stdout
    sys.exit(code)


def _run() -> int:
    """The app, its last stdout flush included, with every failure as one stderr line; the exit code."""
    try:
        try:
            rv = app(prog_name="eegrasp", standalone_mode=False)
        finally:
            sys.stdout.flush()  # inside: a closed reader or a full disk is reported here, not at exit
    except StdoutClosed:  # the reader took what it wanted (… | head -1)
        silence_stdout()
        return 0
    except StdoutError as exc:
        silence_stdout()
        sys.stderr.write(f"eegrasp: error: {exc.message}\n")
        return exc.exit_code
    except click_exc.NoArgsIsHelpError as exc:
        exc.show()
        return 2
    except click_exc.UsageError as exc:
        sys.stderr.write(f"eegrasp: error: {_usage_line(exc)}\n")
        return 2
    except click_exc.ClickException as exc:
        sys.stderr.write(f"eegrasp: error: {' '.join(exc.format_message().split())}\n")
        return exc.exit_code
    except typer.Abort:
        sys.stderr.write("eegrasp: interrupted\n")
        return 130
    except EegraspError as exc:
        sys.stderr.write(f"eegrasp: error: {exc.message}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("eegrasp: interrupted\n")
        return 130
    except RecursionError:
        sys.stderr.write("eegrasp: error: input nested too deeply (fix: flatten the document)\n")
        return 2
    except Exception as exc:  # a bug: one clear line, the traceback only on request
        if os.environ.get("EEGRASP_DEBUG"):
            raise
        sys.stderr.write(f"eegrasp: internal error: {type(exc).__name__}: {exc} "
                         "(a bug; rerun with EEGRASP_DEBUG=1 for the traceback and report it)\n")
        return 1
    code = rv if isinstance(rv, int) else 0
    if code == 130:  # typer turns a KeyboardInterrupt inside a command into Exit(130) without a word
        sys.stderr.write("eegrasp: interrupted\n")
    return code
