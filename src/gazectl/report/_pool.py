"""Run independent rendering jobs (figures, data files) in parallel worker processes.

The jobs are closures over a run's result, model and scenario, which need not be picklable:
workers are forked from this process after the jobs are built (POSIX ``fork``), so they inherit
the jobs and the already imported libraries (matplotlib among them) and receive only an index.
Without ``fork`` (Windows, macOS' default spawn), or with one worker, the jobs run in this
process, in order. Each job returns the files it wrote; errors are re-raised here.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Callable, List, Optional, Sequence

Job = Callable[[], List[Path]]

_JOBS: List[Job] = []


def available_cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))  # type: ignore[attr-defined]
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def workers_for(jobs: Optional[int], n_jobs: int) -> int:
    """The worker count: ``jobs`` (None: every available CPU), at most one per job, at least 1."""
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int)):
        raise TypeError(f"jobs must be an int or None, got {type(jobs).__name__}")
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be >= 1 (or None: every CPU), got {jobs}")
    return max(1, min(available_cpus() if jobs is None else jobs, n_jobs))


def job_cost(job: Job) -> float:
    """A job's expected time, relative: its ``cost`` attribute, else 1."""
    return float(getattr(job, "cost", 1.0))


def _run(i: int) -> List[Path]:
    return _JOBS[i]()


def run_jobs(jobs: Sequence[Job], workers: Optional[int] = None,
             on_done: Optional[Callable[[int], None]] = None) -> List[List[Path]]:
    """Run ``jobs`` on ``workers`` processes (None: every CPU); returns their results in the jobs'
    order and calls ``on_done(k)`` as the k-th result arrives."""
    global _JOBS
    n = workers_for(workers, len(jobs))
    if n <= 1 or "fork" not in mp.get_all_start_methods():
        out = []
        for i, job in enumerate(jobs):
            out.append(job())
            if on_done:
                on_done(i)
        return out
    _JOBS = list(jobs)
    # longest first (a job's ``cost``: its relative time, 1 if not given), so that the workers
    # finish close together
    order = sorted(range(len(jobs)), key=lambda i: -job_cost(jobs[i]))
    try:
        with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork")) as ex:
            out: List[List[Path]] = [[] for _ in jobs]
            for k, files in enumerate(ex.map(_run, order)):
                out[order[k]] = files
                if on_done:
                    on_done(k)
            return out
    finally:
        _JOBS = []
