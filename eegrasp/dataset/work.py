"""The job function: one (hand, object, batch) searched into plan documents and dataset rows.

A pure function of the job (its files, settings and seed): any engine may run it anywhere, any
number of times, and gets the same rows. Bad input in the object file is an answer (a failed job
with its one-line error), not an exception; a bug still raises (the engine records it as failed).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eegrasp.dataset.jobs import Job
from eegrasp.errors import EegraspError

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.planner.pipeline import PrimitiveColumn


@dataclass(frozen=True)
class JobOutput:
    """What a job returns to the driver (picklable)."""

    job_id: str
    documents: tuple[dict[str, Any], ...]  # the plan documents, best first
    error: str | None  # one line when the job failed on its input
    seconds: float
    candidates: int
    grasps_found: int


_HANDS: dict[tuple[str, str], tuple[Hand, tuple[PrimitiveColumn, ...]]] = {}  # per worker process


def _hand(job: Job) -> tuple[Hand, tuple[PrimitiveColumn, ...]]:
    """The job's hand and its primitive columns, loaded once per process."""
    key = (job.hand, job.hand_sha256)
    if key not in _HANDS:
        from eegrasp.hand import load_hand
        from eegrasp.planner.pipeline import primitive_columns
        from eegrasp.primitives.cache import cached_primitives

        hand = load_hand(job.hand)
        cols = primitive_columns(cached_primitives(hand).available, hand.n_actuators, "extracted primitives")
        _HANDS[key] = (hand, cols)
    return _HANDS[key]


def run_job(job: Job) -> JobOutput:
    """Search one batch; its grasps as plan documents (validated in MuJoCo when the settings say so)."""
    t = time.perf_counter()
    try:
        docs, summary = _search(job)
    except EegraspError as exc:
        return JobOutput(job.id, (), exc.message, time.perf_counter() - t, 0, 0)
    return JobOutput(job.id, tuple(docs), None, time.perf_counter() - t, int(summary["candidates"]),
                     int(summary["grasps_found"]))


def _search(job: Job) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The search of one job, as `eegrasp search` runs it, returning documents and the summary."""
    import hashlib

    from eegrasp.objects.io import load_object
    from eegrasp.planner.friction import with_object_friction
    from eegrasp.planner.pipeline import PlanSettings, check_hand
    from eegrasp.search import SearchSettings, search
    from eegrasp.search.output import grasp_document

    s = job.settings
    hand, cols = _hand(job)
    plan_settings = PlanSettings(samples=s.samples, gap=s.gap_mm * 1e-3, cone_edges=s.cone_edges, seed=s.seed,
                                 contact_model=s.contact_model)
    check_hand(hand, plan_settings, job.hand)
    spec = load_object(job.object)
    hand = with_object_friction(hand, spec.friction)
    settings = SearchSettings(plan=plan_settings, budget=s.budget, top=s.top_per_job, seed=job.search_seed,
                              pose_noise=(s.pose_noise_mm * 1e-3, math.radians(s.pose_noise_deg)),
                              perturbations=s.perturbations, workers=1)
    result = search(hand, cols, spec.superquadric, spec.external_wrench(), settings)
    digest = hashlib.sha256(Path(job.hand).read_bytes()).hexdigest()
    docs = [grasp_document(g, k + 1, hand, job.hand, digest, spec, settings) for k, g in enumerate(result.grasps)]
    if s.validate and docs:
        from eegrasp.search.validate import validate_documents

        validate_documents(docs, Path(job.hand), None, {}, result.summary)
    return docs, result.summary
