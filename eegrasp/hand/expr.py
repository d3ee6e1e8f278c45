"""A safe parser for muParser coupling expressions (`nlFunPos`), with exact derivatives.

The URDFs of the ROS End-Effector framework describe nonlinear mimic couplings as muParser
expressions in `x`. Nothing from a file is ever passed to `eval`: a tokenizer and a
recursive-descent parser build a small tree of whitelisted nodes, evaluated with numpy in
forward mode so each evaluation returns the value and its exact derivative d/dx.

Grammar (muParser precedence): `+ -` < `* /` < unary `±` < `^`, so `-a^2 = -(a^2)` and
`x--17.93 = x - (-17.93)`. Chained `a^b^c` is rejected as ambiguous. Names: `x`, `_pi`, `_e`
and the functions in `FUNCTIONS`; anything else is refused at parse time.
"""

from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike

MAX_LENGTH = 4096
MAX_DEPTH = 64

CONSTANTS = {"_pi": math.pi, "_e": math.e}
UNARY_FUNCTIONS = (
    "sin cos tan asin acos atan sinh cosh tanh exp ln log log2 log10 sqrt abs sign rint".split()
)
BINARY_FUNCTIONS = ("min", "max")
FUNCTIONS = (*UNARY_FUNCTIONS, *BINARY_FUNCTIONS)

_TOKEN = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>[-+*/^(),]))"
)


class ExpressionError(ValueError):
    """An expression that is not valid muParser or uses a name outside the whitelist."""


@dataclass(frozen=True)
class Node:
    """One node of a parsed expression: `op` in num|var|neg|add|sub|mul|div|pow|call."""

    op: str
    args: tuple[Any, ...] = ()


def _tokenize(text: str) -> list[tuple[str, str]]:
    tokens: list[tuple[str, str]] = []
    pos = 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            bad = text[pos:].lstrip()[:1]
            raise ExpressionError(f"unexpected character {bad!r} at position {pos}")
        kind = m.lastgroup
        assert kind is not None
        tokens.append((kind, m.group(kind)))
        pos = m.end()
    return tokens


class _Parser:
    def __init__(self, text: str) -> None:
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> tuple[str, str] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self, value: str | None = None) -> tuple[str, str]:
        tok = self.peek()
        if tok is None:
            raise ExpressionError("unexpected end of expression")
        if value is not None and tok[1] != value:
            raise ExpressionError(f"expected {value!r}, found {tok[1]!r}")
        self.i += 1
        return tok

    def _enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested deeper than {MAX_DEPTH} levels")

    def parse(self) -> Node:
        if not self.tokens:
            raise ExpressionError("empty expression")
        node = self.additive()
        extra = self.peek()
        if extra is not None:
            raise ExpressionError(f"unexpected {extra[1]!r}")
        return node

    def additive(self) -> Node:
        self._enter()
        node = self.multiplicative()
        while (tok := self.peek()) is not None and tok[1] in "+-" and tok[0] == "op":
            self.take()
            rhs = self.multiplicative()
            node = Node("add" if tok[1] == "+" else "sub", (node, rhs))
        self.depth -= 1
        return node

    def multiplicative(self) -> Node:
        node = self.unary()
        while (tok := self.peek()) is not None and tok[0] == "op" and tok[1] in "*/":
            self.take()
            rhs = self.unary()
            node = Node("mul" if tok[1] == "*" else "div", (node, rhs))
        return node

    def unary(self) -> Node:
        tok = self.peek()
        if tok is not None and tok[0] == "op" and tok[1] in "+-":
            self.take()
            self._enter()
            operand = self.unary()
            self.depth -= 1
            return Node("neg", (operand,)) if tok[1] == "-" else operand
        return self.power()

    def power(self) -> Node:
        base = self.atom()
        tok = self.peek()
        if tok is not None and tok == ("op", "^"):
            self.take()
            exponent = self.power_operand()
            nxt = self.peek()
            if nxt is not None and nxt == ("op", "^"):
                raise ExpressionError("chained '^' (a^b^c) is ambiguous: add parentheses")
            return Node("pow", (base, exponent))
        return base

    def power_operand(self) -> Node:
        tok = self.peek()
        if tok is not None and tok[0] == "op" and tok[1] in "+-":
            self.take()
            operand = self.power_operand()
            return Node("neg", (operand,)) if tok[1] == "-" else operand
        return self.atom()

    def atom(self) -> Node:
        kind, value = self.take()
        if kind == "num":
            return Node("num", (float(value),))
        if kind == "name":
            if value == "x":
                return Node("var")
            if value in CONSTANTS:
                return Node("num", (CONSTANTS[value],))
            if value in FUNCTIONS:
                self.take("(")
                self._enter()
                args = [self.additive()]
                while self.peek() == ("op", ","):
                    self.take()
                    args.append(self.additive())
                self.take(")")
                self.depth -= 1
                want = 2 if value in BINARY_FUNCTIONS else 1
                if len(args) != want:
                    raise ExpressionError(f"{value}() takes {want} argument(s), got {len(args)}")
                return Node("call", (value, *args))
            allowed = ", ".join(("x", *CONSTANTS, *FUNCTIONS))
            raise ExpressionError(f"name {value!r} is not allowed (allowed: {allowed})")
        if value == "(":
            self._enter()
            node = self.additive()
            self.take(")")
            self.depth -= 1
            return node
        raise ExpressionError(f"unexpected {value!r}")


