"""Run one configured simulation into its results folder; no Hydra here.

The ``dualarm`` command (:mod:`dualarm.cli`) composes a config with Hydra and calls
:func:`run_one`; a notebook or a test can call it directly::

    from dualarm import Config
    from dualarm.runner import run_name, run_one
    cfg = Config().replace(controller=dict(kind="pd", name="pd"))
    outcome = run_one(cfg, "results/runs", name=run_name(cfg))

A run's folder is ``<out_root>/<study>/<run name>``, the run name being its choices
(``path=circle,controller=smc,...,seed=0``) followed by any value overrides
(``,controller.eps=0.01``), so two runs of a sweep never share a folder.

Sweeps: each job appends its :class:`Outcome` to a :class:`Ledger` (a folder of
small JSON files, shared by the parallel workers through the file system). The
process that launched the sweep prints :func:`summary` from it, so the summary does
not depend on Hydra's ``on_multirun_end`` (which is skipped when a job raises).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import tempfile
import time
import uuid
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dualarm.config import Config
from dualarm.io import METRICS, config_hash, is_complete, write_run
from dualarm.simulation import simulate
from dualarm.sinks import RerunConfig, make_sink

#: Top-level keys that choose where or how a run is written, not what is simulated:
#: they never appear in run names.
SETTINGS_KEYS = ("out_root", "study", "force", "timeseries", "rerun")
#: Groups whose option name is part of every run name (``Config.choices``, without the seed).
CHOICE_GROUPS = tuple(group for group in Config().choices if group != "seed")
#: Environment variable naming the ledger folder of the current sweep.
LEDGER_ENV = "DUALARM_LEDGER"


@dataclass
class Outcome:
    """What one job did.

    Attributes
    ----------
    name : str
        The run name (its folder's name).
    run_dir : str
        The run's folder.
    status : {"ok", "failed", "skipped", "invalid", "error"}
        ``ok``/``failed``: simulated and written (failed = object dropped or diverged);
        ``skipped``: already complete with the same config; ``invalid``: bad input,
        nothing written; ``error``: an unexpected exception (a bug), nothing written.
    reason : str
        Why it failed, was invalid or errored; empty otherwise.
    seconds : float
        Wall time of the job [s].
    """

    name: str
    run_dir: str
    status: str
    reason: str = ""
    seconds: float = 0.0


def _override_key(override: str) -> str:
    return override.lstrip("+~").split("=", 1)[0]


def value_overrides(overrides: Sequence[str]) -> list[str]:
    """The overrides that change a value of the simulation (``controller.eps=0.01``), sorted.

    Group selections (``path=square``), ``sim.seed`` (already a choice), the settings keys
    (:data:`SETTINGS_KEYS`) and ``hydra...`` are left out.
    """
    extra = []
    for override in overrides:
        key = _override_key(override)
        head = key.split(".", 1)[0]
        if "." not in key or head in SETTINGS_KEYS or head == "hydra" or key == "sim.seed":
            continue
        extra.append(override.lstrip("+~"))
    return sorted(extra)


def run_name(config: Config, overrides: Sequence[str] = (), choices: Mapping[str, str] | None = None) -> str:
    """The folder name of a run: its choices, then its value overrides.

    Parameters
    ----------
    config : Config
        The resolved configuration; its ``choices`` (option names and seed) come first.
    overrides : sequence of str
        The job's command-line overrides (Hydra's ``overrides.task``). Value overrides
        (``controller.eps=0.01``) are appended, sorted; group selections, ``sim.seed``
        and the settings keys (:data:`SETTINGS_KEYS`, ``hydra...``) are not.
    choices : mapping, optional
        Hydra's ``runtime.choices``; a group outside :data:`CHOICE_GROUPS` (``arm``,
        ``sim``) is named when its option is not ``default``.

    Returns
    -------
    str
        E.g. ``path=circle,controller=smc,disturbance=none,noise=none,payload=nominal,``
        ``uncertainty=none,object=default,seed=0,controller.eps=0.01``.
    """
    parts = [f"{k}={v}" for k, v in config.choices.items()]
    for group, option in sorted((choices or {}).items()):
        if group not in CHOICE_GROUPS and group not in SETTINGS_KEYS and "/" not in group and option != "default":
            parts.append(f"{group}={option}")
    name = ",".join(parts + value_overrides(overrides))
    return name.replace("/", "_").replace(os.sep, "_")


def check_reachable(config: Config) -> None:
    """Raise :class:`~dualarm.KinematicsError` if the path leaves the workspace (no simulation).

    Computes the joint references over the whole run, as :func:`dualarm.simulate` does
    before its first step (a few milliseconds).
    """
    from dualarm.simulation import reference  # the reference that simulate() computes first

    reference(config)


def run_one(
    config: Config | Any,
    out_dir: str | Path,
    *,
    name: str | None = None,
    rerun: RerunConfig | None = None,
    force: bool = False,
    timeseries: bool = True,
    extra_meta: Mapping[str, str] | None = None,
) -> Outcome:
    """Simulate one configuration and write it to ``out_dir/name`` (skip it if already complete).

    Parameters
    ----------
    config : Config or omegaconf.DictConfig
        A validated configuration, or a config composed by Hydra (``hydra.compose``), whose
        simulation groups are then validated into a Config (its run settings are ignored).
    out_dir : path
        The study folder, e.g. ``results/runs``.
    name : str, optional
        The run folder's name; :func:`run_name` of ``config`` by default.
    rerun : RerunConfig, optional
        The live-view sink (``off`` by default).
    force : bool
        Re-run even if the folder holds a complete run of the same config.
    timeseries : bool
        Write ``timeseries.parquet`` (the metrics are always written).
    extra_meta : mapping, optional
        More Parquet metadata, e.g. ``{"command": "dualarm path=square"}``.

    Returns
    -------
    Outcome
        Status ``ok``, ``failed`` (dropped object or divergence: the partial time
        series and a failed metrics row are written) or ``skipped``.

    Raises
    ------
    KinematicsError
        If the path is out of reach; raised before anything is written.
    """
    t0 = time.perf_counter()
    if not isinstance(config, Config):  # a composed DictConfig: validate it into a Config
        from dualarm.schema import to_app_config

        config = to_app_config(config).config
    name = name or run_name(config)
    run_dir = Path(out_dir) / name
    if not force and is_complete(run_dir, config_hash(config)):
        return Outcome(name, str(run_dir), "skipped", "complete with the same config", time.perf_counter() - t0)
    check_reachable(config)
    # A re-run first removes the old metrics, so an interrupted re-run never looks complete.
    (run_dir / METRICS).unlink(missing_ok=True)
    run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:8]}"
    sink = make_sink(rerun or RerunConfig(), run_dir, run_id, name, config)
    result = None
    try:
        result = simulate(config, on_chunk=sink.on_chunk, chunk_steps=sink.chunk_steps)
        sink.finish(result)  # Rerun's threads write the recording's tail while the Parquet files are written
        write_run(run_dir, result, run_id, extra_meta=dict(extra_meta or {}), timeseries=timeseries)
    finally:
        sink.close(result)  # a recording is closed (footer written) even if the run raised
    return Outcome(name, str(run_dir), result.status, result.reason, time.perf_counter() - t0)


class Ledger:
    """The outcomes of one sweep, one JSON file per job, in a folder shared by its workers.

    Parameters
    ----------
    path : path
        The ledger folder. A file ``total`` holds the number of jobs planned.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @classmethod
    def create(cls, total: int | None = None, root: str | Path | None = None) -> Ledger:
        """A new ledger folder below ``root`` (the system's temporary folder by default).

        Its path is exported through :data:`LEDGER_ENV`, so the sweep's jobs find it:
        local and loky workers inherit the environment, and so do SLURM jobs when
        ``root`` is on a shared file system (the results folder, say).
        """
        if root is not None:
            Path(root).mkdir(parents=True, exist_ok=True)
        ledger = cls(tempfile.mkdtemp(prefix="ledger-", dir=root))
        if total is not None:
            (ledger.path / "total").write_text(str(total))
        os.environ[LEDGER_ENV] = str(ledger.path)
        return ledger

    @classmethod
    def from_env(cls) -> Ledger | None:
        """The ledger of the sweep this process works for, if any."""
        path = os.environ.get(LEDGER_ENV)
        return cls(path) if path and Path(path).is_dir() else None

    @property
    def total(self) -> int | None:
        """Number of jobs planned, if known."""
        try:
            return int((self.path / "total").read_text())
        except (OSError, ValueError):
            return None

    def record(self, outcome: Outcome) -> int:
        """Add an outcome; return how many jobs have reported so far (this one included)."""
        final = self.path / f"{time.time_ns()}-{os.getpid()}-{uuid.uuid4().hex[:6]}.json"
        tmp = final.with_suffix(".tmp")
        tmp.write_text(json.dumps(dataclasses.asdict(outcome)))
        os.replace(tmp, final)
        return len(list(self.path.glob("*.json")))

    def outcomes(self) -> list[Outcome]:
        """Every outcome recorded, in the order the jobs finished."""
        out = []
        for path in sorted(self.path.glob("*.json")):
            try:
                out.append(Outcome(**json.loads(path.read_text())))
            except (OSError, ValueError, TypeError):
                continue
        return out

    def remove(self) -> None:
        """Delete the ledger folder and unset :data:`LEDGER_ENV`."""
        shutil.rmtree(self.path, ignore_errors=True)
        if os.environ.get(LEDGER_ENV) == str(self.path):
            del os.environ[LEDGER_ENV]


