"""Resolving mesh URIs (package://, file://, relative) against a package map; text reading lives
in `eegrasp.textfile` and is re-exported here for the hand readers."""

from __future__ import annotations

from pathlib import Path
from urllib.parse import unquote, urlparse

from eegrasp.errors import InputError
from eegrasp.textfile import read_text

__all__ = ["read_text", "resolve_uri"]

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