def parse(text: str) -> Node:
    """Parse a muParser expression in `x` into a whitelisted tree, or raise ExpressionError."""
    if not isinstance(text, str):
        raise ExpressionError("expression must be a string")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    allowed = {"x", *CONSTANTS, *FUNCTIONS}
    for m in re.finditer(r"(?<![0-9.eE])[A-Za-z_][A-Za-z0-9_]*", text):
        if m.group(0) not in allowed:
            names = ", ".join(sorted(allowed))
            raise ExpressionError(f"name {m.group(0)!r} is not allowed (allowed: {names})")
    return _Parser(text).parse()


def _small_int(node: Node) -> int | None:
    """The exponent as a small integer when it is a literal like 2 or -3, else None."""
    sign = 1
    if node.op == "neg":
        sign, node = -1, node.args[0]
    if node.op == "num" and float(node.args[0]).is_integer() and abs(node.args[0]) <= 16:
        return sign * int(node.args[0])
    return None


def _ipow(a: Any, k: int) -> Any:
    """a**k for a small integer k by repeated multiplication (exact, and much faster than np.power):
    binary powering, the first factor taken as is (1·y is y, bit for bit)."""
    if k < 0:
        return 1.0 / _ipow(a, -k)
    if k == 0:
        return 1.0
    out: Any = None
    base = a
    while k:
        if k & 1:
            out = base if out is None else out * base
        k >>= 1
        if k:
            base = base * base
    return out


