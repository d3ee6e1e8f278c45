"""Field checks shared by every input-document reader: one argument order, one wording.

Every function takes `(file, place, value, …)` — the order of `InputError.at(file, place, problem,
fix)` — and either returns the checked value or raises that one-line InputError (exit 2). The
object, primitives, ROSEE, URDF, profile and CLI-list readers use these instead of their own
"finite number or error" helpers, so `mass: .nan`, `xyz="nan 0 0"`, `[0.5, .inf]` and
`--wrench 1,2,nan` all read the same way. Pure Python (no numpy), so the CLI can use it at start-up.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from typing import Any


def _error(file: object, place: str | None, problem: str, fix: str) -> Exception:
    from eegrasp.errors import InputError

    return InputError.at(file, place, problem, fix)


def number(file: object, place: str | None, value: Any, *, text: bool = False, lo: float | None = None,
           hi: float | None = None, what: str = "", fix: str | None = None) -> float:
    """A finite real number (not a bool, not NaN/inf), optionally parsed from text and within [lo, hi]."""
    label = f"{what} " if what else ""
    if text and isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise _error(file, place, f"{label}{value!r} is not a number", fix or "write a plain number") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _error(file, place, f"expected a number{' for ' + what if what else ''}, got {value!r}",
                     fix or "write a plain number")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float range
        v = math.inf
    if not math.isfinite(v):
        raise _error(file, place, f"{label}{value!r} is not a finite number", fix or "give a finite value")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise _error(file, place, f"{label}{v:g} is outside [{lo if lo is not None else '-inf'}, "
                     f"{hi if hi is not None else 'inf'}]", "give a value in that range")
    return v


def optional_number(file: object, place: str | None, value: Any, what: str = "") -> float | None:
    """None, or a finite number (see `number`)."""
    return None if value is None else number(file, place, value, what=what)


def vector(file: object, place: str, value: Any, n: int, *, text: bool = False, what: str = "",
           fix: str | None = None) -> tuple[float, ...]:
    """Exactly `n` finite numbers: a list/tuple, or (`text`) a whitespace- or comma-separated string."""
    items: Any = value
    if text and isinstance(value, str):
        items = value.replace(",", " ").split()
    if not isinstance(items, (list, tuple)) or len(items) != n:
        label = f"{what} " if what else ""
        got = repr(value)
        raise _error(file, place, f"{label}expected a list of {n} numbers, got {got}",
                     fix or (f"write {n} numbers" if text else f"write [{', '.join(['v'] * n)}]"))
    return tuple(number(file, f"{place}[{i}]", v, text=text, what=what, fix=fix) for i, v in enumerate(items))


def one_number(file: object, place: str, value: Any) -> float:
    """A number written as a scalar or a one-element list (ROSEE writes `[0.5]`)."""
    if isinstance(value, (list, tuple)):
        if len(value) != 1:
            raise _error(file, place, f"expected a one-element list, got {len(value)} values", "write e.g. [0.5]")
        value = value[0]
    return number(file, place, value)


def mapping(file: object, place: str | None, value: Any) -> dict[Any, Any]:
    """A mapping (YAML `key: value` lines / a JSON object)."""
    if not isinstance(value, Mapping):
        raise _error(file, place, f"expected a mapping, got {type(value).__name__}", "write it as `key: value` lines")
    return dict(value)


def known_keys(file: object, place: str, data: Mapping[Any, Any], allowed: Iterable[str]) -> None:
    """Refuse unknown keys, suggesting the nearest known one. `place` is prefixed to the key."""
    allowed = tuple(allowed)
    for key in data:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.5)
            fix = f"did you mean {close[0]!r}?" if close else f"known fields: {', '.join(allowed)}"
            raise _error(file, f"{place}{key}", "unknown field", fix)


def choice(file: object, place: str, value: Any, table: Mapping[str, Any], what: str = "value") -> Any:
    """`table[value]` for a known name, else an error suggesting the nearest one."""
    if not isinstance(value, str) or value not in table:
        close = difflib.get_close_matches(str(value), list(table), n=1, cutoff=0.3)
        fix = f"use one of {', '.join(table)}" + (f" (did you mean {close[0]!r}?)" if close else "")
        raise _error(file, place, f"unknown {what} {value!r}", fix)
    return table[value]


def finite_tree(file: object, place: str, node: Any) -> None:
    """Every float anywhere in a parsed document is finite (YAML's .nan/.inf slip past type checks)."""
    if isinstance(node, Mapping):
        for k, v in node.items():
            finite_tree(file, f"{place}.{k}" if place else str(k), v)
    elif isinstance(node, (list, tuple)):
        for i, v in enumerate(node):
            finite_tree(file, f"{place}[{i}]", v)
    elif isinstance(node, float) and not math.isfinite(node):
        raise _error(file, place, f"value {node} is not a finite number", "give a finite number")
