"""Bounded, validated reading of text inputs and safe YAML, shared by every reader.

Every hand, object and primitives file goes through `read_text`, so an empty, binary, non-UTF-8 or
oversized file gets one clear error (exit 2) in bounded time and memory, whatever its format; YAML
goes through `load_yaml`, which refuses aliases (no alias bombs) and duplicate keys (PyYAML would
silently keep the last one).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from eegrasp.errors import InputError

MAX_TEXT_BYTES = 16 * 1024 * 1024  # 16 MiB: far above any real profile, URDF or SRDF


def _limit(max_bytes: int) -> str:
    return f"{max_bytes / 2**20:.3g} MiB" if max_bytes >= 2**20 else f"{max_bytes} bytes"


def check_input_file(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> int:
    """Refuse a missing, non-regular (directory, FIFO, device, socket) or oversized input; return its size.

    A FIFO or `/dev/zero` would block or grow without end; only regular files are read (symlinks are
    followed to their target, which must itself be a regular file).
    """
    import stat

    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError.at(p, None, f"{what} not found", "check the path") from None
    except OSError as exc:
        raise InputError.at(p, None, f"cannot read {what}: {exc.strerror or exc}", "check the path") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError.at(p, None, f"{what} is a directory, not a file", "give the file inside it")
    if not stat.S_ISREG(st.st_mode):
        kind = "FIFO" if stat.S_ISFIFO(st.st_mode) else "device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(
            st.st_mode) else "socket" if stat.S_ISSOCK(st.st_mode) else "special file"
        raise InputError.at(p, None, f"{what} is a {kind}, not a regular file", "give a regular file")
    if st.st_size > max_bytes:
        raise InputError.at(p, None, f"{what} is {st.st_size} bytes, too large (over the {_limit(max_bytes)} limit)",
                            "give the real file; meshes belong in separate files")
    return int(st.st_size)


def read_bytes(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> bytes:
    """Read a regular file of at most `max_bytes` (one-line errors otherwise)."""
    p = Path(path)
    check_input_file(p, what, max_bytes)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError.at(p, None, f"cannot read {what}: {exc.strerror or exc}", "check permissions") from None
    if len(raw) > max_bytes:
        raise InputError.at(p, None, f"{what} is too large (over the {_limit(max_bytes)} limit)", "check the file")
    return raw


def read_text(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file, refusing missing, empty, binary, non-regular or oversized files with one line."""
    p = Path(path)
    raw = read_bytes(p, what, max_bytes)
    if not raw.strip():
        raise InputError.at(p, None, f"empty file: the {what} has no content", "write its description into it")
    if b"\x00" in raw[:65536]:
        raise InputError.at(p, None, f"binary file (contains NUL bytes), not a text {what}",
                            "give the YAML/URDF/xacro text file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError.at(p, f"byte {exc.start}", f"{what} is not UTF-8 text", "save the file as UTF-8") from None


_LOADERS: dict[bool, Any] = {}


def _refuse_shared_nodes(root: Any) -> None:
    """Refuse a node graph in which a node is reached twice: libyaml's composer turns every alias into
    a second reference to its anchor's node, so this is the alias check (linear: each node once)."""
    import yaml

    seen: set[int] = set()
    todo = [root]
    while todo:
        node = todo.pop()
        if id(node) in seen:
            raise yaml.MarkedYAMLError(None, None, "YAML aliases (*…) are not supported", node.start_mark)
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            todo.extend(x for pair in node.value for x in pair)
        elif isinstance(node, yaml.SequenceNode):
            todo.extend(node.value)


_EXP_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


def _strict_loader(sequence_keys: bool) -> Any:
    """A safe loader without aliases and without duplicate keys; optionally with list keys as tuples
    (ROSEE). libyaml's parser and composer (CSafeLoader, ~10x faster) where PyYAML was built with it."""
    if sequence_keys in _LOADERS:
        return _LOADERS[sequence_keys]
    import yaml

    def tuplify(v: Any) -> Any:
        return tuple(tuplify(x) for x in v) if isinstance(v, list) else v

    base = getattr(yaml, "CSafeLoader", None) or yaml.SafeLoader

    class StrictLoader(base):  # type: ignore[valid-type, misc]
        """Safe loading without aliases and without duplicate keys."""

        def compose_node(self, parent: Any, index: Any) -> Any:  # the pure-Python composer's path
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise yaml.MarkedYAMLError(None, None, f"YAML aliases (*{event.anchor}) are not supported",
                                           event.start_mark)
            return super().compose_node(parent, index)

        def get_single_node(self) -> Any:  # libyaml composes in C: check the composed graph instead
            node = super().get_single_node()
            if node is not None and base is not yaml.SafeLoader:
                _refuse_shared_nodes(node)
            return node

        def construct_mapping(self, node: Any, deep: bool = False) -> Any:
            if not isinstance(node, yaml.MappingNode):
                raise yaml.constructor.ConstructorError(None, None, "expected a mapping", node.start_mark)
            out: dict[Any, Any] = {}
            seen: dict[Any, int] = {}
            for key_node, value_node in node.value:
                key = self.construct_object(key_node, deep=True)
                if sequence_keys and isinstance(key, list):
                    key = tuplify(key)
                try:
                    first = seen.get(key)
                except TypeError:
                    raise yaml.MarkedYAMLError(None, None, f"unhashable key {key!r}", key_node.start_mark) from None
                if first is not None:
                    raise yaml.MarkedYAMLError(None, None, f"duplicate key {key!r} (first on line {first + 1})",
                                               key_node.start_mark)
                seen[key] = key_node.start_mark.line
                out[key] = self.construct_object(value_node, deep=deep)
            return out

    StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, StrictLoader.construct_mapping)
    # YAML 1.2 floats that YAML 1.1 (PyYAML) reads as text: 1e5, 3e-3, 2.5E4 (1.1 wants 3.0e-3)
    StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXP_FLOAT, list("-+0123456789."))
    _LOADERS[sequence_keys] = StrictLoader
    return StrictLoader


