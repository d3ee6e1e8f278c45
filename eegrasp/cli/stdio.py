"""Standard output as the commands' data channel: what happens when it cannot take the data.

A reader that closes the pipe early (`eegrasp search … | head -1`) is the shell's normal way to take
part of a stream: the command stops writing and ends with exit 0 (click's own handler would exit 1,
our code for a bug, and say nothing). A stdout that cannot be written (a full disk, `> /dev/full`) is
one error line and exit 2, not an internal error.
"""

from __future__ import annotations

import errno
import os
import sys
from typing import TextIO

from eegrasp.errors import EegraspError


class StdoutClosed(Exception):  # noqa: N818  (a condition, not a failure: the reader has all it wanted)
    """The reader closed standard output."""


class StdoutError(EegraspError):
    """Standard output cannot be written (exit 2)."""

    exit_code = 2


class GuardedStdout:
    """sys.stdout with its write errors turned into `StdoutClosed` / `StdoutError` (not OSError, which
    click would catch first). Everything else is the wrapped stream's."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def _guard(self, exc: OSError) -> Exception:
        if exc.errno == errno.EPIPE:
            return StdoutClosed()
        why = exc.strerror or str(exc)
        return StdoutError(f"cannot write to standard output: {why} (fix: free space there, or give -o FILE)")

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise self._guard(exc) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise self._guard(exc) from None

    def __getattr__(self, name: str) -> object:
        return getattr(self._stream, name)


def silence_stdout() -> None:
    """After a closed reader: point fd 1 at /dev/null, so the interpreter's last flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno() if sys.__stdout__ is not None else 1)
        os.close(devnull)
    except OSError:
        pass
