"""The strict YAML loader (eegrasp/textfile.py) on libyaml's composer and on PyYAML's pure-Python one.

libyaml composes in C, so aliases are refused by finding a node reached twice in the composed graph;
PyYAML's composer refuses the alias event. Both must read every shipped document to the same value
and refuse the same hostile ones with one line.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from eegrasp import textfile
from eegrasp.errors import InputError

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted([*REPO.glob("profiles/*.yaml"), *REPO.glob("objects/*.yaml")])

LAUGHS = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 10))  # 9^9 'lol' once expanded


@pytest.fixture(params=["libyaml", "python"])
def loader(request, monkeypatch):
    """Run the test with the libyaml-backed loader and with the pure-Python fallback."""
    if request.param == "libyaml" and not getattr(yaml, "__with_libyaml__", False):
        pytest.skip("PyYAML was built without libyaml")
    if request.param == "python":
        monkeypatch.delattr(yaml, "CSafeLoader", raising=False)
    monkeypatch.setattr(textfile, "_LOADERS", {})
    return request.param


def test_shipped_documents_read_the_same(loader) -> None:
    assert SHIPPED
    for p in SHIPPED:
        text = p.read_text()
        assert textfile.parse_yaml(text, p) == yaml.safe_load(text), p.name


def test_alias_bomb_refused(loader) -> None:
    with pytest.raises(InputError, match="aliases"):
        textfile.parse_yaml(LAUGHS, "bomb.yaml")


@pytest.mark.parametrize("text", ["a: &x [1]\nb: *x\n", "- &a [1]\n- [*a]\n"])
def test_alias_refused_with_the_file_and_line(loader, text) -> None:
    with pytest.raises(InputError) as exc:
        textfile.parse_yaml(text, "f.yaml")
    msg = str(exc.value)
    assert msg.startswith("f.yaml: line ") and "aliases" in msg and "\n" not in msg


def test_anchor_without_alias_is_fine(loader) -> None:
    assert textfile.parse_yaml("a: &x [1, 2]\nb: 3\n", "f.yaml") == {"a": [1, 2], "b": 3}


def test_duplicate_key_names_both_lines(loader) -> None:
    with pytest.raises(InputError, match=r"line 3, column 1: .*duplicate key 'a' \(first on line 1\)"):
        textfile.parse_yaml("a: 1\nb: 2\na: 3\n", "f.yaml")


def test_sequence_keys_become_tuples(loader) -> None:
    assert textfile.parse_yaml("[finger_2, thumb]: 1\n", "r.yaml", sequence_keys=True) == {("finger_2", "thumb"): 1}
    with pytest.raises(InputError, match="unhashable key"):
        textfile.parse_yaml("[finger_2, thumb]: 1\n", "r.yaml")


def test_python_tags_refused(loader) -> None:
    with pytest.raises(InputError, match="could not determine a constructor"):
        textfile.parse_yaml("a: !!python/object/apply:os.system [true]\n", "f.yaml")


def test_exponent_floats_without_a_dot_are_numbers(loader) -> None:
    """YAML 1.2 floats (1e5, 3e-3) read as numbers; PyYAML's YAML 1.1 rules left them text, which every
    number field then refused ("expected a number, got '3e-3'")."""
    text = "a: [3e-3, 1e5, 2.5E4, -1e-2, +2e3, .5e1, 3.0e-3, 12, 1.5, x1e5, 1e, '1e5', 0x1f]\n"
    assert yaml.safe_load(text)["a"][:2] == ["3e-3", "1e5"]  # what YAML 1.1 alone gives
    got = textfile.parse_yaml(text, "f.yaml")["a"]
    assert got == [0.003, 100000.0, 25000.0, -0.01, 2000.0, 5.0, 0.003, 12, 1.5, "x1e5", "1e", "1e5", 31]
    assert all(type(v) is float for v in got[:7])
    for sq in (False, True):  # the ROSEE reader's loader too
        assert textfile.parse_yaml("JointPos: {m: [1e-1]}\n", "r.yaml", sequence_keys=sq) == {"JointPos": {"m": [0.1]}}
