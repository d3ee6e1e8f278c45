"""Options and outputs of `plan` and `search` that did something else than they said (found by trying
them as a user): a direction without its cone, outputs overwriting each other, `-o -`, a closed or
full stdout, and the summary's counters."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import PROFILES, REPO, run_cli
from tests.test_hand_inputs import assert_one_line_error, check_main

HAND = str(PROFILES / "heri_ii.yaml")
OBJ = str(REPO / "objects/object01.yaml")


def test_an_approach_without_a_cone_is_refused(capsys) -> None:
    """It used to search every direction (a 180° cone) and print the same bytes as without it."""
    code, out, err = check_main(["search", HAND, OBJ, "--approach", "1,0,0"], capsys)
    assert_one_line_error(code, out, err, "--approach", "--approach-cone")


def test_near_with_no_range_is_refused(capsys) -> None:
    code, out, err = check_main(["search", HAND, OBJ, "--near", "0,0"], capsys)
    assert_one_line_error(code, out, err, "--near", "eegrasp plan")


@pytest.mark.parametrize("args", [
    ["search", HAND, OBJ, "--budget", "20", "-o", "{d}/same.html", "--show", "{d}/same.html"],
    ["search", HAND, OBJ, "--budget", "20", "--summary", "{d}/same.html", "--show", "{d}/same.html"],
    ["plan", HAND, OBJ, "-o", "{d}/same.html", "--show", "{d}/same.html"],
])
def test_show_may_not_overwrite_another_output(tmp_path: Path, capsys, args: list[str]) -> None:
    """--show onto -o or --summary replaced the data with the picture (exit 0)."""
    code, out, err = check_main([a.format(d=tmp_path) for a in args], capsys)
    assert_one_line_error(code, out, err, "--show", "is the same file as")
    assert not (tmp_path / "same.html").exists()


def test_a_show_path_error_names_show(tmp_path: Path, capsys) -> None:
    code, out, err = check_main(["plan", HAND, OBJ, "--show", str(tmp_path / "no" / "x.html")], capsys)
    assert_one_line_error(code, out, err, "--show", "does not exist", "give --show a file path")


def test_output_dash_is_stdout(tmp_path: Path) -> None:
    """As send and simulate read `-`: plan and search wrote a file named `-` instead."""
    r = run_cli("plan", HAND, OBJ, "-o", "-", "--no-timing", cwd=tmp_path)
    assert r.returncode == 0 and json.loads(r.stdout)["status"] == "ok"
    r = run_cli("search", HAND, OBJ, "--budget", "20", "--top", "1", "-o", "-", cwd=tmp_path)
    assert r.returncode == 0 and json.loads(r.stdout.splitlines()[0])["schema"] == "eegrasp/plan@1"
    assert not (tmp_path / "-").exists()


def _closed_reader(args: list[str]) -> subprocess.CompletedProcess[bytes]:
    """`eegrasp ARGS | (reader that closes at once)`: the command's own exit and stderr."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    p = subprocess.Popen([sys.executable, "-m", "eegrasp", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         cwd=REPO, env=env)
    assert p.stdout is not None
    p.stdout.close()  # the reader is gone before the first byte
    err = p.stderr.read() if p.stderr is not None else b""
    return subprocess.CompletedProcess(args, p.wait(timeout=120), b"", err)


@pytest.mark.parametrize("args", [["plan", HAND, OBJ], ["check", HAND]])
def test_a_reader_that_closes_early_ends_the_command_quietly(args: list[str]) -> None:
    """click's handler exited 1 (our code for a bug) with nothing said."""
    r = _closed_reader(args)
    assert r.returncode == 0, r.stderr
    assert b"error" not in r.stderr and b"Exception" not in r.stderr and b"Traceback" not in r.stderr


def test_search_still_says_what_it_found_when_the_reader_closes_early() -> None:
    r = _closed_reader(["search", HAND, OBJ, "--budget", "20"])
    lines = r.stderr.decode().splitlines()
    assert r.returncode == 0 and len(lines) == 1 and lines[0].startswith("eegrasp: search: 20 candidates"), lines


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_a_full_stdout_is_one_line_exit_2() -> None:
    """`> /dev/full` was reported as an internal error (exit 1)."""
    with open("/dev/full", "w") as full:
        env = dict(os.environ, PYTHONPATH=str(REPO))
        r = subprocess.run([sys.executable, "-m", "eegrasp", "plan", HAND, OBJ], stdout=full, stderr=subprocess.PIPE,
                           text=True, cwd=REPO, env=env, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot write to standard output" in lines[0], r.stderr


def _consistent_summary(tmp_path: Path, *limit: str) -> dict:
    """The summary of `search HAND OBJ LIMIT…` (no perturbations), checked: the rejections and the grasps
    add up to the candidates, and what passed the screen was planned, left as a shallower stand-off or
    left by the time limit."""
    s = tmp_path / "s.json"
    r = run_cli("search", HAND, OBJ, *limit, "--summary", str(s), "--perturbations", "0", "-o",
                str(tmp_path / "g.jsonl"))
    assert r.returncode == 0, r.stderr
    doc = json.loads(s.read_text())
    rej = doc["rejected"]
    assert sum(rej.values()) + doc["grasps_found"] == doc["candidates"]
    assert doc["screen_passed"] == doc["planned"] + rej["shallower_standoff"] + rej["time_limit"]
    return doc


def test_summary_counts_add_up_and_count_what_passed_the_screen(tmp_path: Path) -> None:
    """screen_passed subtracted the planner's collision/miss rejections too (136 reported of 140)."""
    assert _consistent_summary(tmp_path, "--budget", "300")["rejected"]["time_limit"] == 0
    grasps = [json.loads(line) for line in (tmp_path / "g.jsonl").read_text().splitlines()]
    assert grasps
    for g in grasps:  # K = 0: nothing was perturbed; the documents claimed P(force closure) = 1.0
        rob = g["search"]["robust"]
        assert rob["perturbations"] == 0
        assert rob["force_closure_probability"] is None and rob["epsilon_q25"] is None
        assert rob["epsilon_min"] is None and rob["epsilon_mean"] is None
        assert 0.0 <= rob["disturbance_resisted"] <= 1.0 and rob["epsilon_nominal"] > 0


def test_a_time_limit_counts_what_it_left_unplanned(tmp_path: Path) -> None:
    """--time dropped the first block's unplanned stand-offs from every count (768 tried, 720 counted)
    and planned the whole first block whatever the limit."""
    doc = _consistent_summary(tmp_path, "--time", "0.1")
    assert doc["candidates"] < 768  # the limit is checked within the first block (of 768), not only after it
