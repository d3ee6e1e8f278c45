"""The safe muParser coupling parser: precedence, values, exact derivatives, refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.hand.expr import Expression, ExpressionError

HERI_PROXIMAL = (
    "0.08519*2.71828^(-((x-0.9172)/0.1817)^2) + 21500000000000*2.71828^(-((x-32.2)/5.513)^2)"
    " + -714900*2.71828^(-((x--17.93)/4.61)^2) + 0.2555*2.71828^(-((x-0.7317)/1.105)^2)"
)


def heri_proximal_by_hand(x: float) -> float:
    """The same Gaussian sum written out in Python, base 2.71828 as a literal (not exp)."""
    b = 2.71828
    return (0.08519 * b ** (-(((x - 0.9172) / 0.1817) ** 2)) + 21500000000000 * b ** (-(((x - 32.2) / 5.513) ** 2))
            - 714900 * b ** (-(((x + 17.93) / 4.61) ** 2)) + 0.2555 * b ** (-(((x - 0.7317) / 1.105) ** 2)))


@pytest.mark.parametrize(
    ("text", "x", "expected"),
    [
        ("-x^2", 3.0, -9.0),            # ^ binds tighter than unary minus
        ("-2^2", 0.0, -4.0),
        ("x--17.93", 1.0, 18.93),       # x - (-17.93)
        ("2*-x", 2.0, -4.0),
        ("(x+1)^2", 2.0, 9.0),
        ("2^-1", 0.0, 0.5),
        ("1 - 2 - 3", 0.0, -4.0),       # left associative
        ("8/2/2", 0.0, 2.0),
        ("min(x, 2) + max(x, 2)", 5.0, 7.0),
        ("sqrt(abs(x))*sign(x)", -4.0, -2.0),
        ("ln(_e) + log10(100) + log2(8) + log(_e)", 0.0, 1 + 2 + 3 + 1),
        ("sin(_pi/2) + cos(0) + rint(2.6)", 0.0, 5.0),
        ("1.5e-3*x", 2.0, 3e-3),
    ],
)
def test_values_follow_muparser_precedence(text: str, x: float, expected: float) -> None:
    assert Expression.compile(text)(np.array([x]))[0] == pytest.approx(expected, rel=1e-12)


def test_heri_gaussian_sum_matches_hand_written_formula() -> None:
    e = Expression.compile(HERI_PROXIMAL)
    for x in (0.0, 0.3, 0.5, 0.9, 1.1):
        assert e(np.array([x]))[0] == pytest.approx(heri_proximal_by_hand(x), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(
    "text",
    [
        HERI_PROXIMAL,
        "-0.06965*x^5 + 0.4258*x^4 + -0.7659*x^3 +0.3528*x^2 + 0.4078*x + 0.007414",
        "sin(x)*exp(x) - cos(2*x)^2",
        "sqrt(x+2) + ln(x+3) + atan(x) + tanh(x) + x^x",
    ],
)
@settings(max_examples=40, deadline=None)
@given(x=st.floats(min_value=-0.9, max_value=1.3))
def test_derivative_matches_central_differences(text: str, x: float) -> None:
    e = Expression.compile(text)
    if "x^x" in text:
        x = abs(x) + 0.2
    h = 1e-6
    _, d = e.value_and_derivative(np.array([x]))
    fd = (e(np.array([x + h]))[0] - e(np.array([x - h]))[0]) / (2 * h)
    assert d[0] == pytest.approx(fd, rel=1e-5, abs=1e-6)


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('touch /tmp/eegrasp_pwned')",
        "os.system('x')",
        "exp(x).real",
        "y + 1",
        "x^2^3",
        "x ** 2",
        "lambda: 1",
        "x; 1",
        "foo(x)",
        "min(x)",
        "",
        "(x",
        "x)",
        "1 < 2",
        "'abc'",
    ],
)
def test_refused_at_parse_time(text: str) -> None:
    with pytest.raises(ExpressionError):
        Expression.compile(text)


def test_refusal_executes_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    with pytest.raises(ExpressionError):
        Expression.compile(f"__import__('os').system('touch {marker}')")
    assert not marker.exists()


def test_deep_nesting_is_bounded() -> None:
    with pytest.raises(ExpressionError):
        Expression.compile("(" * 500 + "x" + ")" * 500)
    assert math.isfinite(Expression.compile("((((x))))")(np.array([1.0]))[0])


@pytest.mark.parametrize(
    "text",
    ["x", "x^1", "2*x", "x*2", "x^3", "x^-2", "2-x", "x/4", "-x + 1",
     "0.3378*x^4 + -1.179*x^3 + 1.103*x^2 + 0.7363*x + 0.01468"],
)
def test_value_path_gives_the_derivative_paths_value_bit_for_bit_in_a_fresh_array(text: str) -> None:
    """The value-only closures (the couplings' hot path, with constants and the bare variable passed
    straight to the operators) compute exactly what the forward-mode closures do, and never hand back
    the caller's array."""
    e = Expression.compile(text)
    x = np.linspace(-1.5, 1.5, 41)
    v = e(x)
    assert v.tobytes() == e.value_and_derivative(x)[0].tobytes()
    v[:] = 7.0
    assert not np.any(x == 7.0)
