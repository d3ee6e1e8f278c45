"""Arrays derived from a hand's files, cached by content in the user's cache folder.

A mesh hand pays seconds before planning starts: parsing COLLADA files (trimesh, ~0.9 s for the
Schunk SVH's 23 meshes) and building each mesh hull's contact features (~1.3 s). Both depend only on
bytes the caller hashes into the key (with the eegrasp version, the libraries that compute them and
the source of the module that builds them), so `plan`, `search` and dataset jobs read them back as
arrays instead. Entries are uncompressed `.npz` files: only a regular file is opened, its members'
declared sizes are bounded before anything is decoded, and arrays are read without pickle (nothing in
one can run code); writes go to a temp file renamed onto the entry (a symlink there is replaced, not
followed). An entry that does not load, lacks a field, is not numeric or fails the caller's check is
rebuilt; an unwritable cache folder only costs the time: the cache is an optimisation, never a source
of errors. `EEGRASP_NO_CACHE=1` turns it off (as for the primitives cache).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import os
import stat
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from eegrasp import __version__

MAX_ENTRY_BYTES = 64 << 20  # an entry (file, or its members' declared sizes) larger than this is rebuilt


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


@functools.cache
def source_digest(*module_files: str) -> bytes:
    """SHA-256 of the source files that compute an entry (an edited builder is another key, also
    during development, when the eegrasp version does not change)."""
    h = hashlib.sha256()
    for f in module_files:
        try:
            h.update(Path(f).read_bytes())
        except OSError:
            h.update(f"missing {f}".encode())
    return h.digest()


@functools.cache
def library_versions(*libs: str) -> bytes:
    """The installed versions of the libraries that compute an entry (qhull through scipy, trimesh)."""
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in libs:
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} absent")
    return "\n".join(out).encode()


def cached_arrays(kind: str, key: str, fields: tuple[str, ...], build: Callable[[], dict[str, np.ndarray]],
                  valid: Callable[[dict[str, np.ndarray]], bool]) -> dict[str, np.ndarray]:
    """The arrays `build()` returns, from `<cache>/<kind>/<key>.npz` when an entry is there with
    exactly these fields, numeric, and passes `valid` (shapes and counts consistent)."""
    if os.environ.get("EEGRASP_NO_CACHE"):
        return build()
    path = cache_root() / kind / f"{key}.npz"
    hit = _read(path, fields, valid)
    if hit is not None:
        return hit
    out = build()
    _write(path, out)
    return out


def _read(path: Path, fields: tuple[str, ...], valid: Callable[[dict[str, np.ndarray]], bool]
          ) -> dict[str, np.ndarray] | None:
    """The entry's arrays, or None for anything but a regular, uncompressed, bounded `.npz` of numeric
    arrays with exactly `fields` that passes `valid`. The file is opened without following a link and
    without blocking (a FIFO), checked on that descriptor, and its zip directory is parsed only when
    its end record counts exactly these members."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    try:
        with os.fdopen(fd, "rb") as fh:
            st = os.fstat(fh.fileno())
            if not stat.S_ISREG(st.st_mode) or not 22 <= st.st_size <= MAX_ENTRY_BYTES:
                return None
            fh.seek(st.st_size - 22)
            end = fh.read(22)  # the end-of-central-directory record (np.savez writes no comment)
            if end[:4] != b"PK\x05\x06" or int.from_bytes(end[10:12], "little") != len(fields) or end[20:22] != b"\0\0":
                return None
            fh.seek(0)
            with zipfile.ZipFile(fh) as zf:
                out = _members(zf, fields)
        return out if out is not None and valid(out) else None
    except Exception:  # any damage (truncation, bad headers, CRC, shapes): rebuilt, never an error
        return None


def _members(zf: zipfile.ZipFile, fields: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    """Every member as an array, or None unless they are exactly `fields`, stored, unencrypted and bounded."""
    infos = zf.infolist()
    if (sorted(i.filename for i in infos) != sorted(f"{f}.npy" for f in fields)
            or any(i.compress_type != zipfile.ZIP_STORED or i.flag_bits & 0x1 for i in infos)
            or sum(i.file_size for i in infos) > MAX_ENTRY_BYTES):
        return None
    out = {}
    for info in infos:
        arr = _member(zf, info)
        if arr is None:
            return None
        out[info.filename[: -len(".npy")]] = arr
    return out


def _member(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray | None:
    """One `.npy` member: its header read first, the data only if it is numeric and exactly fills the
    member (so a header cannot make this allocate more than the file holds, and the whole member is
    read: zipfile checks its CRC at the end)."""
    fmt = np.lib.format
    with zf.open(info) as fh:
        version = fmt.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = fmt.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, fortran, dtype = fmt.read_array_header_2_0(fh)
        else:
            return None
        count = int(np.prod(shape, dtype=np.int64)) if shape else 1
        size = count * dtype.itemsize
        if dtype.kind not in "biuf" or dtype.hasobject or count < 0 or fh.tell() + size != info.file_size:
            return None
        data = fh.read(size)
        if len(data) != size or fh.read(1):  # reading to the end verifies the CRC
            return None
    return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C").copy()


def _write(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write the entry atomically onto `path` itself: a temp file beside it, then rename (a symlink at
    `path` is replaced, never followed)."""
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **arrays)
    if buf.tell() > MAX_ENTRY_BYTES:  # would never be read back: not written
        return
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(buf.getvalue())
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
