"""Arrays derived from a hand's files, cached by content in the user's cache folder.

A mesh hand pays seconds before planning starts: parsing COLLADA files (trimesh, ~0.9 s for the
Schunk SVH's 23 meshes) and building each mesh hull's contact features (~1.3 s). Both depend only on
bytes the caller hashes into the key (with the eegrasp version), so `plan`, `search` and dataset
jobs read them back as arrays instead. Entries are `.npz` files read without pickle (nothing in one
can run code), bounded in size and written atomically; an entry that does not load, or lacks a
field, is rebuilt; an unwritable cache folder only costs the time: the cache is an optimisation,
never a source of errors. `EEGRASP_NO_CACHE=1` turns it off (as for the primitives cache).
"""

from __future__ import annotations

import hashlib
import io
import os
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from eegrasp import __version__

MAX_ENTRY_BYTES = 256 << 20  # an entry larger than this is not read (rebuilt instead)


def cache_root() -> Path:
    """eegrasp's cache folder (XDG base directory rules)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "eegrasp"


def content_key(kind: str, *parts: bytes) -> str:
    """SHA-256 over the eegrasp version, the entry kind and the caller's bytes."""
    h = hashlib.sha256(f"eegrasp {__version__}\n{kind}\n".encode())
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()


def cached_arrays(kind: str, key: str, fields: tuple[str, ...], build: Callable[[], dict[str, np.ndarray]],
                  valid: Callable[[dict[str, np.ndarray]], bool]) -> dict[str, np.ndarray]:
    """The arrays `build()` returns, from `<cache>/<kind>/<key>.npz` when an entry is there with
    exactly these fields and passes `valid` (shapes and counts consistent)."""
    if os.environ.get("EEGRASP_NO_CACHE"):
        return build()
    path = cache_root() / kind / f"{key}.npz"
    hit = _read(path, fields)
    if hit is not None and valid(hit):
        return hit
    out = build()
    _write(path, out)
    return out


def _read(path: Path, fields: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    try:
        if path.stat().st_size > MAX_ENTRY_BYTES:
            return None
        with np.load(path, allow_pickle=False) as z:
            if set(z.files) != set(fields):
                return None
            return {f: z[f] for f in fields}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):  # absent, unreadable, corrupt, pickled
        return None


def _write(path: Path, arrays: dict[str, np.ndarray]) -> None:
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **arrays)
    try:
        from eegrasp.jsonio import write_atomic

        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, buf.getvalue())
    except OSError:
        pass
