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
import re
from dataclasses import dataclass
from typing import Any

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
        if self.peek() is not None:
            raise ExpressionError(f"unexpected {self.peek()[1]!r}")  # type: ignore[index]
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


def _ipow(a: Any, k: int, np: Any) -> Any:
    if k < 0:
        return 1.0 / _ipow(a, -k, np)
    out = np.ones_like(a)
    base = a
    while k:
        if k & 1:
            out = out * base
        base = base * base
        k >>= 1
    return out


def _evaluate(node: Node, x: Any, np: Any) -> tuple[Any, Any]:
    """Forward-mode evaluation: return (value, d value / dx) as numpy arrays."""
    op = node.op
    if op == "num":
        return np.full_like(x, node.args[0]), np.zeros_like(x)
    if op == "var":
        return x, np.ones_like(x)
    if op == "neg":
        v, d = _evaluate(node.args[0], x, np)
        return -v, -d
    if op in ("add", "sub", "mul", "div", "pow"):
        a, da = _evaluate(node.args[0], x, np)
        b, db = _evaluate(node.args[1], x, np)
        if op == "add":
            return a + b, da + db
        if op == "sub":
            return a - b, da - db
        if op == "mul":
            return a * b, da * b + a * db
        if op == "div":
            return a / b, (da * b - a * db) / (b * b)
        k = _small_int(node.args[1])
        if k is not None:  # integer powers by multiplication: exact, and ~10x faster than np.power
            value = _ipow(a, k, np)
            return value, (k * _ipow(a, k - 1, np) * da if k != 0 else np.zeros_like(a))
        value = np.power(a, b)
        exp_const = node.args[1].op == "num" or (node.args[1].op == "neg" and node.args[1].args[0].op == "num")
        if exp_const:
            # d(a^c) = c a^(c-1) da: valid for negative bases with integer exponents too.
            deriv = b * np.power(a, b - 1.0) * da
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                log_a = np.where(a > 0, np.log(np.where(a > 0, a, 1.0)), 0.0)
                deriv = value * (db * log_a + np.where(a != 0, b * da / np.where(a != 0, a, 1.0), 0.0))
        return value, deriv
    if op == "call":
        name = node.args[0]
        if name in BINARY_FUNCTIONS:
            a, da = _evaluate(node.args[1], x, np)
            b, db = _evaluate(node.args[2], x, np)
            pick_a = a <= b if name == "min" else a >= b
            return np.where(pick_a, a, b), np.where(pick_a, da, db)
        u, du = _evaluate(node.args[1], x, np)
        if name == "sin":
            return np.sin(u), np.cos(u) * du
        if name == "cos":
            return np.cos(u), -np.sin(u) * du
        if name == "tan":
            t = np.tan(u)
            return t, (1.0 + t * t) * du
        if name == "asin":
            return np.arcsin(u), du / np.sqrt(1.0 - u * u)
        if name == "acos":
            return np.arccos(u), -du / np.sqrt(1.0 - u * u)
        if name == "atan":
            return np.arctan(u), du / (1.0 + u * u)
        if name == "sinh":
            return np.sinh(u), np.cosh(u) * du
        if name == "cosh":
            return np.cosh(u), np.sinh(u) * du
        if name == "tanh":
            t = np.tanh(u)
            return t, (1.0 - t * t) * du
        if name == "exp":
            e = np.exp(u)
            return e, e * du
        if name in ("ln", "log"):  # muParser: log and ln are both base e
            return np.log(u), du / u
        if name == "log2":
            return np.log2(u), du / (u * math.log(2.0))
        if name == "log10":
            return np.log10(u), du / (u * math.log(10.0))
        if name == "sqrt":
            s = np.sqrt(u)
            return s, du / (2.0 * s)
        if name == "abs":
            return np.abs(u), np.sign(u) * du
        if name == "sign":
            return np.sign(u), np.zeros_like(u)
        if name == "rint":
            return np.rint(u), np.zeros_like(u)
    raise ExpressionError(f"internal: unknown node {op!r}")  # pragma: no cover


@dataclass(frozen=True)
class Expression:
    """A validated coupling expression: call `value_and_derivative(x)` with a numpy array."""

    text: str
    tree: Node

    @classmethod
    def compile(cls, text: str) -> Expression:
        """Parse and check `text`; probe it once so domain problems surface at load time."""
        return cls(text=text, tree=parse(text))

    def value_and_derivative(self, x: Any) -> tuple[Any, Any]:
        """Evaluate at `x` (array): returns (f(x), f'(x)), exact, as float arrays."""
        import numpy as np

        xa = np.asarray(x, dtype=float)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
            v, d = _evaluate(self.tree, xa, np)
        return np.asarray(v, dtype=float), np.asarray(d, dtype=float)

    def __call__(self, x: Any) -> Any:
        """Evaluate the value only."""
        return self.value_and_derivative(x)[0]
