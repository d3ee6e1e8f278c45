"""A safe evaluator for xacro's `${…}` and `$(eval …)` expressions: an AST whitelist, bounded.

xacro evaluates expressions with Python's `eval` (builtins removed, names with `__` refused), which
still lets a file reach `str.format`, `python.type`, `xacro.load_yaml` and from there any code. Here
an expression is parsed with `ast` and walked by a small interpreter that knows only what xacro
documents for hand files: numbers, strings, booleans, lists/tuples/dicts, arithmetic, comparisons,
`and/or/not`, `a if c else b`, indexing, properties (names looked up in xacro's symbol table),
`namespace.property`, and calls of a fixed set of functions (xacro's math functions plus `abs`,
`min`, `max`, `round`, `int`, `float`, `str`, `bool`, `len`). No attribute access on values, no
other calls, no comprehensions or lambdas. Sizes are bounded so `9**9**9`, `'x'*10**10` and
doubling properties fail at once instead of eating the machine.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from typing import Any

MAX_EXPRESSION_CHARS = 10_000
MAX_STRING_CHARS = 1_000_000  # any one expression or property value
MAX_SEQUENCE_ITEMS = 100_000
MAX_INT_BITS = 4096
MAX_AST_NODES = 2_000

_MATH_NAMES = (
    "acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "ceil", "copysign", "cos", "cosh", "degrees",
    "exp", "fabs", "floor", "fmod", "hypot", "isclose", "isfinite", "isinf", "isnan", "log", "log10", "log2",
    "pow", "radians", "sin", "sinh", "sqrt", "tan", "tanh", "trunc",
)
SAFE_FUNCTIONS: frozenset[Any] = frozenset(
    [getattr(math, n) for n in _MATH_NAMES] + [abs, min, max, round, int, float, str, bool, len]
)
"""The callables an expression may call, by identity (whatever name the file reaches them by)."""


class UnsafeExpressionError(ValueError):
    """An expression uses a construct outside the whitelist or exceeds a bound."""


_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow,
}
_CMPOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
    ast.GtE: operator.ge, ast.In: lambda a, b: a in b, ast.NotIn: lambda a, b: a not in b,
}


def short(expr: str, limit: int = 80) -> str:
    """The expression as quoted in messages, cut to `limit` characters."""
    return repr(expr if len(expr) <= limit else expr[:limit] + "…")


def _size(value: Any) -> int:
    return len(value) if isinstance(value, (str, bytes, list, tuple, dict)) else 0


def check_size(value: Any, expr: str) -> Any:
    """Refuse a value too big to be a hand description's property (bounded memory)."""
    if isinstance(value, str) and len(value) > MAX_STRING_CHARS:
        raise UnsafeExpressionError(f"expression {short(expr)} makes a string of {len(value)} characters "
                               f"(limit {MAX_STRING_CHARS})")
    if isinstance(value, (list, tuple, dict)) and len(value) > MAX_SEQUENCE_ITEMS:
        raise UnsafeExpressionError(f"expression {short(expr)} makes {len(value)} items (limit {MAX_SEQUENCE_ITEMS})")
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > MAX_INT_BITS:
        raise UnsafeExpressionError(f"expression {short(expr)} makes an integer of {value.bit_length()} bits "
                               f"(limit {MAX_INT_BITS})")
    return value


def _binop(op: ast.operator, a: Any, b: Any, expr: str) -> Any:
    fn = _BINOPS.get(type(op))
    if fn is None:
        raise UnsafeExpressionError(f"expression {short(expr)} uses the operator {type(op).__name__}, "
                                    "which is not allowed")
    if isinstance(op, ast.Pow) and isinstance(a, int) and isinstance(b, int) and b > 0:
        if max(abs(a).bit_length(), 1) * b > MAX_INT_BITS and abs(a) > 1:
            raise UnsafeExpressionError(f"expression {short(expr)}: {a}**{b} is too large (limit {MAX_INT_BITS} bits)")
    if isinstance(op, ast.Mod) and isinstance(a, str):
        raise UnsafeExpressionError(f"expression {short(expr)} formats a string with %, which is not allowed")
    if isinstance(op, ast.Mult):
        for seq, n in ((a, b), (b, a)):
            if _size(seq) and isinstance(n, int) and _size(seq) * n > MAX_STRING_CHARS:
                raise UnsafeExpressionError(f"expression {short(expr)} repeats a sequence {n} times (limit "
                                       f"{MAX_STRING_CHARS} characters)")
    if isinstance(op, ast.Add) and _size(a) + _size(b) > MAX_STRING_CHARS:
        raise UnsafeExpressionError(f"expression {short(expr)} makes a value longer than {MAX_STRING_CHARS}")
    return check_size(fn(a, b), expr)


