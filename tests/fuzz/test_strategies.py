"""Property tests for every reader: whatever a hostile file holds, the reader returns a value or raises
`InputError` with one line (exit 2 on the CLI) — never another exception, never a write, never code.

Documents are valid files with one part replaced by an arbitrary value (wrong types, NaN, huge or
negative numbers, long strings, nesting), drawn by hypothesis with a fixed seed (derandomize) so a
run is reproducible. The CLI-level contract (one stderr line, exit codes, files) is
`test_corpus.py`'s.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eegrasp.errors import InputError
from tests.conftest import OBJECTS, PROFILES, REPO
from tests.fuzz.contract import MARKER, snapshot

FUZZ = settings(max_examples=20, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

scalars = (st.none() | st.booleans() | st.integers(min_value=-(10**30), max_value=10**30)
           | st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0, -1, 1e-300, 1e300, 10**4000])
           | st.text(max_size=12) | st.sampled_from(["", "nan", "-inf", "1e999", "palm", MARKER, "${x}", "../"]))
values = st.recursive(scalars, lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=6), c, max_size=3),
                      max_leaves=8)


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every place in a JSON-like document (dict keys and list indices)."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


def _replace(doc: Any, path: tuple[Any, ...], value: Any, delete: bool) -> Any:
    if not path:
        return value
    doc = json.loads(json.dumps(doc))
    cur = doc
    for k in path[:-1]:
        cur = cur[k]
    if delete:
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    return doc


@st.composite
def mutated(draw: st.DrawFn, base: Any) -> Any:
    """`base` with one place replaced by an arbitrary value, or deleted."""
    paths = _paths(base)
    path = draw(st.sampled_from(paths))
    delete = bool(path) and draw(st.booleans()) and draw(st.booleans())
    return _replace(base, path, draw(values), delete)


def reader_contract(fn: Any, *args: Any) -> Any:
    """Call a reader: a value or a one-line InputError; no files written in the folder, no marker."""
    folder = Path(args[0]).parent
    before = snapshot(folder)
    try:
        fn(*args)
    except InputError as exc:
        assert exc.message and "\n" not in exc.message
    assert snapshot(folder) == before
    assert not (folder / MARKER).exists()


def _dump_yaml(doc: Any) -> str:
    try:
        return yaml.safe_dump(doc, allow_unicode=True)
    except (ValueError, OverflowError):  # e.g. 4000-digit integers
        return json.dumps(doc, default=str)


def _folder() -> Path:
    return Path(tempfile.mkdtemp(prefix="eegrasp-fuzz-"))


PROFILE = yaml.safe_load((PROFILES / "two_finger.yaml").read_text())
OBJECT = yaml.safe_load((OBJECTS / "ellipsoid.yaml").read_text())


@FUZZ
@given(doc=mutated(PROFILE))
def test_profile_reader(doc: Any) -> None:
    from eegrasp.hand import load_hand

    p = _folder() / "p.yaml"
    p.write_text(_dump_yaml(doc))
    reader_contract(load_hand, p)


@FUZZ
@given(doc=mutated(OBJECT))
def test_object_reader(doc: Any) -> None:
    from eegrasp.objects.io import load_object

    p = _folder() / "o.yaml"
    p.write_text(_dump_yaml(doc))
    reader_contract(load_object, p)


URDF_FIELDS = {"xyz": "0.05 0 0", "rpy": "0 0 0", "axis": "0 0 1", "lower": "0", "upper": "1", "type": "revolute",
               "box": "0.01 0.01 0.01", "parent": "base", "child": "tip2", "mimic": "j", "mult": "1", "radius": "0.01"}
URDF = """<robot name="m"><link name="base"/>
<link name="tip"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<link name="tip2"><collision><origin xyz="0 0 0" rpy="{rpy}"/><geometry><box size="{box}"/></geometry></collision>
<collision><geometry><sphere radius="{radius}"/></geometry></collision></link>
<joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
<limit lower="0" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="{type}"><parent link="{parent}"/><child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/>
<axis xyz="{axis}"/><limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/>
<mimic joint="{mimic}" multiplier="{mult}"/></joint></robot>"""
SRDF = ('<robot name="m"><group name="f1"><chain base_link="base" tip_link="tip"/></group>'
        '<group name="f2"><chain base_link="base" tip_link="tip2"/></group></robot>')
attr_text = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters='"<>&'),
                    max_size=30) | st.sampled_from(["nan", "1e308 0 0", "-1e309", "0 0 0", "1 2", "tip", "base", ""])


@FUZZ
@given(field=st.sampled_from(sorted(URDF_FIELDS)), value=attr_text)
def test_urdf_reader(field: str, value: str) -> None:
    from eegrasp.hand import load_hand

    d = _folder()
    (d / "m.urdf").write_text(URDF.format(**{**URDF_FIELDS, field: value}))
    (d / "m.srdf").write_text(SRDF)
    reader_contract(load_hand, d / "m.urdf")


names = st.sampled_from(["base", "tip", "tip2", "f1", "f2", "nope", ""])


@FUZZ
@given(groups=st.lists(st.tuples(names, st.lists(st.tuples(st.sampled_from(["chain", "link", "joint", "group"]),
                                                           names, names), max_size=3)), max_size=4),
       ee=st.none() | names)
def test_srdf_reader(groups: list[tuple[str, list[tuple[str, str, str]]]], ee: str | None) -> None:
    from eegrasp.hand import load_hand

    def item(kind: str, a: str, b: str) -> str:
        return {"chain": f'<chain base_link="{a}" tip_link="{b}"/>', "link": f'<link name="{a}"/>',
                "joint": f'<joint name="{a}"/>', "group": f'<group name="{a}"/>'}[kind]

    body = "".join(f'<group name="{g}">' + "".join(item(*i) for i in items) + "</group>" for g, items in groups)
    if ee is not None:
        body += f'<end_effector name="e" group="{ee}" parent_link="base"/>'
    d = _folder()
    (d / "m.urdf").write_text(URDF.format(**URDF_FIELDS))
    (d / "m.srdf").write_text(f'<robot name="m">{body}</robot>')
    reader_contract(load_hand, d / "m.urdf")


tokens = st.sampled_from(["1", "2.5", "x", "len", "pi", "(", ")", "+", "-", "*", "**", "/", "//", "%", "9", "'a'",
                          "[", "]", ",", ".", "__class__", "format", "sin", "python", "xacro", "load_yaml", "if",
                          "else", "not", "and", "lambda", ":", "==", "<", "{", "}", "True", "10**10", "math"])


@FUZZ
@given(expr=st.lists(tokens, min_size=1, max_size=12).map(" ".join))
def test_xacro_expressions(expr: str) -> None:
    from eegrasp.hand.xacro_io import expand_xacro

    d = _folder()
    p = d / "x.urdf.xacro"
    text = ('<robot xmlns:xacro="http://ros.org/wiki/xacro" name="x"><xacro:property name="x" value="3"/>'
            '<xacro:property name="len" value="0.1"/><link name="a" v="${' + expr.replace('"', "'")
            + '}"/></robot>')
    p.write_text(text)
    reader_contract(expand_xacro, p, {})


coords = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, 1e-9, 1e300, -1e300])


@FUZZ
@given(verts=st.lists(st.tuples(coords, coords, coords), min_size=0, max_size=6),
       faces=st.lists(st.tuples(*[st.integers(-8, 8)] * 3), max_size=4),
       scale=st.sampled_from(["1 1 1", "0.001 0.001 0.001", "1e300 1 1", "-1 1 1", "nan 1 1"]))
def test_mesh_reader(verts: list[tuple[float, float, float]], faces: list[tuple[int, int, int]], scale: str) -> None:
    from eegrasp.hand import load_hand

    d = _folder()
    obj = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in verts) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces)
    (d / "m.obj").write_text(obj)
    (d / "m.urdf").write_text(URDF.format(**URDF_FIELDS).replace('<box size="0.01 0.01 0.01"/>',
                                                                  f'<mesh filename="m.obj" scale="{scale}"/>', 1))
    (d / "m.srdf").write_text(SRDF)
    reader_contract(load_hand, d / "m.urdf")


@pytest.fixture(scope="module")
def two_finger_hand_and_primitives() -> tuple[Any, Any]:
    from eegrasp.hand import load_hand
    from eegrasp.primitives import extract_primitives
    from eegrasp.primitives.extract import ExtractSettings
    from eegrasp.primitives.io import dumps_set

    hand = load_hand(PROFILES / "two_finger.yaml")
    pset = extract_primitives(hand, ExtractSettings(samples_tight=50, samples_loose=50, samples_loose_distance=50,
                                                    samples_multi=50, grid_points=5))
    return hand, json.loads(dumps_set(pset))


@FUZZ
@given(data=st.data())
def test_primitives_reader(two_finger_hand_and_primitives: tuple[Any, Any], data: st.DataObject) -> None:
    from eegrasp.primitives import load_primitives

    hand, doc = two_finger_hand_and_primitives
    p = _folder() / "p.json"
    p.write_text(json.dumps(data.draw(mutated(doc)), default=str))
    reader_contract(load_primitives, p, hand)


PLAN = json.loads((REPO / "tests" / "data" / "plan_heri_ok.json").read_text())


def _plan_readers() -> list[Any]:
    from eegrasp.sim.plan_input import read_plan

    readers = [read_plan]
    try:
        from eegrasp.driver.plan_input import load_plan  # type: ignore[attr-defined]

        readers.append(load_plan)
    except ImportError:
        pass
    return readers


@FUZZ
@given(doc=mutated(PLAN))
def test_plan_readers(doc: Any) -> None:
    p = _folder() / "plan.json"
    p.write_text(json.dumps(doc, default=str))
    for reader in _plan_readers():
        reader_contract(reader, p)


@FUZZ
@given(samples=st.integers(-(10**6), 10**7), cone=st.integers(-5, 10**6), gap=coords, seed=st.integers(-5, 2**70),
       method=st.sampled_from(["exact", "milp", "bogus", ""]))
def test_plan_options(samples: int, cone: int, gap: float, seed: int, method: str) -> None:
    from eegrasp.planner.pipeline import PlanSettings

    try:
        s = PlanSettings(samples=samples, cone_edges=cone, gap=gap, seed=seed, contact_method=method)  # type: ignore[arg-type]
    except InputError as exc:
        assert "\n" not in exc.message and exc.message.startswith("--")
        return
    assert 2 <= s.samples <= 10_000 and 3 <= s.cone_edges <= 64 and math.isfinite(s.gap)


@FUZZ
@given(counts=st.lists(st.integers(-5, 10**9), min_size=4, max_size=4), grid=st.integers(-3, 10**5),
       dof=st.integers(-3, 100), seed=st.integers(-5, 2**70))
def test_extract_options(counts: list[int], grid: int, dof: int, seed: int) -> None:
    from eegrasp.primitives.extract import ExtractSettings

    try:
        s = ExtractSettings(seed=seed, samples_tight=counts[0], samples_loose=counts[1],
                            samples_loose_distance=counts[2], samples_multi=counts[3], grid_points=grid,
                            grid_max_dof=dof)
    except InputError as exc:
        assert "\n" not in exc.message and exc.message.startswith("--")
        return
    assert s.grid_points ** s.grid_max_dof <= 2_000_000 and max(counts) <= 200_000


@FUZZ
@given(text=st.text(max_size=60) | st.lists(scalars.map(str), max_size=8).map(",".join))
def test_cli_lists(text: str) -> None:
    from eegrasp.cli.common import parse_packages
    from eegrasp.cli.plan import parse_wrench
    from eegrasp.objects.io import parse_pose

    for fn, arg in ((parse_wrench, text), (parse_pose, text), (parse_packages, [text])):
        try:
            fn(arg)  # type: ignore[operator]
        except InputError as exc:
            assert exc.message and "\n" not in exc.message