def parse_yaml(text: str, source: object, sequence_keys: bool = False, prefix: str = "YAML syntax error",
               fix: str = "fix the YAML syntax") -> Any:
    """Parse YAML text strictly (no aliases, no duplicate keys, bounded nesting and integers).

    Every failure is one InputError naming `source` and the line; deep nesting (RecursionError)
    and 5,000-digit integers (ValueError) included.
    """
    import yaml

    try:
        return yaml.load(text, Loader=_strict_loader(sequence_keys))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        place = f"line {mark.line + 1}, column {mark.column + 1}" if mark else None
        problem = exc.problem or str(exc).splitlines()[0]
        raise InputError.at(source, place, f"{prefix}: {problem}", fix) from None
    except yaml.YAMLError as exc:
        raise InputError.at(source, None, f"YAML error: {' '.join(str(exc).split())}", "fix the YAML") from None
    except RecursionError:
        raise InputError.at(source, None, "YAML nested too deeply", "flatten the document") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of more than 4300 digits
        raise InputError.at(source, None, f"YAML value out of range: {' '.join(str(exc).split())[:120]}",
                            "write a number of reasonable size") from None


def load_yaml(path: str | os.PathLike[str], what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> Any:
    """Read and parse a YAML file safely; syntax errors name the line and column. Comment-only → empty."""
    p = Path(path)
    data = parse_yaml(read_text(p, what, max_bytes), p)
    if data is None:
        raise InputError.at(p, None, f"empty file: the {what} has only comments", "write its description into it")
    return data


def parse_json(text: str, source: object, fix: str = "fix the JSON") -> Any:
    """Parse JSON strictly: duplicate keys, NaN/Infinity, deep nesting and 5,000-digit integers are
    one-line InputErrors naming `source` (the standard library accepts the first two silently and
    raises RecursionError / ValueError on the others)."""
    import json

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in items:
            if k in out:
                raise InputError.at(source, f"key {k!r}", "duplicate key (JSON readers disagree on which wins)",
                                    "keep one of them")
            out[k] = v
        return out

    def constant(name: str) -> Any:
        raise InputError.at(source, None, f"{name} is not valid JSON", "write finite numbers")

    try:
        return json.loads(text, object_pairs_hook=pairs, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise InputError.at(source, f"line {exc.lineno}", f"malformed JSON: {exc.msg}", fix) from None
    except RecursionError:
        raise InputError.at(source, None, "JSON nested too deeply", "flatten the document") from None
    except ValueError as exc:  # int() of more than 4300 digits
        raise InputError.at(source, None, f"JSON value out of range: {' '.join(str(exc).split())[:120]}",
                            "write numbers of reasonable size") from None
