"""Where jobs run: `local` (this process, or a process pool) or `ray` (ray.remote over the same function).

Both yield (job, output) as jobs finish; the driver alone writes shards and the manifest. Retries,
placement and back-pressure on a cluster are Ray's (`max_retries` re-runs a task whose worker died);
the local pool has none: a crashed worker ends the run, and a rerun resumes.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal

from eegrasp.dataset.jobs import Job
from eegrasp.dataset.work import JobOutput, run_job
from eegrasp.errors import InputError

EngineName = Literal["local", "ray"]
RAY_MAX_RETRIES = 3


@dataclass(frozen=True)
class EngineOptions:
    """Which engine, how many workers, which cluster."""

    name: EngineName = "local"
    workers: int = 1
    address: str | None = None  # ray: an existing cluster; None starts a local one for the run

    def __post_init__(self) -> None:
        if self.name not in ("local", "ray"):
            raise InputError.at("--engine", None, f"unknown engine {self.name!r}", "use local or ray")
        if not 1 <= self.workers <= 1024:
            raise InputError.at("--workers", None, f"{self.workers}", "use 1 to 1024 workers")
        if self.address is not None and self.name != "ray":
            raise InputError.at("--address", None, "only the ray engine joins a cluster", "add --engine ray")


def run_jobs(jobs: list[Job], opts: EngineOptions) -> Iterator[tuple[Job, JobOutput]]:
    """Run every job on the chosen engine; yield each as it finishes."""
    if not jobs:
        return
    if opts.name == "ray":
        yield from _ray(jobs, opts)
    elif opts.workers == 1:
        for job in jobs:
            yield job, run_job(job)
    else:
        yield from _pool(jobs, opts.workers)


def _pool(jobs: list[Job], workers: int) -> Iterator[tuple[Job, JobOutput]]:
    """A spawned process pool (no fork: the driver may run a progress thread)."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn"),
                             initializer=_worker_init) as ex:
        pending = {ex.submit(run_job, job): job for job in jobs}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield pending.pop(fut), fut.result()
        finally:
            for fut in pending:
                fut.cancel()


def _worker_init() -> None:
    """One BLAS thread per worker process (the jobs' products are small)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Keep Ray's start-up chatter off stdout (stdout is data): fd 1 goes to stderr meanwhile."""
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _ray(jobs: list[Job], opts: EngineOptions) -> Iterator[tuple[Job, JobOutput]]:
    """ray.remote over run_job; a local cluster with `workers` CPUs unless --address names one.

    The driver's stdout goes to stderr for the whole run: Ray reports worker deaths and retries there.
    """
    ray = _import_ray()
    with _quiet_stdout():
        started = _ray_init(ray, opts)
        try:
            task = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES, retry_exceptions=False)(run_job)
            pending: dict[Any, Job] = {task.remote(job): job for job in jobs}
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    job = pending.pop(ref)
                    yield job, _ray_result(ray, ref, job)
        finally:
            if started:
                ray.shutdown()


def _ray_result(ray: Any, ref: Any, job: Job) -> JobOutput:
    """A task's output; a task Ray gave up on (its worker died more than max_retries times) is a failed job."""
    try:
        out: JobOutput = ray.get(ref)
        return out
    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError, ray.exceptions.TaskCancelledError,
            ray.exceptions.ObjectLostError) as exc:
        return JobOutput(job.id, (), f"ray: {type(exc).__name__} after {RAY_MAX_RETRIES} retries", 0.0, 0, 0)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise InputError.at("--engine ray", None, "Ray is not installed",
                            "pip install 'eegrasp-planner[cluster]'") from None
    return ray


def _ray_init(ray: Any, opts: EngineOptions) -> bool:
    """Connect (or start a local cluster); True when this run started it (and must shut it down)."""
    if ray.is_initialized():
        return False
    kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
    try:
        if opts.address is not None:
            ray.init(address=opts.address, **kw)
        else:
            ray.init(num_cpus=opts.workers, **kw)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise InputError.at("--address", opts.address, f"cannot start or reach the Ray cluster ({exc})",
                            "give the address `ray start --head` printed, or omit it for a local cluster") from None
    return True
