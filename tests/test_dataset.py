"""`eegrasp dataset`: content-addressed jobs, durable shards, resume after faults, local vs Ray."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import OBJECTS, PROFILES, REPO, run_cli, sigint_default

pa = pytest.importorskip("pyarrow", reason="pyarrow is needed for datasets (pip install 'eegrasp-planner[dataset]')")

GRIPPER = str(PROFILES / "two_finger.yaml")
FAST = ["--budget", "64", "--per-object", "4", "--batches", "2", "--perturbations", "2", "--contact-model", "soft"]


def objects(tmp_path: Path, names=("box", "sphere")) -> list[str]:
    """Copies of shipped objects (so a test may change one)."""
    out = []
    for n in names:
        dst = tmp_path / f"{n}.yaml"
        shutil.copy(OBJECTS / f"{n}.yaml", dst)
        out.append(str(dst))
    return out


def build(out: Path, objs: list[str], *extra: str, hands=(GRIPPER,)):
    return run_cli("dataset", "--hands", *hands, "--objects", *objs, "-o", str(out), *FAST, *extra, timeout=300)


def manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def rows(out: Path) -> list[dict]:
    from eegrasp.dataset import read_dataset

    return read_dataset(out).to_pylist()


def test_job_ids_are_content_addresses(tmp_path) -> None:
    from eegrasp.dataset.jobs import DatasetSettings, make_jobs

    s = DatasetSettings(batches=3)
    a = make_jobs([("h", "H")], [("o1", "A"), ("o2", "B")], s)
    assert [j.id for j in a] == [j.id for j in make_jobs([("h", "H")], [("o1", "A"), ("o2", "B")], s)]
    b = make_jobs([("h", "H")], [("o1", "A"), ("o2", "B2")], s)  # o2's bytes changed
    assert [j.id for j in a[:3]] == [j.id for j in b[:3]] and not {j.id for j in a[3:]} & {j.id for j in b[3:]}
    assert len({j.search_seed for j in a[:3]}) == 3  # each batch its own candidates
    assert {j.id for j in make_jobs([("h", "H")], [("o1", "A")], DatasetSettings(batches=3, budget=7))}.isdisjoint(
        j.id for j in a)
    f1 = make_jobs([("h", "H")], [("o1", "A"), ("o2", "B")], DatasetSettings(batches=3, friction_safety=1.0))
    assert {j.id for j in f1}.isdisjoint(j.id for j in a)  # the friction margin changes the plans: new jobs


def test_jobs_plan_with_the_search_friction_margin() -> None:
    from eegrasp.dataset.jobs import DatasetSettings
    from eegrasp.errors import InputError
    from eegrasp.search import SearchSettings

    assert DatasetSettings().friction_safety == SearchSettings().plan.friction_safety == 2.0
    with pytest.raises(InputError, match="friction-safety"):
        DatasetSettings(friction_safety=0.5)
    with pytest.raises(InputError, match=r"friction-safety.*use a factor from 1 .* to 10"):  # the planner's bound,
        DatasetSettings(friction_safety=20.0)  # refused before any job instead of failing every job
    assert DatasetSettings(friction_safety=10.0).friction_safety == 10.0


def test_rows_match_the_plan_documents_and_a_rerun_skips_everything(tmp_path) -> None:
    out = tmp_path / "ds"
    r = build(out, objects(tmp_path), "--plans")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["jobs"] == 4 and report["ran"] == 4 and report["failed"] == 0
    table = rows(out)
    assert len(table) == report["rows"] > 0
    m = manifest(out)
    for rec in m["jobs"].values():  # each shard's rows are its job's plan documents, in rank order
        docs = [json.loads(line) for line in (out / rec["plans"]).read_text().splitlines()]
        mine = [row for row in table if row["job_id"] in {k for k, v in m["jobs"].items() if v is rec}]
        assert [row["rank"] for row in mine] == list(range(1, len(docs) + 1))
        for row, doc in zip(mine, docs, strict=True):
            assert row["epsilon"] == doc["force_closure"]["margin"] and row["force_closure"]
            assert row["position"] == doc["object"]["position"]
            assert [c["finger"] for c in row["contacts"]] == [c["finger"] for c in doc["contacts"]]
            assert row["contacts"][0]["force"] == doc["contacts"][0]["force"]
            assert row["motors_final"] == doc["motors"]["final"]
            assert row["fc_probability"] == doc["search"]["robust"]["force_closure_probability"]
            assert doc["settings"]["friction_safety"] == 2.0  # planned as `eegrasp search` plans (μ / 2)
    assert all(len(row["rotation"]) == 9 and row["held"] is None for row in table)
    again = build(out, objects(tmp_path), "--plans")
    assert again.returncode == 0 and json.loads(again.stdout)["skipped"] == 4
    assert rows(out) == table


def test_a_changed_object_reruns_only_its_jobs_and_a_corrupt_shard_is_recomputed(tmp_path) -> None:
    out = tmp_path / "ds"
    objs = objects(tmp_path)
    assert build(out, objs).returncode == 0
    first = rows(out)
    shard = next(iter(manifest(out)["jobs"].values()))["shard"]
    (out / shard).write_bytes((out / shard).read_bytes()[:100])  # truncated
    r = build(out, objs)
    assert r.returncode == 0 and json.loads(r.stdout)["ran"] == 1
    assert rows(out) == first
    text = Path(objs[1]).read_text()
    Path(objs[1]).write_text(text + "\n# edited\n")
    r = build(out, objs)
    assert json.loads(r.stdout)["ran"] == 2  # the sphere's two batches only
    assert len(list((out / "shards").iterdir())) == 4  # the stale shards are gone


def test_a_bad_object_is_a_failed_job_and_the_rest_goes_on(tmp_path) -> None:
    out = tmp_path / "ds"
    bad = tmp_path / "bad.yaml"
    bad.write_text("superquadric: {size: [1, 2], exponents: [1, 1], unit: cm}\n")
    r = build(out, [*objects(tmp_path, ("box",)), str(bad)])
    assert r.returncode == 8, r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("eegrasp: error: 2 job(s) failed")
    m = manifest(out)
    failed = [v for v in m["jobs"].values() if v["status"] == "failed"]
    assert len(failed) == 2 and all("bad.yaml" in v["error"] and "\n" not in v["error"] for v in failed)
    assert m["counts"]["done"] == 2
    st = run_cli("dataset", "--status", str(out))
    assert st.returncode == 0 and json.loads(st.stdout)["counts"]["failed"] == 2


def test_an_unwritable_output_is_refused_before_any_work(tmp_path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = build(blocker / "ds", objects(tmp_path))
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.strip().splitlines()) == 1
    assert "cannot write" in r.stderr
    r = run_cli("dataset", "--hands", "/dev/zero", "--objects", str(OBJECTS / "box.yaml"), "-o", str(tmp_path / "d"))
    assert r.returncode == 2 and "not a regular file" in r.stderr and not (tmp_path / "d").exists()
    r = run_cli("dataset", "--hands", GRIPPER, "--objects", str(OBJECTS / "box.yaml"), "-o", str(tmp_path / "d"),
                "--engine", "spark")
    assert r.returncode == 2 and "--engine" in r.stderr and not (tmp_path / "d").exists()


MANY = ["--batches", "6"]


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory) -> tuple[list[str], list[dict]]:
    """Objects and the rows of an uninterrupted 12-job run (shared by the kill tests)."""
    tmp = tmp_path_factory.mktemp("clean")
    objs = objects(tmp)
    assert build(tmp / "ds", objs, *MANY).returncode == 0
    return objs, rows(tmp / "ds")


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_killed_driver_resumes_to_the_clean_result(tmp_path, sig, clean_run) -> None:
    objs, clean_rows = clean_run
    many = MANY
    out = tmp_path / "ds"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    args = [sys.executable, "-m", "eegrasp", "dataset", "--hands", GRIPPER, "--objects", *objs, "-o", str(out),
            *FAST, *many]
    proc = subprocess.Popen(args, env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=sigint_default)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:  # kill once at least one job is recorded
        try:
            if manifest(out)["counts"]["done"] >= 1:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.02)
    proc.send_signal(sig)
    proc.communicate(timeout=60)
    done_before = manifest(out)["counts"]["done"]
    assert done_before < 12, "the run finished before it could be interrupted"
    r = build(out, objs, *many)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["skipped"] == done_before
    assert rows(out) == clean_rows


def _ray_or_skip() -> str:
    pytest.importorskip("ray", reason="Ray is needed for the ray engine (pip install 'eegrasp-planner[cluster]')")
    ray_bin = shutil.which("ray", path=str(Path(sys.executable).parent))
    if ray_bin is None:
        pytest.skip("the `ray` command is not installed beside this Python")
    return ray_bin


def test_ray_cluster_equals_local_and_survives_a_killed_worker(tmp_path) -> None:
    ray_bin = _ray_or_skip()
    objs = objects(tmp_path, ("box", "sphere", "cylinder", "ellipsoid"))
    hands = (GRIPPER, str(PROFILES / "heri_ii.yaml"))
    local = tmp_path / "local"
    assert build(local, objs, hands=hands).returncode == 0
    import secrets

    env = {**os.environ, "PYTHONPATH": str(REPO), "RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "token",
           "RAY_AUTH_TOKEN": secrets.token_hex(16)}  # Ray ≥ 2.61 clusters authenticate every client
    port = 26379 + os.getpid() % 1000
    tmp = Path("/tmp") / f"ray-{os.getpid()}"
    head = subprocess.run([ray_bin, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
                           "--num-cpus", "2", "--include-dashboard", "false", "--temp-dir", str(tmp),
                           "--disable-usage-stats"], env=env, capture_output=True, text=True, timeout=180)
    assert head.returncode == 0, head.stderr
    try:
        out = tmp_path / "ray"
        args = [sys.executable, "-m", "eegrasp", "dataset", "--hands", *hands, "--objects", *objs, "-o", str(out),
                *FAST, "--engine", "ray", "--address", f"127.0.0.1:{port}"]
        proc = subprocess.Popen(args, env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        killed = _kill_one_running_task(proc)
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        assert json.loads(stdout)["failed"] == 0 and stdout.lstrip().startswith("{")
        assert killed, "no Ray worker was running a job to kill"
        assert rows(out) == rows(local)
        m = manifest(out)
        assert len(m["jobs"]) == 16 and m["counts"]["done"] == 16
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=env, capture_output=True, timeout=120)
        shutil.rmtree(tmp, ignore_errors=True)


def _kill_one_running_task(proc: subprocess.Popen) -> bool:
    """SIGKILL the first Ray worker process seen executing a job (its title is `ray::run_job`)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if cmd.startswith(b"ray::run_job"):
                os.kill(int(pid), signal.SIGKILL)
                return True
        time.sleep(0.01)
    return False
