"""The dataset driver: plan the jobs, skip the finished ones, run the rest, write shards then the manifest.

Only this process writes into OUTDIR. A job's shard is made durable first; the manifest that lists
it is written after (at most every MANIFEST_EVERY seconds, and at the end), so a killed driver
leaves a manifest that only lists durable shards. On resume a shard that is missing or whose bytes
do not match the manifest's SHA-256 is recomputed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from eegrasp.dataset.engines import EngineOptions, run_jobs
from eegrasp.dataset.jobs import DatasetSettings, Job, file_digest, make_jobs
from eegrasp.dataset.manifest import Manifest, load_manifest, save_manifest
from eegrasp.dataset.rows import document_row
from eegrasp.dataset.shards import file_sha256, plans_path, shard_bytes, shard_path, write_durable
from eegrasp.dataset.work import JobOutput

MANIFEST_EVERY = 0.5  # s


@dataclass(frozen=True)
class DatasetInputs:
    """The hands and objects (paths as given)."""

    hands: tuple[str, ...]
    objects: tuple[str, ...]


@dataclass(frozen=True)
class RunReport:
    """What a run did: jobs skipped (already done), run, failed; rows written; wall time."""

    jobs: int
    skipped: int
    ran: int
    failed: int
    rows: int
    grasps_per_s: float | None
    seconds: float
    errors: tuple[str, ...]


Progress = Callable[[int, int, int], None]  # (jobs done, jobs total, grasps so far)


def hand_digests(hands: tuple[str, ...]) -> list[tuple[str, str]]:
    """Every hand loaded once (bad hands stop the run before any work: exit 2) and hashed over every
    file it was read from (profile, URDF, SRDF, meshes)."""
    from eegrasp.hand import load_hand

    out = []
    for h in hands:
        hand = load_hand(h)
        files = [*hand.sources, *(s.source for shapes in hand.collision.values() for s in shapes if s.source)]
        out.append((h, file_digest(sorted(set(files or [h])))))
    return out


def _finished(outdir: Path, manifest: Manifest | None, job: Job) -> bool:
    """Whether a job is done with a shard that still has the recorded bytes (failed jobs run again)."""
    rec = (manifest.jobs if manifest else {}).get(job.id)
    if not rec or rec.get("status") != "done":
        return False
    if file_sha256(outdir / rec["shard"]) != rec.get("sha256"):
        return False
    return not rec.get("plans") or file_sha256(outdir / rec["plans"]) == rec.get("plans_sha256")


def _record(outdir: Path, job: Job, out: JobOutput) -> dict[str, object]:
    """Write a finished job's shard (and plans) durably; return its manifest record."""
    base: dict[str, object] = {"hand": job.hand, "object": job.object, "batch": job.batch,
                               "search_seed": job.search_seed, "seconds": round(out.seconds, 4),
                               "candidates": out.candidates, "grasps_found": out.grasps_found}
    if out.error is not None:
        return {**base, "status": "failed", "error": out.error}
    rows = [document_row(job, k + 1, d) for k, d in enumerate(out.documents)]
    path = shard_path(outdir, job.id)
    rec = {**base, "status": "done", "rows": len(rows), "shard": str(path.relative_to(outdir)),
           "sha256": write_durable(path, shard_bytes(rows))}
    if job.settings.plans:
        from eegrasp.search.output import jsonl

        ppath = plans_path(outdir, job.id)
        rec["plans"] = str(ppath.relative_to(outdir))
        rec["plans_sha256"] = write_durable(ppath, jsonl(list(out.documents)).encode())
    return rec


def build_dataset(inputs: DatasetInputs, settings: DatasetSettings, outdir: str | Path,
                  engine: EngineOptions | None = None, progress: Progress | None = None) -> RunReport:
    """Run every unfinished job of (hands × objects × batches) into `outdir`."""
    t0 = time.perf_counter()
    outdir = Path(outdir)
    hands = hand_digests(inputs.hands)
    objects = [(o, file_digest([o])) for o in inputs.objects]
    jobs = make_jobs(hands, objects, settings)
    old = load_manifest(outdir)
    man = Manifest({"hands": [{"file": h, "sha256": d} for h, d in hands],
                    "objects": [{"file": o, "sha256": d} for o, d in objects]},
                   asdict(settings), [j.id for j in jobs])
    todo = [j for j in jobs if not _finished(outdir, old, j)]
    todo_ids = {j.id for j in todo}
    man.jobs = {j.id: old.jobs[j.id] for j in jobs if old and j.id not in todo_ids}
    save_manifest(outdir, man)
    done, grasps, errors, last = len(jobs) - len(todo), man.counts()["rows"], [], time.perf_counter()
    if progress:
        progress(done, len(jobs), grasps)
    for job, out in run_jobs(todo, engine or EngineOptions()):
        rec = man.jobs[job.id] = _record(outdir, job, out)
        done += 1
        grasps += int(rec.get("rows", 0))  # type: ignore[call-overload]
        if out.error is not None:
            errors.append(f"{job.label}: {out.error}")
        if time.perf_counter() - last >= MANIFEST_EVERY:
            save_manifest(outdir, man)
            last = time.perf_counter()
        if progress:
            progress(done, len(jobs), grasps)
    save_manifest(outdir, man)
    _remove_stale(outdir, man)
    secs = time.perf_counter() - t0
    new_rows = sum(int(man.jobs[j.id].get("rows", 0)) for j in todo if j.id in man.jobs)
    return RunReport(len(jobs), len(jobs) - len(todo), len(todo), man.counts()["failed"], man.counts()["rows"],
                     round(new_rows / secs, 3) if todo and secs > 0 else None, round(secs, 3), tuple(errors))


def _remove_stale(outdir: Path, man: Manifest) -> None:
    """Delete shards and plan files no job of the current inputs lists (inputs that changed)."""
    keep = {str(rec.get(k)) for rec in man.jobs.values() for k in ("shard", "plans") if rec.get(k)}
    for sub in ("shards", "plans"):
        folder = outdir / sub
        if folder.is_dir():
            for f in folder.iterdir():
                if f.is_file() and str(f.relative_to(outdir)) not in keep:
                    f.unlink()
