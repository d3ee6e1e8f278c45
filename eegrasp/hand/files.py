"""Bounded, validated reading of input files: size limit, empty and binary detection, path maps.

Every reader goes through `read_text` so that an empty, binary or huge file gets one clear
error (exit 2) in bounded time and memory, whatever its format.
"""

from __future__ import annotations

import os
from pathlib import Path
from urllib.parse import unquote, urlparse

from eegrasp.errors import InputError

MAX_TEXT_BYTES = 16 * 1024 * 1024  # 16 MiB: far above any real profile, URDF or SRDF


def read_text(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file, refusing missing, empty, binary or oversized files with one line."""
    p = Path(path)
    if not p.exists():
        raise InputError.at(p, None, f"{what} not found", "check the path")
    if p.is_dir():
        raise InputError.at(p, None, f"{what} is a directory, not a file", "give the file inside it")
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise InputError.at(
                p, None, f"{what} is {size / 1e6:.1f} MB, larger than the {max_bytes // 2**20} MiB limit",
                "give the real profile/URDF; meshes belong in separate files",
            )
        with open(p, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError.at(p, None, f"cannot read {what}: {exc.strerror}", "check permissions") from None
    if len(raw) > max_bytes:
        raise InputError.at(p, None, f"{what} is larger than the {max_bytes // 2**20} MiB limit", "check the file")
    if not raw.strip():
        raise InputError.at(p, None, f"{what} is empty", "write the hand description into it")
    if b"\x00" in raw[:65536]:
        raise InputError.at(p, None, f"{what} is binary, not text", "give the YAML/URDF/xacro text file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError.at(
            p, f"byte {exc.start}", f"{what} is not UTF-8 text", "save the file as UTF-8"
        ) from None


def resolve_uri(uri: str, base_dir: Path, packages: dict[str, Path], file: object, place: str) -> Path:
    """Resolve a URDF mesh URI (package://, file://, relative or absolute) to an existing path."""
    if uri.startswith("package://"):
        rest = uri[len("package://"):]
        pkg, _, sub = rest.partition("/")
        if pkg not in packages:
            known = ", ".join(f"{k}={v}" for k, v in packages.items()) or "none"
            raise InputError.at(
                file, place, f"cannot resolve {uri!r}: package {pkg!r} is not in the package map ({known})",
                f"pass --package {pkg}=DIR or add it to the profile's packages:",
            )
        path = Path(packages[pkg]) / sub
    elif uri.startswith("file://"):
        path = Path(unquote(urlparse(uri).path))
    elif "://" in uri:
        raise InputError.at(file, place, f"unsupported URI scheme in {uri!r}", "use package://, file:// or a path")
    else:
        path = Path(uri)
        if not path.is_absolute():
            path = base_dir / path
    if not path.is_file():
        known = ", ".join(f"{k}={v}" for k, v in packages.items()) or "none"
        raise InputError.at(
            file, place, f"mesh file {uri!r} not found (looked at {path}; package map: {known})",
            "fix the path or the --package map",
        )
    return path
