"""Execute: run jobs in this process, with the compiled kernel warm, and write them.

:func:`run_unit` is what a worker process (or a Ray task) does with one unit of a plan:
for every job, claim it, simulate it (the reference is shared by the jobs that have the
same path), write its time series and recording, and then write the rows of the whole
unit as one part of the study's table before it releases the claims.
"""

from __future__ import annotations

import errno
import sys
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dualarm import io
from dualarm.engine import claims
from dualarm.engine.plan import Job
from dualarm.engine.progress import Outcome
from dualarm.locations import RECORDING

#: References kept per process (each about 1.3 MB for a 5 s run).
REF_CACHE_SIZE = 16
_refs: OrderedDict[tuple, dict] = OrderedDict()

#: errno values that mean the disk is full.
DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


class DiskFull(OSError):
    """The results folder's disk is full."""


def _reference(cfg: Any) -> dict:
    """The run's reference, computed once per :func:`dualarm.simulation.reference_key`."""
    from dualarm.simulation import reference, reference_key

    key = reference_key(cfg)
    ref = _refs.get(key)
    if ref is None:
        ref = reference(cfg)
        _refs[key] = ref
        while len(_refs) > REF_CACHE_SIZE:
            _refs.popitem(last=False)
    else:
        _refs.move_to_end(key)
    return ref


def warm() -> int:
    """Load the compiled kernel in this process (a worker's first task); returns its pid."""
    import os

    from dualarm.simulation import simulate  # noqa: F401  (imports and loads the cached kernel)

    return os.getpid()


def run_job(job: Job) -> tuple[Outcome, dict | None]:
    """Simulate one job and write its files; returns its outcome and its table row.

    A failed run (a dropped object) is written like any other. The row is None when
    nothing was written (an error).

    Raises
    ------
    DiskFull
        When a write fails because the disk is full (the run's partial files removed).
    """
    from dualarm.simulation import simulate
    from dualarm.sinks import NullSink, make_sink

    t0 = time.perf_counter()
    cfg = job.config
    run_dir = job.run_dir
    sink = NullSink() if job.rerun.mode == "off" else make_sink(job.rerun, run_dir, job.run_id, job.name, cfg)
    result = None
    try:
        try:
            result = simulate(cfg, ref=_reference(cfg), on_chunk=sink.on_chunk, chunk_steps=sink.chunk_steps)
            sink.finish(result)
            extra = {"command": job.command, "run_name": job.name, "study": job.study}
            if job.timeseries:
                io.write_timeseries(run_dir, result, job.run_id, extra)
        finally:
            sink.close(result)
    except OSError as exc:
        if exc.errno in DISK_FULL:
            (run_dir / RECORDING).unlink(missing_ok=True)  # a recording cut off by the full disk
            raise DiskFull(exc.errno, f"disk full writing {run_dir} ({exc.strerror})") from None
        raise
    recorded = job.rerun.mode == "save" and getattr(sink, "path", None) is not None and sink.warning is None
    row = io.metrics_row(
        result,
        run_id=job.run_id,
        run_dir=job.name if (job.timeseries or recorded) else "",
        study=job.study,
        scenario=job.scenario,
        timeseries=job.timeseries,
        recording=recorded,
        extra={"command": job.command, "overrides": " ".join(job.overrides), "expect_failure": job.expect_failure},
    )
    outcome = Outcome(
        job.name, str(run_dir) if row["run_dir"] else "", result.status, result.reason,
        time.perf_counter() - t0, job.expect_failure, str(job.study_dir),
    )  # fmt: skip
    return outcome, row


def run_unit(jobs: Sequence[Job], report: Callable[[list[Outcome]], None] | None = None) -> list[Outcome]:
    """Run a unit of jobs in this process and write them; returns one outcome per job.

    Each job is claimed first (one that a live process holds is ``claimed``, not run).
    The rows of the unit go into one part file per study when the unit is done, and only
    then are the claims released: a unit killed midway leaves no row, and its runs are
    run again by the next sweep. After a full disk the rest of the unit is ``not run``.

    Parameters
    ----------
    jobs : sequence of Job
    report : callable, optional
        Called with the outcomes of each finished job (for live progress).
    """
    outcomes: list[Outcome] = []
    rows: dict[Path, list[dict]] = {}
    held: list[Path] = []
    stopped = ""
    say = report or (lambda _: None)
    try:
        for job in jobs:
            if stopped:
                o = Outcome(job.name, "", "not run", stopped, 0.0, job.expect_failure, str(job.study_dir))
                outcomes.append(o)
                say([o])
                continue
            claim, owner = claims.acquire(job.study_dir, job.run_id)
            if claim is None:
                o = Outcome(
                    job.name, "", "claimed", f"being run by {owner}", 0.0, job.expect_failure, str(job.study_dir)
                )
                outcomes.append(o)
                say([o])
                continue
            try:
                outcome, row = run_job(job)
            except DiskFull as exc:
                claims.release(claim)
                stopped = "the disk is full"
                outcome, row = Outcome(job.name, "", "error", str(exc), 0.0, False, str(job.study_dir)), None
            except Exception as exc:  # a bug: reported with its traceback, the sweep goes on
                claims.release(claim)
                traceback.print_exc(file=sys.stderr)
                msg = f"{type(exc).__name__}: {exc}"
                outcome, row = Outcome(job.name, "", "error", msg, 0.0, False, str(job.study_dir)), None
            if row is not None:
                rows.setdefault(job.study_dir, []).append(row)
                held.append(claim)
            outcomes.append(outcome)
            say([outcome])
        for study_dir, study_rows in rows.items():
            try:
                io.write_part(study_dir, study_rows)
            except OSError as exc:  # a full disk at the very end: the unit's runs are not recorded
                names = {r["run_dir"] or r["run_id"] for r in study_rows}
                for o in outcomes:
                    if o.study_dir == str(study_dir) and o.done and (Path(o.run_dir).name in names or not o.run_dir):
                        o.status, o.reason = "error", f"its row could not be written ({exc.strerror or exc})"
    finally:
        for claim in held:
            claims.release(claim)
    return outcomes
