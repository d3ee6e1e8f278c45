"""A corpus of hostile inputs, generated here (no blobs committed), each run through the CLI under
the contract of `tests/fuzz/contract.py`: bounded memory and time, one line, exit 2, nothing written.

One case per class the fuzz campaign of issue #10 found (and a few neighbours): code injection,
bombs (YAML aliases, XML entities, xacro expressions and macros), deep nesting, huge numbers,
special files, degenerate geometry, broken structure, bad options and bad output paths.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import OBJECTS, PROFILES, REPO, ROSEE
from tests.fuzz.contract import MARKER, assert_contract, run_cli_bounded, snapshot

TWO = str(PROFILES / "two_finger.yaml")
SPHERE = str(OBJECTS / "sphere.yaml")
PLAN_OK = REPO / "tests" / "data" / "plan_heri_ok.json"
LIMIT = '<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/>'
SRDF = ('<robot name="m"><group name="f1"><chain base_link="base" tip_link="tip"/></group>'
        '<group name="f2"><chain base_link="base" tip_link="tip2"/></group></robot>')
TET = "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


def urdf(tip_geometry: str = '<box size="0.01 0.01 0.01"/>', origin: str = "0.05 0 0", head: str = "",
         extra: str = "") -> str:
    """A two-finger URDF; the first tip's geometry, the second joint's origin and a DOCTYPE vary."""
    return f"""<?xml version="1.0"?>{head}
