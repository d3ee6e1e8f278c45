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

# One BLAS thread: the planner's products are small ((N, 3) @ (3, 3)), and OpenBLAS's thread start-up
# made them 5-12x slower on the 2-core test machine (measured: benchmarks/bench_search.py). Set before
# numpy is imported (every command imports it lazily); a user's explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from eegrasp.cli import check, dataset, extract, fit, init, plan, search, send, show, simulate  # noqa: E402, F401  (register the commands)
from eegrasp.cli.app import app  # noqa: E402
from eegrasp.errors import EegraspError  # noqa: E402

__all__ = ["app", "main"]


def main() -> None:
    """Entry point: run the app, turning library errors into one stderr line and an exit code."""
    sys.argv[1:] = dataset.expand_argv(sys.argv[1:])  # --hands H1 H2 … --objects O1 O2 …
    try:
        app()
    except EegraspError as exc:
        sys.stderr.write(f"eegrasp: error: {exc.message}\n")
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        sys.stderr.write("eegrasp: interrupted\n")
        sys.exit(130)
    except Exception as exc:  # a bug: one clear line, the traceback only on request
        import os

        if os.environ.get("EEGRASP_DEBUG"):
            raise
        sys.stderr.write(f"eegrasp: internal error: {type(exc).__name__}: {exc} "
                         "(a bug; rerun with EEGRASP_DEBUG=1 for the traceback and report it)\n")
        sys.exit(1)