class _Evaluator:
    """Walks one parsed expression; `lookup(name)` resolves properties (raising NameError)."""

    def __init__(self, expr: str, lookup: Callable[[str], Any], namespace_types: tuple[type, ...],
                 extra_functions: frozenset[Any]) -> None:
        self.expr = expr
        self.lookup = lookup
        self.namespace_types = namespace_types
        self.functions = SAFE_FUNCTIONS | extra_functions

    def refuse(self, what: str) -> UnsafeExpressionError:
        return UnsafeExpressionError(f"expression {short(self.expr)} {what}, which is not allowed in an "
                                     "untrusted hand file")

    def eval(self, node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return self.eval(node.body)
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float, str, bool, type(None))):
                raise self.refuse(f"uses the literal {node.value!r}")
            return check_size(node.value, self.expr)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.BinOp):
            return _binop(node.op, self.eval(node.left), self.eval(node.right), self.expr)
        if isinstance(node, ast.UnaryOp):
            v = self.eval(node.operand)
            if isinstance(node.op, ast.USub):
                return -v
            if isinstance(node.op, ast.UAdd):
                return +v
            if isinstance(node.op, ast.Not):
                return not v
            raise self.refuse("uses a bitwise operator")
        if isinstance(node, ast.BoolOp):
            result: Any = isinstance(node.op, ast.And)
            for value in node.values:
                result = self.eval(value)
                if (isinstance(node.op, ast.And) and not result) or (isinstance(node.op, ast.Or) and result):
                    return result
            return result
        if isinstance(node, ast.Compare):
            left = self.eval(node.left)
            for op, comp in zip(node.ops, node.comparators, strict=True):
                right = self.eval(comp)
                fn = _CMPOPS.get(type(op))
                if fn is None:
                    raise self.refuse("uses an identity comparison (is)")
                if not fn(left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.IfExp):
            return self.eval(node.body) if self.eval(node.test) else self.eval(node.orelse)
        if isinstance(node, (ast.List, ast.Tuple)):
            items = [self.eval(e) for e in node.elts]
            return check_size(items if isinstance(node, ast.List) else tuple(items), self.expr)
        if isinstance(node, ast.Dict):
            if any(k is None for k in node.keys):
                raise self.refuse("unpacks a dictionary")
            return {self.eval(k): self.eval(v) for k, v in zip(node.keys, node.values, strict=True)}  # type: ignore[arg-type]
        if isinstance(node, ast.Subscript):
            return self.subscript(node)
        if isinstance(node, ast.Attribute):
            return self.attribute(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        raise self.refuse(f"uses {type(node).__name__}")

    def name(self, ident: str) -> Any:
        if ident.startswith("_"):
            raise self.refuse(f"uses the private name {ident!r}")
        if ident in ("True", "true"):
            return True
        if ident in ("False", "false"):
            return False
        return self.lookup(ident)

    def attribute(self, node: ast.Attribute) -> Any:
        base = self.eval(node.value)
        if node.attr.startswith("_") or not isinstance(base, self.namespace_types):
            raise self.refuse(f"reads the attribute {node.attr!r} of a {type(base).__name__}")
        try:
            return base[node.attr]  # type: ignore[index]
        except KeyError:
            raise NameError(f"name {node.attr!r} is not defined") from None

    def subscript(self, node: ast.Subscript) -> Any:
        base = self.eval(node.value)
        if not isinstance(base, (str, list, tuple, dict)):
            raise self.refuse(f"indexes a {type(base).__name__}")
        if isinstance(node.slice, ast.Slice):
            parts = [None if p is None else self.eval(p) for p in (node.slice.lower, node.slice.upper,
                                                                   node.slice.step)]
            if not all(p is None or (isinstance(p, int) and not isinstance(p, bool)) for p in parts):
                raise self.refuse("slices with a non-integer bound")
            return base[slice(*parts)]
        return base[self.eval(node.slice)]

    def call(self, node: ast.Call) -> Any:
        fn = self.eval(node.func)
        if fn not in self.functions:
            name = ast.unparse(node.func)
            raise self.refuse(f"calls {name!r}, a {type(fn).__name__} (only the math functions, abs, min, max, "
                              "round, int, float, str, bool and len may be called)")
        if node.keywords:
            raise self.refuse("passes keyword arguments")
        args = [self.eval(a) for a in node.args]
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise self.refuse("unpacks arguments")
        if fn is int and args and isinstance(args[0], str) and len(args[0].strip()) > 600:
            raise UnsafeExpressionError(f"expression {short(self.expr)} converts a {len(args[0])}-digit number")
        return check_size(fn(*args), self.expr)


def evaluate(expr: str, lookup: Callable[[str], Any] | Mapping[str, Any],
             namespace_types: tuple[type, ...] = (), extra_functions: frozenset[Any] = frozenset()) -> Any:
    """Evaluate one xacro expression safely; UnsafeExpressionError for anything outside the whitelist.

    Name errors (undefined properties) propagate as NameError; arithmetic errors (ZeroDivisionError,
    OverflowError, ValueError from math) as themselves — xacro's caller turns them into messages.
    """
    text = expr.strip()
    if len(text) > MAX_EXPRESSION_CHARS:
        raise UnsafeExpressionError(f"expression of {len(text)} characters (limit {MAX_EXPRESSION_CHARS}): "
                               f"{short(text)}")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise UnsafeExpressionError(f"invalid expression {short(text)}: {exc.msg}") from None
    except (RecursionError, MemoryError, ValueError):
        raise UnsafeExpressionError(f"expression {short(text)} is nested too deeply") from None
    if sum(1 for _ in ast.walk(tree)) > MAX_AST_NODES:
        raise UnsafeExpressionError(f"expression {short(text)} has more than {MAX_AST_NODES} parts")
    lookup_fn: Callable[[str], Any]
    if isinstance(lookup, Mapping):
        table = lookup

        def lookup_fn(name: str) -> Any:
            try:
                return table[name]
            except KeyError:
                raise NameError(f"name {name!r} is not defined") from None
    else:
        lookup_fn = lookup
    try:
        return _Evaluator(text, lookup_fn, namespace_types, extra_functions).eval(tree)
    except RecursionError:
        raise UnsafeExpressionError(f"expression {short(text)} is nested too deeply") from None
