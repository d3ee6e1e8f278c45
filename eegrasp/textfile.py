"""Bounded, validated reading of text inputs and safe YAML, shared by every reader.

Every hand, object and primitives file goes through `read_text`, so an empty, binary, non-UTF-8 or
oversized file gets one clear error (exit 2) in bounded time and memory, whatever its format; YAML
goes through `load_yaml`, which refuses aliases (no alias bombs) and duplicate keys (PyYAML would
silently keep the last one).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from eegrasp.errors import InputError

MAX_TEXT_BYTES = 16 * 1024 * 1024  # 16 MiB: far above any real profile, URDF or SRDF


def read_text(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file, refusing missing, empty, binary or oversized files with one line."""
    p = Path(path)
    if not p.exists():
        raise InputError.at(p, None, f"{what} not found", "check the path")
    if p.is_dir():
        raise InputError.at(p, None, f"{what} is a directory, not a file", "give the file inside it")
    limit = f"{max_bytes / 2**20:.3g} MiB" if max_bytes >= 2**20 else f"{max_bytes} bytes"
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise InputError.at(p, None, f"{what} is {size} bytes, too large (over the {limit} limit)",
                                "give the real file; meshes belong in separate files")
        with open(p, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError.at(p, None, f"cannot read {what}: {exc.strerror or exc}", "check permissions") from None
    if len(raw) > max_bytes:
        raise InputError.at(p, None, f"{what} is too large (over the {limit} limit)", "check the file")
    if not raw.strip():
        raise InputError.at(p, None, f"empty file: the {what} has no content", "write its description into it")
    if b"\x00" in raw[:65536]:
        raise InputError.at(p, None, f"binary file (contains NUL bytes), not a text {what}",
                            "give the YAML/URDF/xacro text file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError.at(p, f"byte {exc.start}", f"{what} is not UTF-8 text", "save the file as UTF-8") from None


def load_yaml(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> Any:
    """Read and parse a YAML file safely; syntax errors name the line and column. Comment-only → empty."""
    import yaml

    p = Path(path)
    text = read_text(p, what, max_bytes)

    class StrictLoader(yaml.SafeLoader):
        """SafeLoader without aliases and without duplicate keys."""

        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise yaml.MarkedYAMLError(None, None, f"YAML aliases (*{event.anchor}) are not supported",
                                           event.start_mark)
            return super().compose_node(parent, index)

        def construct_mapping(self, node: Any, deep: bool = False) -> Any:
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                try:
                    first = seen.get(key)
                except TypeError:  # unhashable key: let SafeLoader report it
                    break
                if first is not None:
                    raise yaml.MarkedYAMLError(None, None, f"duplicate key {key!r} (first on line {first + 1})",
                                               key_node.start_mark)
                seen[key] = key_node.start_mark.line
            return super().construct_mapping(node, deep=deep)

    try:
        data = yaml.load(text, Loader=StrictLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        place = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = exc.problem or str(exc).splitlines()[0]
        raise InputError.at(p, place, f"YAML syntax error: {problem}", "fix the YAML syntax") from None
    except yaml.YAMLError as exc:
        raise InputError.at(p, None, f"YAML error: {exc}", "fix the YAML") from None
    if data is None:
        raise InputError.at(p, None, f"empty file: the {what} has only comments", "write its description into it")
    return data
