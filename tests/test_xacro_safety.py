"""xacro files are untrusted: expressions go through a whitelist evaluator, expansion is bounded."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from eegrasp.hand.xacro_eval import UnsafeExpressionError, evaluate
from tests.test_hand_inputs import SRDF, XACRO, assert_one_line_error, check_main


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "x.urdf.xacro"
    p.write_text(text)
    (tmp_path / "x.srdf").write_text(SRDF)
    return p


@pytest.mark.parametrize(
    ("expr", "needles"),
    [
        ("$(eval __import__('os'))", ["__import__"]),
        ("${'x'.format}", ["'format'", "str"]),
        ("${(lambda: 1)()}", ["Lambda"]),
        ("${python.sorted([2, 1])[0]}", ["python.sorted"]),
        ("${9**9**9}", ["9**9**9", "too large"]),
        ("${'x'*10**10}", ["10000000000 times"]),
        ("${int('9'*5000)}", ["5000-digit"]),
        ("$(env HOME)", ["environment variable"]),
        ("$(optenv HOME fallback)", ["environment variable"]),
        ("${" + "-" * 5000 + "1}", ["nested too deeply"]),
    ],
    ids=["eval-import", "str-attribute", "lambda", "python-ns-call", "pow-bomb", "repeat-bomb", "int-digits",
         "env", "optenv", "deep-unary"],
)
def test_unsafe_expression_refused(tmp_path: Path, capsys, expr: str, needles: list[str]) -> None:
    marker = tmp_path / "MARK"
    p = _write(tmp_path, XACRO.replace("${EXPR}", expr))
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, str(p), "refused", "--trust-xacro", *needles)
    assert not marker.exists()


def test_doubling_properties_bounded(tmp_path: Path, capsys) -> None:
    props = '<xacro:property name="p0" value="xxxxxxxxxx"/>' + "".join(
        f'<xacro:property name="p{i + 1}" value="${{p{i}}}${{p{i}}}"/>' for i in range(40))
    text = XACRO.replace('<link name="base"/>', props + '<link name="base"/>').replace("${EXPR}", "${1 if p40 else 0}")
    code, out, err = check_main(["check", str(_write(tmp_path, text))], capsys)
    assert_one_line_error(code, out, err, "1000000", "refused")


def test_macro_bomb_bounded(tmp_path: Path, capsys) -> None:
    macros = '<xacro:macro name="m0"><a/></xacro:macro>' + "".join(
        f'<xacro:macro name="m{i + 1}"><xacro:m{i}/><xacro:m{i}/></xacro:macro>' for i in range(30))
    text = XACRO.replace('<link name="base"/>', macros + '<xacro:m30/><link name="base"/>').replace("${EXPR}", "1")
    code, out, err = check_main(["check", str(_write(tmp_path, text))], capsys)
    assert_one_line_error(code, out, err, "5000 macro calls")


@pytest.mark.parametrize("body", ['<xacro:macro name="r"><xacro:r/></xacro:macro><xacro:r/>',
                                  '<xacro:include filename="x.urdf.xacro"/>'], ids=["macro", "include"])
def test_recursion_refused(tmp_path: Path, capsys, body: str) -> None:
    text = XACRO.replace('<link name="base"/>', body + '<link name="base"/>').replace("${EXPR}", "1")
    code, out, err = check_main(["check", str(_write(tmp_path, text))], capsys)
    assert_one_line_error(code, out, err, "xacro")


def test_safe_expressions_still_work(tmp_path: Path, capsys) -> None:
    expr = "${radians(45) * 2 + math.pi * 0 + (1 if len > 0.05 else 0) + $(eval 1 + 1) - 2}"
    p = _write(tmp_path, XACRO.replace("${EXPR}", expr))
    from eegrasp.hand import load_hand

    hand = load_hand(p)
    assert hand.joint("j").upper == pytest.approx(math.pi / 2 + 1)


def test_trust_xacro_runs_plain_xacro(tmp_path: Path, capsys) -> None:
    p = _write(tmp_path, XACRO.replace("${EXPR}", "${python.sorted([0.9, 0.3])[1]}"))
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, "python.sorted")
    code, out, err = check_main(["check", str(p), "--trust-xacro"], capsys)
    assert code == 0, err
    from eegrasp.hand import load_hand

    assert load_hand(p, trust_xacro=True).joint("j").upper == pytest.approx(0.9)


def test_profile_xacro_reference_is_safe_too(tmp_path: Path, capsys) -> None:
    _write(tmp_path, XACRO.replace("${EXPR}", "${python.sorted([0.9, 0.3])[1]}"))
    prof = tmp_path / "p.yaml"
    prof.write_text("name: xhand\nkinematics:\n  xacro: x.urdf.xacro\n  srdf: x.srdf\nopposing_finger: f2\n")
    code, out, err = check_main(["check", str(prof)], capsys)
    assert_one_line_error(code, out, err, "python.sorted", "--trust-xacro")
    code, out, err = check_main(["check", str(prof), "--trust-xacro"], capsys)
    assert code == 0, err


@pytest.mark.parametrize(
    ("expr", "value"),
    [("1 + 2 * 3", 7), ("2 ** 10", 1024), ("-x if x > 1 else x", -3), ("[1, 2, 3][1]", 2), ("'ab' + 'c'", "abc"),
     ("x in [1, 3]", True), ("not x == 3 or False", False), ("sin(0) + sqrt(16)", 4.0), ("{'a': 1}['a']", 1),
     ("'abc'[1:]", "bc"), ("max(1, x, 2)", 3), ("7 // 2 + 7 % 2", 4)],
)
def test_evaluator_computes(expr: str, value: object) -> None:
    assert evaluate(expr, {"x": 3, "sin": math.sin, "sqrt": math.sqrt, "max": max}) == value


@pytest.mark.parametrize(
    "expr",
    ["x.real", "().__class__", "[c for c in 'ab']", "f(1)", "'%s' % x", "x is None", "x << 2", "{**d}", "max(*x)",
     "b'x'", "2 ** 5000", "'ab' * 10 ** 7"],
)
def test_evaluator_refuses(expr: str) -> None:
    with pytest.raises(UnsafeExpressionError):
        evaluate(expr, {"x": 3, "f": print, "d": {}, "max": max})