<robot name="m" xmlns:xacro="http://ros.org/wiki/xacro">{extra}<link name="base"/>
<link name="tip"><collision><geometry>{tip_geometry}</geometry></collision></link>
<link name="tip2"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<joint name="j" type="revolute"><parent link="base"/><child link="tip"/>{LIMIT}</joint>
<joint name="j2" type="revolute"><parent link="base"/><child link="tip2"/><origin xyz="{origin}"/>{LIMIT}</joint>
</robot>"""


def hand(d: Path, text: str, name: str = "m.urdf") -> list[str]:
    (d / name).write_text(text)
    (d / (name.split(".")[0] + ".srdf")).write_text(SRDF)
    return ["check", name]


def mesh_hand(d: Path, mesh: str, content: str | bytes, scale: str = "1 1 1") -> list[str]:
    (d / mesh).write_bytes(content.encode() if isinstance(content, str) else content)
    return hand(d, urdf(f'<mesh filename="{mesh}" scale="{scale}"/>'))


def profile(d: Path, text: str) -> list[str]:
    (d / "p.yaml").write_text(text)
    return ["check", "p.yaml"]


def obj(d: Path, text: str) -> list[str]:
    (d / "o.yaml").write_text(text)
    return ["plan", TWO, "o.yaml", "-o", "out.json"]


def plan_json(d: Path, text: str, command: str = "simulate") -> list[str]:
    (d / "plan.json").write_text(text)
    extra = ["--port", "/dev/null"] if command == "send" else ["--profile", str(PROFILES / "heri_ii.yaml")]
    return [command, "plan.json", *extra]


def _with_mass(mass: float) -> dict[str, Any]:
    doc = json.loads(PLAN_OK.read_text())
    doc["object"]["mass"] = mass
    return doc


def _bad_dae(d: Path) -> list[str]:
    daes = sorted(ROSEE.rglob("*.dae"))
    if not daes:
        pytest.skip("no reference COLLADA mesh")
    text = re.sub(r"<unit[^>]*/>", '<unit meter="0" name="x"/>', daes[0].read_text(errors="replace"), count=1)
    return mesh_hand(d, "u.dae", text)


def _fifo(d: Path, name: str) -> None:
    os.mkfifo(d / name)


ALIAS_BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi",
                                                                                           strict=True))
ENTITY_BOMB = ('<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">' + "".join(
    f'<!ENTITY {c} "{("&" + p + ";") * 10}">' for p, c in zip("abcdefgh", "bcdefghi", strict=True)) + "]>")
MACRO_BOMB = '<xacro:macro name="m0"><a/></xacro:macro>' + "".join(
    f'<xacro:macro name="m{i + 1}"><xacro:m{i}/><xacro:m{i}/></xacro:macro>' for i in range(30)) + "<xacro:m30/>"
DOUBLING = '<xacro:property name="p0" value="xxxxxxxxxx"/>' + "".join(
    f'<xacro:property name="p{i + 1}" value="${{p{i}}}${{p{i}}}"/>' for i in range(40)) + '<a b="${p40}"/>'
MARK_CMD = f"touch {MARKER}"

CASES: dict[str, Callable[[Path], list[str]]] = {
    # --- code execution
    "xacro-eval-import": lambda d: hand(d, urdf(extra=f"<a b=\"$(eval __import__('os').system('{MARK_CMD}'))\"/>"),
                                        "x.urdf.xacro"),
    "xacro-format-escape": lambda d: hand(d, urdf(extra="<a b=\"${'{0.__class__}'.format(1)}\"/>"), "x.urdf.xacro"),
    "xacro-load-yaml": lambda d: hand(d, urdf(extra="<a b=\"${xacro.load_yaml('/etc/passwd')}\"/>"), "x.urdf.xacro"),
    "xacro-env": lambda d: hand(d, urdf(extra='<a b="$(env HOME)"/>'), "x.urdf.xacro"),
    "yaml-python-tag": lambda d: profile(d, f'name: !!python/object/apply:os.system ["{MARK_CMD}"]\n'),
    "object-python-tag": lambda d: obj(d, f'name: !!python/object/apply:os.system ["{MARK_CMD}"]\n'),
    "profile-xacro-ref": lambda d: (hand(d, urdf(extra="<a b=\"${python.type(1)}\"/>"), "x.urdf.xacro"),
                                    profile(d, "name: x\nkinematics:\n  xacro: x.urdf.xacro\n  srdf: x.srdf\n"))[1],
    # --- bombs: memory and time
    "xacro-pow-bomb": lambda d: hand(d, urdf(extra='<a b="${9**9**9}"/>'), "x.urdf.xacro"),
    "xacro-repeat-bomb": lambda d: hand(d, urdf(extra="<a b=\"${'x'*10**10}\"/>"), "x.urdf.xacro"),
    "xacro-doubling": lambda d: hand(d, urdf(extra=DOUBLING), "x.urdf.xacro"),
    "xacro-macro-bomb": lambda d: hand(d, urdf(extra=MACRO_BOMB), "x.urdf.xacro"),
    "xacro-entity-bomb": lambda d: hand(d, urdf(head=ENTITY_BOMB, extra='<a b="&i;"/>'), "x.urdf.xacro"),
    "urdf-entity-bomb": lambda d: hand(d, urdf(head=ENTITY_BOMB, extra='<a b="&i;"/>')),
    "urdf-xxe": lambda d: hand(d, urdf(head='<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>',
                                       extra="<a>&x;</a>").replace("0.05 0 0", "&x;")),
    "yaml-alias-bomb": lambda d: profile(d, ALIAS_BOMB),
    "yaml-deep-nesting": lambda d: profile(d, "name: " + "[" * 20000 + "]" * 20000 + "\n"),
    "yaml-huge-int": lambda d: profile(d, "name: x\nschema: " + "9" * 5000 + "\n"),
    "json-primitives-deep": lambda d: ((d / "p.json").write_text("[" * 100000 + "]" * 100000),
                                       ["plan", TWO, SPHERE, "--primitives", "p.json"])[1],
    "json-primitives-huge-int": lambda d: ((d / "p.json").write_text('{"schema": ' + "9" * 5000 + "}"),
                                           ["plan", TWO, SPHERE, "--primitives", "p.json"])[1],
    "json-primitives-dup-key": lambda d: ((d / "p.json").write_text('{"schema": 1, "schema": 2}'),
                                          ["plan", TWO, SPHERE, "--primitives", "p.json"])[1],
    "plan-deep-json": lambda d: plan_json(d, "[" * 100000 + "]" * 100000),
    "plan-huge-int": lambda d: plan_json(d, PLAN_OK.read_text().replace('"status": "ok"', '"status": ' + "9" * 5000)),
    "big-profile": lambda d: (os.truncate((d / "p.yaml").open("w").name, 17 * 2**20), ["check", "p.yaml"])[1],
    # --- special files: hangs
    "profile-fifo": lambda d: (_fifo(d, "f.yaml"), ["check", "f.yaml"])[1],
    "object-fifo": lambda d: (_fifo(d, "o.yaml"), ["plan", TWO, "o.yaml"])[1],
    "profile-dev-zero-link": lambda d: ((d / "z.yaml").symlink_to("/dev/zero"), ["check", "z.yaml"])[1],
    "xacro-include-dev-zero": lambda d: hand(d, urdf(extra='<xacro:include filename="/dev/zero"/>'), "x.urdf.xacro"),
    "mesh-fifo": lambda d: (_fifo(d, "f.stl"), hand(d, urdf('<mesh filename="f.stl"/>')))[1],
    # --- structure
    "urdf-joint-cycle": lambda d: hand(d, urdf().replace('<parent link="base"/><child link="tip"/>',
                                                         '<parent link="tip2"/><child link="tip"/>').replace(
        '<parent link="base"/><child link="tip2"/>', '<parent link="tip"/><child link="tip2"/>')),
    "urdf-nan-origin": lambda d: hand(d, urdf(origin="nan 0 0")),
    "urdf-huge-origin": lambda d: hand(d, urdf(origin="1e308 0 0")),
    "urdf-deep-xml": lambda d: hand(d, urdf(extra="<a>" * 5000 + "</a>" * 5000)),
    "srdf-subgroup-cycle": lambda d: (hand(d, urdf()), (d / "m.srdf").write_text(
        '<robot name="m"><group name="a"><group name="b"/></group><group name="b"><group name="a"/></group>'
        '<end_effector name="e" group="a" parent_link="base"/></robot>'))[0],
    "coupling-nan-in-range": lambda d: profile(d, (PROFILES / "two_finger.yaml").read_text().replace(
        "multiplier: 1.0", "expression: \"sqrt(0.01 - x)\"") if "multiplier: 1.0" in (
        PROFILES / "two_finger.yaml").read_text() else pytest.skip("profile has no linear mimic to rewrite")),
    "coupling-deep-expression": lambda d: profile(d, (PROFILES / "two_finger.yaml").read_text().replace(
        "multiplier: 1.0", "expression: \"" + "-" * 3000 + "x\"") if "multiplier: 1.0" in (
        PROFILES / "two_finger.yaml").read_text() else pytest.skip("profile has no linear mimic to rewrite")),
    # --- geometry
    "mesh-one-point": lambda d: mesh_hand(d, "p.obj", "v 0.01 0.01 0.01\n" * 3 + "f 1 2 3\n"),
    "mesh-nan-vertex": lambda d: mesh_hand(d, "n.obj", TET.replace("v 0 0 0.01", "v nan 0 0.01")),
    "mesh-scale-1e300": lambda d: mesh_hand(d, "t.obj", TET, "1e300 1e300 1e300"),
    "mesh-dae-unit-0": _bad_dae,
    "mesh-stl-garbage": lambda d: mesh_hand(d, "g.stl", b"\x01" * 80 + (10**6).to_bytes(4, "little") + b"\x00" * 100),
    "object-nan-size": lambda d: obj(d, "name: o\nsuperquadric: {size: [.nan, 30, 30], exponents: [1, 1], unit: mm}\n"
                                        "pose: {position: [0, 0, 0.2]}\nmass: 0.1\n"),
    "object-huge-size": lambda d: obj(d, "name: o\nsuperquadric: {size: [1e308, 1e308, 1e308], exponents: [1, 1]}\n"
                                          "pose: {position: [0, 0, 0.2]}\nmass: 0.1\n"),
    # --- options
    "opt-samples-huge": lambda d: ["plan", TWO, SPHERE, "--samples", str(10**9)],
    "opt-samples-5000-digits": lambda d: ["plan", TWO, SPHERE, "--samples", "9" * 5000],
    "opt-grid-points": lambda d: ["extract", TWO, "--grid-points", "100000"],
    "opt-unknown": lambda d: ["plan", TWO, SPHERE, "--no-such-option"],
    "opt-missing-argument": lambda d: ["plan", TWO],
    "send-rate-nan": lambda d: ["send", str(PLAN_OK), "--port", "noport", "--rate", "nan"],
    "send-rate-zero": lambda d: ["send", str(PLAN_OK), "--port", "noport", "--rate", "0"],
    "send-wait-nan": lambda d: ["send", str(PLAN_OK), "--port", "noport", "--wait-for-device", "nan"],
    "emulate-seed-negative": lambda d: ["emulate", "--seed", "-1"],
    "emulate-motors-300": lambda d: ["emulate", "--motors", "300"],
    # --- outputs
    "out-trailing-slash": lambda d: ["plan", TWO, "missing.yaml", "-o", "new/"],
    "out-is-directory": lambda d: ((d / "od").mkdir(), ["plan", TWO, "missing.yaml", "-o", "od"])[1],
    "out-file-as-parent": lambda d: ((d / "f").write_text("x"), ["plan", TWO, "missing.yaml", "-o", "f/p.json"])[1],
    "out-existing-untouched": lambda d: ((d / "out.json").write_text("keep me"),
                                         obj(d, "name: o\nsuperquadric: {size: [-1, 1, 1]}\n"))[1],
    "sim-tiny-object": lambda d: plan_json(d, PLAN_OK.read_text().replace('"a": [0.0325, 0.0375, 0.027]',
                                                                         '"a": [1e-5, 1e-5, 1e-5]')),
    "sim-massless-object": lambda d: plan_json(d, json.dumps(_with_mass(1e-9))),
    "simulate-mjcf-not-left-behind": lambda d: ["simulate", str(PLAN_OK), "--mjcf", "scene.xml", "-o", "no/r.json"],
}


@pytest.fixture(scope="module")
def corpus_results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Build every case in its own folder, run them all in one bounded runner process, return results."""
    root = tmp_path_factory.mktemp("corpus")
    cases, skipped, befores = [], {}, {}
    for name in sorted(CASES):
        d = root / name
        d.mkdir()
        try:
            args = CASES[name](d)
        except pytest.skip.Exception as exc:
            skipped[name] = str(exc)
            continue
        befores[name] = snapshot(d)
        cases.append({"name": name, "cwd": str(d), "args": args})
    (root / "cases.json").write_text(json.dumps(cases))
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run([sys.executable, "-m", "tests.fuzz.runner", str(root / "cases.json"), str(root / "res.json")],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=60 + 35 * len(cases),
                       stdin=subprocess.DEVNULL)
    progress = root / "res.json.progress"
    culprit = progress.read_text() if progress.exists() else "?"
    assert r.returncode == 0, f"the runner died (exit {r.returncode}) in case {culprit}: {r.stderr[-1500:]}"
    results: dict[str, Any] = json.loads((root / "res.json").read_text())
    return {"results": results, "skipped": skipped, "befores": befores, "root": root}


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_input(corpus_results: dict[str, Any], case: str) -> None:
    if case in corpus_results["skipped"]:
        pytest.skip(corpus_results["skipped"][case])
    res = corpus_results["results"][case]
    d = corpus_results["root"] / case
    assert not res["hung"], f"hung for {res['seconds']:.0f} s"
    assert res["code"] == 2, f"exit {res['code']}: {res['stderr'][-800:]}"
    lines = [ln for ln in res["stderr"].splitlines() if ln.strip()]
    assert len(lines) == 1, res["stderr"][-1500:]
    assert lines[0].startswith("eegrasp: error: "), lines[0]
    assert res["stdout"] == "", res["stdout"][:300]
    assert not res["changed"] and snapshot(d) == corpus_results["befores"][case], "files changed on error"
    assert not (d / MARKER).exists() and not Path("/tmp", MARKER).exists(), "injected code ran"
    assert not (d / "MUJOCO_LOG.TXT").exists()


def test_one_isolated_bomb_under_memory_limit(tmp_path: Path) -> None:
    """The same contract in a fresh process of its own (RLIMIT_AS), for the worst bomb of each kind."""
    args = hand(tmp_path, urdf(extra=MACRO_BOMB + DOUBLING), "x.urdf.xacro")
    before = snapshot(tmp_path)
    assert_contract(run_cli_bounded(args, tmp_path, timeout=60), tmp_path, before)
