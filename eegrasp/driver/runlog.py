"""The `send` run log (protocol-hsp1.md §9): JSONL, exclusive-create, append-only, line-flushed.

Thread-safe (the reader thread logs rx records), and every record carries `ts`, monotonic seconds
since the log was opened, and `ev`.
"""

from __future__ import annotations

import json
import threading
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any

from eegrasp.errors import InputError


def default_log_path() -> Path:
    """`eegrasp-send-<UTC yyyymmddThhmmssZ>-<pid>.jsonl` in the working folder.

    The process id keeps two `send`s started in the same second in one folder from colliding.
    """
    import os

    return Path(f"eegrasp-send-{datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')}-{os.getpid()}.jsonl")


class RunLog:
    """One JSONL run log; never overwrites an existing file."""

    def __init__(self, path: Path) -> None:
        try:
            self._fh: IO[str] | None = open(path, "x", encoding="utf-8", buffering=1)
        except FileExistsError:
            raise InputError.at(
                path, None, "the run log already exists and is never overwritten", "give another --log path"
            ) from None
        except OSError as exc:
            raise InputError.at(
                path, None, f"cannot create the run log: {exc.strerror}", "give a writable --log path"
            ) from None
        self.path = path
        self._t0 = time.monotonic()
        self._lock = threading.Lock()

    def write(self, ev: str, **fields: Any) -> None:
        """Append one record and flush it."""
        body = json.dumps({"ev": ev, **fields}, default=str)
        with self._lock:  # ts taken under the lock, so the file is in time order
            if self._fh is not None:
                self._fh.write(f'{{"ts": {time.monotonic() - self._t0:.6f}, {body[1:]}\n')

    def close(self) -> None:
        """Flush and close."""
        with self._lock:
            if self._fh is not None:
                self._fh.close()
                self._fh = None
