"""Output files: checked before the work, written atomically, all or none.

Every command that writes a file calls `check_output` on each output path as soon as its options
are parsed (before loading or computing anything), then `write_outputs` once at the end:

- refused up front, with one line naming the option: a directory, a path ending in `/`, a missing
  folder, a parent that is a file, a name longer than the file system allows, a read-only folder,
  an existing read-only file, the same file given for two outputs;
- symlinks are **followed**: writing to a link replaces the file it points to (atomically, in the
  target's folder) and the link stays a link — as a shell `>` redirection would;
- an existing file keeps its permission bits; a new file gets the usual 0666 minus the umask;
- `write_outputs` first writes every output to a temporary file beside its target (fsynced), then
  renames them all; if any staging step fails, no target is touched.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Sequence
from pathlib import Path

from eegrasp.errors import InputError


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def check_output(raw: str | os.PathLike[str], option: str, fix: str | None = None) -> Path:
    """Check that `raw` can be written as a file, before any work; return the real path to write.

    `option` names the flag in the error (e.g. "-o", "--mjcf"). Nothing is created.
    """
    text = os.fspath(raw)
    fix = fix or f"give {option} a file path in an existing, writable folder"
    if not text:
        raise InputError.at(option, None, "empty output path", fix)
    if text.endswith(("/", os.sep)):
        raise InputError.at(option, text, "ends with '/': that names a folder, not a file", fix)
    path = Path(os.path.realpath(text))  # follow symlinks (documented above)
    shown = Path(text)
    parent = path.parent
    try:
        parent_st = os.stat(parent)
    except FileNotFoundError:
        raise InputError.at(option, text, f"folder {shown.parent} does not exist", f"create it, or {fix}") from None
    except NotADirectoryError:
        raise InputError.at(option, text, "a folder on the path is a file, not a folder", fix) from None
    except OSError as exc:
        raise InputError.at(option, text, f"cannot use this path: {exc.strerror or exc}", fix) from None
    if not stat.S_ISDIR(parent_st.st_mode):
        raise InputError.at(option, text, f"{shown.parent} is a file, not a folder", fix)
    if len(path.name.encode()) > _name_max(parent):
        raise InputError.at(option, text, f"file name is {len(path.name.encode())} bytes, longer than the "
                            f"{_name_max(parent)} the file system allows", "use a shorter name")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise InputError.at(option, text, f"cannot use this path: {exc.strerror or exc}", fix) from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise InputError.at(option, text, "is a directory", fix)
        if not stat.S_ISREG(st.st_mode):
            raise InputError.at(option, text, "exists and is not a regular file", fix)
        if not os.access(path, os.W_OK):
            raise InputError.at(option, text, "exists and is read-only", "make it writable or choose another path")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".eegrasp-probe.", dir=parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError.at(option, text, f"cannot write in {shown.parent}: {exc.strerror or exc}", fix) from None
    return path


def check_outputs(*items: tuple[str | os.PathLike[str] | None, str]) -> list[Path | None]:
    """`check_output` for several (path or None, option) pairs; refuses one file given twice."""
    out: list[Path | None] = []
    seen: dict[Path, str] = {}
    for raw, option in items:
        if raw is None:
            out.append(None)
            continue
        path = check_output(raw, option)
        if path in seen:
            raise InputError.at(option, os.fspath(raw), f"is the same file as {seen[path]}",
                                "give each output its own file")
        seen[path] = option
        out.append(path)
    return out


def _mode_for(path: Path) -> int:
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _stage(path: Path, data: str | bytes) -> str:
    """Write `data` to a temp file beside `path` with the final mode, fsynced; return its name."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:200]}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _mode_for(path))
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return tmp


def write_outputs(items: Sequence[tuple[str | os.PathLike[str], str | bytes]]) -> None:
    """Write every (path, data) atomically, all or none: stage them all, then rename them all."""
    staged: list[tuple[str, Path]] = []
    try:
        for raw, data in items:
            target = Path(os.path.realpath(os.fspath(raw)))
            staged.append((_stage(target, data), target))
    except BaseException:
        for tmp, _ in staged:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
        raise
    for tmp, target in staged:
        os.replace(tmp, target)


def write_output(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Write one output atomically (symlink followed, mode kept)."""
    write_outputs([(path, data)])