def _full(np: Any, v: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A fresh float array of `shape` holding v (a scalar or an array of that shape: a closure may
    return its input itself, so the result is always a copy)."""
    a = np.asarray(v, dtype=float)
    return a.copy() if a.shape == shape else np.broadcast_to(a, shape).copy()


# Each function: (value(u), derivative(u)) for the unary whitelist.
def _unary_table(np: Any) -> dict[str, Any]:
    def log_(u: Any) -> tuple[Any, Any]:
        return np.log(u), 1.0 / u

    return {
        "sin": lambda u: (np.sin(u), np.cos(u)),
        "cos": lambda u: (np.cos(u), -np.sin(u)),
        "tan": lambda u: (np.tan(u), 1.0 + np.tan(u) ** 2),
        "asin": lambda u: (np.arcsin(u), 1.0 / np.sqrt(1.0 - u * u)),
        "acos": lambda u: (np.arccos(u), -1.0 / np.sqrt(1.0 - u * u)),
        "atan": lambda u: (np.arctan(u), 1.0 / (1.0 + u * u)),
        "sinh": lambda u: (np.sinh(u), np.cosh(u)),
        "cosh": lambda u: (np.cosh(u), np.sinh(u)),
        "tanh": lambda u: (np.tanh(u), 1.0 - np.tanh(u) ** 2),
        "exp": lambda u: (np.exp(u), np.exp(u)),
        "ln": log_,
        "log": log_,  # muParser: log and ln are both base e
        "log2": lambda u: (np.log2(u), 1.0 / (u * math.log(2.0))),
        "log10": lambda u: (np.log10(u), 1.0 / (u * math.log(10.0))),
        "sqrt": lambda u: (np.sqrt(u), 0.5 / np.sqrt(u)),
        "abs": lambda u: (np.abs(u), np.sign(u)),
        "sign": lambda u: (np.sign(u), 0.0 * u),
        "rint": lambda u: (np.rint(u), 0.0 * u),
    }


Compiled = Any  # a float (constant sub-expression) or a callable x -> (value, derivative)


def _compile(node: Node, np: Any, table: dict[str, Any]) -> Compiled:
    """Compile a tree to forward-mode closures, folding constant sub-expressions to floats."""
    op = node.op
    if op == "num":
        return float(node.args[0])
    if op == "var":
        return lambda x: (x, 1.0)
    if op == "neg":
        a = _compile(node.args[0], np, table)
        if not callable(a):
            return -a
        return lambda x: tuple(-t for t in a(x))
    if op == "call":
        name = node.args[0]
        if name in BINARY_FUNCTIONS:
            a = _compile(node.args[1], np, table)
            b = _compile(node.args[2], np, table)
            if not callable(a) and not callable(b):
                return float(min(a, b) if name == "min" else max(a, b))
            fa = a if callable(a) else (lambda x, c=a: (c, 0.0))
            fb = b if callable(b) else (lambda x, c=b: (c, 0.0))

            def minmax(x: Any) -> tuple[Any, Any]:
                va, da = fa(x)
                vb, db = fb(x)
                pick = (va <= vb) if name == "min" else (va >= vb)
                return np.where(pick, va, vb), np.where(pick, da, db)

            return minmax
        f = table[name]
        u = _compile(node.args[1], np, table)
        if not callable(u):
            return float(f(np.float64(u))[0])

        def call(x: Any) -> tuple[Any, Any]:
            vu, du = u(x)
            v, d = f(vu)
            return v, d * du

        return call
    a = _compile(node.args[0], np, table)
    b = _compile(node.args[1], np, table)
    ca, cb = not callable(a), not callable(b)
    if ca and cb:  # constant: evaluate with numpy scalars (inf/nan behave as at run time)
        x0 = np.float64(0.0)
        return float(_binary(op, node, lambda _x: (np.float64(a), 0.0), lambda _x: (np.float64(b), 0.0), np)(x0)[0])
    fa = (lambda x, c=a: (c, 0.0)) if ca else a
    fb = (lambda x, c=b: (c, 0.0)) if cb else b
    return _binary(op, node, fa, fb, np)


def _binary(op: str, node: Node, fa: Any, fb: Any, np: Any) -> Any:
    """Closure for one binary operator on two compiled operands (value, derivative)."""
    if op == "add":
        return lambda x: tuple(p + q for p, q in zip(fa(x), fb(x), strict=True))
    if op == "sub":
        return lambda x: tuple(p - q for p, q in zip(fa(x), fb(x), strict=True))
    if op == "mul":
        def mul(x: Any) -> tuple[Any, Any]:
            a, da = fa(x)
            b, db = fb(x)
            return a * b, da * b + a * db

        return mul
    if op == "div":
        def div(x: Any) -> tuple[Any, Any]:
            a, da = fa(x)
            b, db = fb(x)
            return a / b, (da * b - a * db) / (b * b)

        return div
    k = _small_int(node.args[1])
    if k is not None:
        def ipow(x: Any) -> tuple[Any, Any]:
            a, da = fa(x)
            return _ipow(a, k), (k * _ipow(a, k - 1) * da if k != 0 else 0.0 * a)

        return ipow

    def power(x: Any) -> tuple[Any, Any]:
        a, da = fa(x)
        b, db = fb(x)
        value = np.power(a, b)
        # d(a^b) = a^b (b' ln a + b a'/a), with the terms guarded where a ≤ 0 or a = 0
        a_arr = np.asarray(a, dtype=float)
        log_a = np.log(np.where(a_arr > 0, a_arr, 1.0))
        ratio = np.where(a_arr != 0, np.asarray(da, dtype=float) / np.where(a_arr != 0, a_arr, 1.0), 0.0)
        return value, value * (db * np.where(a_arr > 0, log_a, 0.0) + b * ratio)

    return power


def _compile_value(node: Node, np: Any, table: dict[str, Any]) -> Compiled:
    """Compile a tree to value-only closures x -> f(x) (constants folded): the coupling value path,
    which has no use for derivatives (the forward-mode closures cost about twice as much)."""
    op = node.op
    if op == "num":
        return float(node.args[0])
    if op == "var":
        return _identity
    if op == "neg":
        a = _compile_value(node.args[0], np, table)
        return -a if not callable(a) else (lambda x: -a(x))
    if op == "call":
        name = node.args[0]
        if name in BINARY_FUNCTIONS:
            a, b = (_compile_value(node.args[k], np, table) for k in (1, 2))
            if not callable(a) and not callable(b):
                return float(min(a, b) if name == "min" else max(a, b))
            fa = a if callable(a) else (lambda x, c=a: c)
            fb = b if callable(b) else (lambda x, c=b: c)
            pick = np.minimum if name == "min" else np.maximum
            return lambda x: pick(fa(x), fb(x))
        f = table[name]
        u = _compile_value(node.args[1], np, table)
        if not callable(u):
            return float(f(np.float64(u))[0])
        return lambda x: f(u(x))[0]
    a = _compile_value(node.args[0], np, table)
    b = _compile_value(node.args[1], np, table)
    if not callable(a) and not callable(b):
        return float(_compile(node, np, table))
    k = _small_int(node.args[1]) if op == "pow" and callable(a) else None
    if k is not None:
        return (lambda x: _ipow(x, k)) if a is _identity else (lambda x: _ipow(a(x), k))
    return _value_binary(np.power if op == "pow" else _OPS[op], a, b)


_OPS = {"add": operator.add, "sub": operator.sub, "mul": operator.mul, "div": operator.truediv}


def _identity(x: Any) -> Any:
    """The variable itself (recognised by identity, so its users skip the call)."""
    return x


def _value_binary(fn: Any, a: Any, b: Any) -> Any:
    """x -> fn(a(x), b(x)) with a constant operand or the bare variable passed as is (the same
    operation on the same operands as the general closure, one or two calls fewer)."""
    if not callable(b):
        return (lambda x: fn(x, b)) if a is _identity else (lambda x: fn(a(x), b))
    if not callable(a):
        return (lambda x: fn(a, x)) if b is _identity else (lambda x: fn(a, b(x)))
    return lambda x: fn(a(x), b(x))


@dataclass(frozen=True)
class Expression:
    """A validated coupling expression: call `value_and_derivative(x)` with a numpy array."""

    text: str
    tree: Node

    @classmethod
    def compile(cls, text: str) -> Expression:
        """Parse and check `text`, then compile it to numpy closures (constants folded)."""
        expr = cls(text=text, tree=parse(text))
        expr._with_derivative  # noqa: B018 - compile now, at load time, not in the first kinematics call
        return expr

    @cached_property
    def _with_derivative(self) -> Compiled:
        """The closure x -> (value, derivative), built once from the tree (a derived cache, not a field)."""
        import numpy as np

        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            return _compile(self.tree, np, _unary_table(np))

    @cached_property
    def _value_only(self) -> Compiled:
        """The closure x -> value (no derivative computed), built once from the tree."""
        import numpy as np

        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            return _compile_value(self.tree, np, _unary_table(np))

    def value_and_derivative(self, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate at `x` (array): returns (f(x), f'(x)), exact, as float arrays of x's shape."""
        import numpy as np

        xa = np.asarray(x, dtype=float)
        fn = self._with_derivative
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            v, d = fn(xa) if callable(fn) else (fn, 0.0)
        return _full(np, v, xa.shape), _full(np, d, xa.shape)

    def __call__(self, x: ArrayLike) -> np.ndarray:
        """Evaluate the value only (value-only closures: no derivative is computed)."""
        import numpy as np

        xa = np.asarray(x, dtype=float)
        fn = self._value_only
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            v = fn(xa) if callable(fn) else fn
        return _full(np, v, xa.shape)
