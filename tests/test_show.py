"""`eegrasp show` end to end: pictures checked against the camera's projection, hands of every kind the
readers take, plans, search results, simulation reports, and bad input (one line, exit 2, nothing written)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import PROFILES, REPO, SHARED, rosee_or_skip, run_cli
from tests.show_helpers import hue_mask, load_rgb, make_plan, png_camera, project

pytest.importorskip("mujoco", reason="PNG output renders with MuJoCo (pip install -e '.[show]')")


@pytest.fixture(scope="module")
def plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """HERI II plans of object 01 (ok) and 03 (no_grasp), made once for the module."""
    d = tmp_path_factory.mktemp("plans")
    return {"ok": make_plan(d / "p01.json"), "no_grasp": make_plan(d / "p03.json", "object03.yaml")}


def show(*args: str, cwd: Path = REPO):
    return run_cli("show", *args, cwd=cwd)


def test_plan_png_contacts_and_object_where_the_camera_projects_them(plans: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "grasp.png"
    r = show(str(plans["ok"]), "-o", str(out), "--size", "640x480", "--view", "iso", "--hide", "hand,cones,forces",
             "--no-text")  # no text panel, no 2D contact rings: only the 3D render is checked
    assert r.returncode == 0, r.stderr
    img = load_rgb(out)
    assert img.shape == (480, 640, 3)
    cam = png_camera(out)
    plan = json.loads(plans["ok"].read_text())
    left = cam["viewport"][0]
    assert left == 0 and (img != 255).any(axis=2).mean() > 0.02  # a non-blank view
    centre = project(cam, np.array(plan["object"]["position"]))[0].round().astype(int)
    col, row = centre
    assert hue_mask(img[row - 8:row + 9, col - 8:col + 9], "object").mean() > 0.5
    assert not hue_mask(img[:, left:left + 20], "object").any()  # not everywhere: the view's edge is background
    seen = 0
    cam_z = np.asarray(cam["axes"])[2]
    for c in plan["contacts"]:
        if np.dot(-np.asarray(c["normal"]), cam_z) < 0.2:  # the ball's outer half faces away from the camera
            continue
        u, v = project(cam, np.array(c["point"]))[0].round().astype(int)
        assert hue_mask(img[v - 3:v + 4, u - 3:u + 4], "contact").any(), (c["finger"], u, v)
        seen += 1
    assert seen >= 1
    contact_px = hue_mask(img, "contact")
    rows, cols = np.nonzero(contact_px)
    expected = project(cam, np.array([c["point"] for c in plan["contacts"]]))
    near = np.min(np.hypot(cols[:, None] - expected[None, :, 0], rows[:, None] - expected[None, :, 1]), axis=1)
    assert np.mean(near < 20) > 0.95  # red appears only around the projected contacts


def test_png_is_deterministic_and_layers_change_it(plans: dict[str, Path], tmp_path: Path) -> None:
    a, b, c = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.png"
    for out, extra in ((a, ()), (b, ()), (c, ("--hide", "object"))):
        r = show(str(plans["ok"]), "-o", str(out), "--size", "480x360", "--view", "front", *extra)
        assert r.returncode == 0, r.stderr
    ia, ib, ic = (load_rgb(p).astype(int) for p in (a, b, c))
    assert np.mean(np.abs(ia - ib) > 8) < 0.001  # same input, same picture (within a small pixel tolerance)
    assert hue_mask(ia, "object").sum() > 20 * hue_mask(ic, "object").sum() + 100


def test_posture_moves_the_fingers(plans: dict[str, Path], tmp_path: Path) -> None:
    outs = {p: tmp_path / f"{p}.png" for p in ("open", "final")}
    for p, out in outs.items():
        r = show(str(plans["ok"]), "-o", str(out), "--size", "320x240", "--posture", p, "--no-text")
        assert r.returncode == 0, r.stderr
    assert np.mean(np.abs(load_rgb(outs["open"]).astype(int) - load_rgb(outs["final"]).astype(int)) > 30) > 0.01
    r = show(str(plans["ok"]), "-o", str(tmp_path / "x.png"), "--posture", "clenched")
    assert r.returncode == 2 and "pregrasp" in r.stderr and not (tmp_path / "x.png").exists()


def test_no_grasp_plan_shows_regions_and_status(plans: dict[str, Path], tmp_path: Path) -> None:
    out, again = tmp_path / "p03.html", tmp_path / "again.html"
    for o in (out, again):
        r = show(str(plans["no_grasp"]), "-o", str(o))
        assert r.returncode == 0, r.stderr
    assert out.read_bytes() == again.read_bytes()  # same input, same bytes
    page = out.read_text()
    assert "no_grasp" in page and "surface crossings" in page and "<script src=" not in page


HANDS = {
    "profile heri_ii": ("profiles/heri_ii.yaml", ()),
    "profile tri_dex": ("profiles/tri_dex.yaml", ()),
    "profile two_finger": ("profiles/two_finger.yaml", ()),
}
SHARED_HANDS = {
    "urdf heri_II (STL meshes)": ("configs/urdf/heri_II.urdf", ("--package", "end_effector=.")),
    "urdf schunk": ("configs/urdf/schunk.urdf", ("--package", "end_effector=.")),
    "xacro two_finger_mimic": ("configs/urdf/two_finger_mimic.urdf.xacro", ("--package", "end_effector=.")),
}


@pytest.mark.parametrize("name", sorted(HANDS))
def test_show_a_profile_hand(name: str, tmp_path: Path) -> None:
    path, extra = HANDS[name]
    out = tmp_path / "hand.png"
    r = show(path, "-o", str(out), "--size", "320x240", *extra)
    assert r.returncode == 0, r.stderr
    img = load_rgb(out)
    assert img.shape == (240, 320, 3) and (img != 255).any(axis=2).mean() > 0.05


@pytest.mark.shared
@pytest.mark.parametrize("name", sorted(SHARED_HANDS))
def test_show_a_reference_hand(name: str, tmp_path: Path) -> None:
    rosee = rosee_or_skip()
    path, extra = SHARED_HANDS[name]
    out = tmp_path / "hand.html"
    r = show(str(rosee / path), "-o", str(out), *extra, cwd=rosee)
    assert r.returncode == 0, r.stderr
    page = out.read_text()
    assert '"hand_trace":0' in page and "% closed" in page


def test_show_an_mjcf_hand(tmp_path: Path) -> None:
    """An MJCF hand (here the one `eegrasp model` writes): reading it imports MuJoCo before the picture's GL."""
    mjcf, out = tmp_path / "tri.xml", tmp_path / "tri.png"
    assert run_cli("model", "profiles/tri_dex.yaml", "--mjcf", str(mjcf), cwd=REPO).returncode == 0
    r = show(str(mjcf), "-o", str(out), "--size", "320x240", "--no-text")
    assert r.returncode == 0, r.stderr
    img = load_rgb(out)
    assert (img != 255).any(axis=2).mean() > 0.05