def progress_line(outcome: Outcome, done: int | None = None, total: int | None = None) -> str:
    """One line per finished job, e.g. ``[3/12] path=square,... ok 0.8 s``."""
    count = f"[{done}/{total}] " if done and total else (f"[{done}] " if done else "")
    what = outcome.status
    if outcome.status in ("failed", "invalid", "error"):
        what += f" ({outcome.reason})"
    elif outcome.status == "skipped":
        what += " (complete; force=true re-runs it)"
    return f"{count}{outcome.name} {what} {outcome.seconds:.1f} s"


def summary(outcomes: Iterable[Outcome], seconds: float, total: int | None = None) -> list[str]:
    """The end-of-sweep summary: counts, then one line per failed, invalid or errored job.

    Parameters
    ----------
    outcomes : iterable of Outcome
    seconds : float
        Total wall time of the sweep [s].
    total : int, optional
        Jobs planned; jobs that never reported (killed workers) are counted as missing.
    """
    outcomes = list(outcomes)
    count = {s: sum(o.status == s for o in outcomes) for s in ("ok", "failed", "skipped", "invalid", "error")}
    done = count["ok"] + count["failed"]
    n = len(outcomes) if total is None else total
    head = f"{n} jobs in {seconds:.1f} s: {done} done ({count['ok']} ok, {count['failed']} failed), "
    head += f"{count['skipped']} skipped"
    for status in ("invalid", "error"):
        if count[status]:
            head += f", {count[status]} {status}"
    if total is not None and len(outcomes) < total:
        head += f", {total - len(outcomes)} did not report"
    lines = [head]
    for o in outcomes:
        if o.status in ("failed", "invalid", "error"):
            lines.append(f"  {o.status}: {o.name}: {o.reason}")
    return lines