@pytest.mark.shared
def test_show_a_plain_urdf_hand(tmp_path: Path) -> None:
    """A maker's URDF with no SRDF (Allegro): fingers inferred, drawn with its meshes."""
    rosee_or_skip()
    urdf = SHARED / "reference" / "dex" / "allegro_hand" / "allegro_hand_right.urdf"
    if not urdf.is_file():
        pytest.skip(f"{urdf} not found")
    out = tmp_path / "allegro.html"
    r = show(str(urdf), "-o", str(out), cwd=urdf.parent)
    assert r.returncode == 0, r.stderr
    assert '"hand_trace":0' in out.read_text() and "inferred" in out.read_text()


def test_unknown_output_extension(plans: dict[str, Path], tmp_path: Path) -> None:
    r = show(str(plans["ok"]), "-o", str(tmp_path / "out.gif"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and ".gif" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_unwritable_or_missing_folder(plans: dict[str, Path], tmp_path: Path) -> None:
    for out in (Path("/proc/self/out.png"), tmp_path / "nope" / "out.png"):
        r = show(str(plans["ok"]), "-o", str(out))
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert str(out.parent) in r.stderr and not out.exists()


def _plan_with_profile(src: Path, dst: Path, profile: str) -> Path:
    doc = json.loads(src.read_text())
    doc["hand"]["profile"] = profile
    dst.write_text(json.dumps(doc))
    return dst


def test_plan_whose_hand_file_is_missing(plans: dict[str, Path], tmp_path: Path) -> None:
    plan = _plan_with_profile(plans["ok"], tmp_path / "plan.json", "gone/heri.yaml")
    out = tmp_path / "out.html"
    r = show(str(plan), "-o", str(out), "--strict")
    assert r.returncode == 2 and "not found" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
    r = show(str(plan), "-o", str(out))
    assert r.returncode == 0 and "warning" in r.stderr and "not found" in r.stderr
    assert '"hand_trace":-1' in out.read_text()  # drawn without the hand


def test_plan_whose_hand_file_differs_from_its_sha256(plans: dict[str, Path], tmp_path: Path) -> None:
    prof = tmp_path / "heri_ii.yaml"
    text = (PROFILES / "heri_ii.yaml").read_text().replace("kinematics:", "# edited\nkinematics:", 1)
    prof.write_text(text)
    for name in ("heri_ii.urdf", "meshes"):
        if (PROFILES / name).exists():
            shutil.copytree(PROFILES / name, tmp_path / name) if (PROFILES / name).is_dir() else None
    plan = _plan_with_profile(plans["ok"], tmp_path / "plan.json", str(prof))
    out = tmp_path / "out.png"
    r = show(str(plan), "-o", str(out), "--strict")
    assert r.returncode == 2 and "sha256" in r.stderr and not out.exists()
    r = show(str(plan), "-o", str(out), "--size", "200x150")
    assert r.returncode == 0 and "differs" in r.stderr and out.stat().st_size > 0


@pytest.mark.parametrize("damage", ["truncated", "not_a_plan", "bad_normal", "nan"])
def test_corrupted_plan(plans: dict[str, Path], tmp_path: Path, damage: str) -> None:
    text = plans["ok"].read_text()
    doc = json.loads(text)
    if damage == "truncated":
        text = text[: len(text) // 2]
    elif damage == "not_a_plan":
        text = json.dumps({"schema": "something/else@1"})
    elif damage == "bad_normal":
        doc["contacts"][0]["normal"] = [1, 1, "x"]
        text = json.dumps(doc)
    else:
        text = text.replace(str(doc["contacts"][0]["point"][0]), "NaN", 1)
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    out = tmp_path / "out.png"
    r = show(str(bad), "-o", str(out))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "bad.json" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_search_result_is_a_gallery(plans: dict[str, Path], tmp_path: Path) -> None:
    lines = [json.dumps(json.loads(plans[k].read_text()), separators=(",", ":")) for k in ("ok", "no_grasp", "ok")]
    jsonl = tmp_path / "search.jsonl"
    jsonl.write_text("\n".join(lines) + "\n")
    out = tmp_path / "gallery.html"
    r = show(str(jsonl), "-o", str(out))
    assert r.returncode == 0, r.stderr
    page = out.read_text()
    assert page.count('"title":"#') == 3 and '"title":"#2/3' in page
    bad = tmp_path / "bad.jsonl"
    bad.write_text(lines[0] + "\n{oops\n")
    r = show(str(bad), "-o", str(tmp_path / "g.html"))
    assert r.returncode == 2 and "line 2" in r.stderr and not (tmp_path / "g.html").exists()


def test_plan_show_option_writes_the_plan_and_its_picture(tmp_path: Path) -> None:
    plan, pic = tmp_path / "p.json", tmp_path / "p.png"
    r = run_cli("plan", "profiles/heri_ii.yaml", "objects/object02.yaml", "-o", str(plan), "--show", str(pic), cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert json.loads(plan.read_text())["status"] == "ok" and load_rgb(pic).shape == (800, 1200, 3)
    r = run_cli("plan", "profiles/heri_ii.yaml", "objects/object02.yaml", "-o", str(tmp_path / "q.json"),
                "--show", str(tmp_path / "q.svg"), cwd=REPO)
    assert r.returncode == 2 and ".svg" in r.stderr and not (tmp_path / "q.json").exists()


def test_simulation_report_shows_the_verdict_and_the_object_path(plans: dict[str, Path], tmp_path: Path) -> None:
    report = tmp_path / "sim.json"
    r = run_cli("simulate", str(plans["ok"]), "--json-only", "-o", str(report), cwd=REPO)
    assert r.returncode == 0, r.stderr
    doc = json.loads(report.read_text())
    path = np.asarray(doc["object_path"]["position"])
    assert path.shape == (201, 3) and np.allclose(path[0], json.loads(plans["ok"].read_text())["object"]["position"])
    out = tmp_path / "sim.html"
    r = show(str(report), "-o", str(out))
    assert r.returncode == 0, r.stderr
    page = out.read_text()
    assert "simulation: HELD" in page and '"name":"path"' in page and '"released"' in page


def test_search_show_option_and_gallery_picture(plans: dict[str, Path], tmp_path: Path) -> None:
    jsonl, page = tmp_path / "s.jsonl", tmp_path / "s.html"
    r = run_cli("search", "profiles/heri_ii.yaml", "objects/object01.yaml", "--near", "5,10", "--budget", "24",
                "--top", "2", "--perturbations", "0", "-o", str(jsonl), "--show", str(page), cwd=REPO)
    assert r.returncode == 0, r.stderr
    n = len(jsonl.read_text().splitlines())
    assert n >= 1 and page.read_text().count('"title":"#') == (n if n > 1 else 0)
    lines = [json.dumps(json.loads(plans["ok"].read_text()), separators=(",", ":"))] * 3
    gallery = tmp_path / "g.jsonl"
    gallery.write_text("\n".join(lines) + "\n")
    out = tmp_path / "g.png"
    r = show(str(gallery), "-o", str(out), "--size", "800x600", "--hide", "hand")
    assert r.returncode == 0, r.stderr
    img, cam = load_rgb(out), png_camera(out)
    assert img.shape == (600, 800, 3) and cam["viewport"][2:] == [400 - int(400 * 0.36), 300]
    for left, top in ((0, 0), (400, 0), (0, 300)):  # three tiles of the same plan, a fourth left empty
        c = dict(cam, viewport=[left + cam["viewport"][0], top, *cam["viewport"][2:]])
        u, v = project(c, np.array(json.loads(plans["ok"].read_text())["object"]["position"]))[0].astype(int)
        assert hue_mask(img[v - 5:v + 6, u - 5:u + 6], "object").mean() > 0.5
    assert not hue_mask(img[300:, 400:], "object").any()


def test_a_device_or_fifo_input_is_refused_not_read(tmp_path: Path) -> None:
    """/dev/zero never ends and a FIFO blocks: refused before any read, one line, exit 2."""
    fifo = tmp_path / "plan.json"
    os.mkfifo(fifo)
    for src in ("/dev/zero", str(fifo)):
        r = show(src, "-o", str(tmp_path / "out.html"))
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "not a regular file" in r.stderr
        assert not (tmp_path / "out.html").exists()


def test_search_text_names_the_ranking_keys_in_order() -> None:
    """A search result's text gives the pushes held (the first ranking key) before P(force closure)."""
    from eegrasp.show.build import search_lines

    doc = {"search": {"rank": 2, "candidate": 17, "robust": {
        "disturbance_resisted": 0.857, "force_closure_probability": 0.75, "epsilon_q25": 0.0123, "perturbations": 8}}}
    lines = search_lines(doc)
    assert lines == ["search rank 2, candidate 17", "robust: pushes held 0.86 (the first ranking key)",
                     "robust: P(force closure) = 0.75, ε q25 = 0.0123 over 8 perturbations"]
    del doc["search"]["robust"]["disturbance_resisted"]  # a search document from before the push test
    assert [s for s in search_lines(doc) if "pushes" in s] == []
    k0 = {"search": {"rank": 1, "candidate": 3, "robust": {"disturbance_resisted": 1.0, "perturbations": 0,
                                                           "force_closure_probability": None, "epsilon_q25": None}}}
    assert search_lines(k0)[-1] == "robust: no pose perturbations (K = 0): ranked on the pushes, then nominal ε"


@pytest.mark.parametrize("field, value", [("search.robust.disturbance_resisted", "lots"),
                                          ("search.robust.force_closure_probability", [1]),
                                          ("simulation.max_rotation_deg", "3°"), ("simulation.held", 1)])
def test_bad_search_figures_are_one_line_exit_2(tmp_path, field, value) -> None:
    """The figures a picture prints from a search result are checked when it is read: one line, exit 2."""
    doc = json.loads((REPO / "tests" / "data" / "plan_heri_ok.json").read_text())
    doc["search"] = {"rank": 1, "candidate": 7, "robust": {"disturbance_resisted": 1.0, "perturbations": 8,
                                                           "force_closure_probability": 1.0, "epsilon_q25": 0.01}}
    doc["simulation"] = {"held": True, "max_displacement_m": 0.001, "max_rotation_deg": 1.0}
    block, *mid, key = field.split(".")
    target = doc[block]
    for k in mid:
        target = target[k]
    target[key] = value
    src = tmp_path / "result.jsonl"
    src.write_text("\n".join([json.dumps(doc)] * 2) + "\n")
    r = run_cli("show", str(src), "-o", str(tmp_path / "out.html"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], r.stderr
    assert not (tmp_path / "out.html").exists()
