"""Reading a results folder for the report: metrics rows, their configs, their time series.

Everything comes from what runs wrote; nothing is simulated, and no simulation code is
imported. The runs are the rows of the metrics table of every study folder at or below
the results folder (``<study>/metrics.parquet`` and its unmerged parts, read through
:func:`dualarm.store.merge_results`: each run counted once, by its ``config_hash``). A
run's time series is read on demand from ``<study>/<run_dir>/timeseries.parquet``.

Nothing untrusted is read: a row whose config does not hash to its run id, or that names a
folder outside its study, is skipped (:func:`dualarm.store.table.row_problem`); a time series
is read only when it is the file its row records (SHA-256 and size), embeds that run's id
and config, and its pages pass their checksums. What is skipped is listed in ``problems``.

Each run is keyed by its folder relative to the report's base (``run_dir`` here:
``<study>/<run>``; ``<study>#<run_id>`` for a run that wrote no files). Each metrics row
gets the run's resolved configuration flattened into columns named ``cfg.<group>.<key>``
(e.g. ``cfg.controller.eps``), so that sweeps over a parameter can be tabulated and plotted.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from dualarm.locations import TIMESERIES
from dualarm.schema import CFG_PREFIX, CHOICE_COLUMNS, CHOICE_DEFAULTS, PLANT_PREFIX
from dualarm.store import ResultsError, flatten, merge_results, read_timeseries, study_dirs
from dualarm.store.claims import running
from dualarm.store.files import check_file
from dualarm.store.table import row_files, row_problem
from dualarm.store.timeseries import check_identity

CHOICES = [c for c in CHOICE_COLUMNS if c != "seed"]
CFG = CFG_PREFIX


class ReportError(RuntimeError):
    """The report cannot be built (an empty, missing or foreign results folder)."""


@dataclass
class Results:
    """What a results folder holds.

    Attributes
    ----------
    root : pathlib.Path
        The folder the report was asked for (the first one, when several are merged).
    runs : pandas.DataFrame
        One row per distinct run (by ``config_hash``): the metrics row, ``run_dir`` (the
        run's key, see the module docstring), ``source``, ``command``, ``version``,
        ``config_json``, ``scenario`` (the study block) and ``cfg.<group>.<key>`` columns.
    problems : list of str
        Files that were skipped (corrupt, foreign), interrupted runs and blocks, and
        duplicate runs counted once.
    configs : dict
        ``run_dir`` -> the run's full config dict.
    base : pathlib.Path, optional
        The folder ``run_dir`` is relative to (``root`` by default; the common parent
        of the merged folders).
    roots : list of pathlib.Path
        Every folder merged into the report.
    duplicates : int
        Runs found more than once (in several folders) and counted once.
    """

    root: Path
    runs: pd.DataFrame
    problems: list[str] = field(default_factory=list)
    configs: dict[str, dict[str, Any]] = field(default_factory=dict)
    base: Path | None = None
    roots: list[Path] = field(default_factory=list)
    duplicates: int = 0
    #: ``run_dir`` -> (the run's id, the checksums of the files its row records).
    recorded: dict[str, tuple[str, dict[str, Any] | None]] = field(default_factory=dict, repr=False)
    _ts: dict[str, pd.DataFrame] = field(default_factory=dict, repr=False)
    _bad_ts: set[str] = field(default_factory=set, repr=False)
    _swept: list[str] | None = field(default=None, repr=False)
    _group_swept: dict[tuple, list[str]] | None = field(default=None, repr=False)
    _grouped: pd.DataFrame | None = field(default=None, repr=False)  # dualarm.report.labels.group_runs, once

    def timeseries(self, run_dir: str) -> pd.DataFrame:
        """The time series of one run (cached), read with :func:`dualarm.store.read_timeseries`.

        Raises
        ------
        dualarm.store.ResultsError
            If the run wrote no (readable) time series.
        """
        if run_dir not in self._ts:
            if "#" in run_dir:
                raise ResultsError(f"{run_dir}: the run wrote no time series (timeseries=false)")
            folder = self._base / run_dir
            if folder.is_symlink():
                raise ResultsError(f"{run_dir}: the run's folder is a symbolic link, not the folder the run wrote")
            path = folder / TIMESERIES
            run_id, files = self.recorded.get(run_dir, ("", None))
            problem = check_file(path, (files or {}).get(TIMESERIES)) or check_identity(path, run_id)
            if problem is not None:
                raise ResultsError(f"{run_dir}: {problem}")
            df, _ = read_timeseries(path)
            self._ts[run_dir] = df
        return self._ts[run_dir]

    @property
    def _base(self) -> Path:
        return self.base if self.base is not None else self.root

    def has_timeseries(self, run_dir: str) -> bool:
        """True if the run wrote a readable time series (an unreadable one is listed in ``problems``).

        A run without a folder answers False without reading anything.
        """
        if run_dir in self._ts:
            return True
        if run_dir in self._bad_ts or "#" in run_dir:
            return False
        if not (self._base / run_dir / TIMESERIES).exists():
            return False
        try:
            self.timeseries(run_dir)
        except Exception as exc:  # pyarrow raises several types for corrupt files
            self._bad_ts.add(run_dir)
            self.problems.append(f"skipped the time series of {run_dir}: {exc}")
            return False
        return True

    def swept(self) -> list[str]:
        """Config keys (``cfg.*``) that differ between runs sharing the same choices and seed.

        These are parameters a sweep overrode beyond the named choices, e.g.
        ``cfg.controller.eps`` in the chattering study.
        """
        if self._swept is not None:
            return list(self._swept)
        cols = [c for c in self.runs.columns if c.startswith(CFG) and c != "cfg.sim.seed"]
        keys = [*CHOICES, "seed"]
        n = self.runs.groupby(keys, dropna=False)[cols].nunique(dropna=False) if cols else pd.DataFrame()
        out = [c for c in cols if (n[c] > 1).any()]
        self._swept = out
        return list(out)

    def swept_in(self, row: pd.Series) -> list[str]:
        """The swept keys (:meth:`swept`) that vary among the runs sharing this run's choices.

        The SMC (sign) run of a folder that also sweeps ``controller.eps`` of smc_sat is not
        a variant: its label carries no ``eps``.
        """
        if self._group_swept is None:
            keys = self.swept()
            table: dict[tuple, list[str]] = {}
            for group, runs in self.runs.groupby(CHOICES, dropna=False):
                table[tuple(group)] = [c for c in keys if runs[c].nunique(dropna=False) > 1]
            self._group_swept = table
        return list(self._group_swept.get(tuple(row[c] for c in CHOICES), []))

    def kind_columns(self) -> list[str]:
        """The columns that tell runs of a kind apart (those a run's labels and scenario are made of): the
        choices, the study block, the swept keys (:meth:`swept`) and the sensor's level and rate estimate.
        Runs that agree on them differ in their seed and their metrics only."""
        cols = [*CHOICES, "scenario", *self.swept(), f"{CFG}sensor.sigma", f"{CFG}sensor.velocity"]
        return [c for c in dict.fromkeys(cols) if c in self.runs.columns]

    def per_kind(self, fn: Callable[[pd.Series], Any], runs: pd.DataFrame | None = None) -> list[Any]:
        """``[fn(row) for each row of runs]`` (``self.runs`` by default), ``fn`` called once per kind of run.

        ``fn`` must read only :meth:`kind_columns` (a run's label, scenario or variant), so that a
        study of a thousand seeds of four kinds calls it four times.
        """
        runs = self.runs if runs is None else runs
        cols = [c for c in self.kind_columns() if c in runs.columns]
        keys = list(zip(*(_hashable(runs[c].tolist()) for c in cols), strict=True)) if cols else [()] * len(runs)
        done: dict[tuple, Any] = {}
        out = []
        for i, key in enumerate(keys):
            try:
                if key not in done:
                    done[key] = fn(runs.iloc[i])
                out.append(done[key])
            except TypeError:  # a value that cannot be a key (a list): this row on its own
                out.append(fn(runs.iloc[i]))
        return out


def _hashable(values: list[Any]) -> list[Any]:
    """NaN as None, so that the runs without a key are of one kind (NaN is not equal to itself)."""
    return [None if isinstance(v, float) and v != v else v for v in values]


def _rel(path: Path, base: Path) -> str:
    return Path(os.path.relpath(path, base)).as_posix()


def load(root: str | Path | Sequence[str | Path], merge: bool = False) -> Results:
    """Read every complete run of the study folder(s) at ``root``.

    Parameters
    ----------
    root : path or sequence of path
        A study folder, or several (e.g. one per machine), merged with each run counted
        once by ``config_hash``.
    merge : bool
        Allow a folder that holds several studies (``results/``), merged into one report;
        without it such a folder is refused, naming its studies.

    Returns
    -------
    Results

    Raises
    ------
    ReportError
        If a folder does not exist, holds no readable dualarm run, or holds several
        studies and ``merge`` is False.
    """
    roots = [Path(root)] if isinstance(root, (str, os.PathLike)) else [Path(r) for r in root]
    if not roots:
        raise ReportError("no results folder given")
    for r in roots:
        if not r.is_dir():
            raise ReportError(f"{r}: no such folder")
        studies = study_dirs(r)
        if len(studies) > 1 and not merge:
            names = ", ".join(_rel(d, r) for d in studies[:6]) + (" ..." if len(studies) > 6 else "")
            raise ReportError(
                f"{r} holds {len(studies)} studies ({names}): give one of them, e.g. dualarm-report "
                f"{studies[0]}, or add --merge to report them all together"
            )
    base = roots[0] if len(roots) == 1 else Path(os.path.commonpath([str(r.resolve()) for r in roots]))
    try:
        metrics = merge_results(roots)
    except ResultsError as exc:
        raise ReportError(str(exc)) from None
    problems = list(dict.fromkeys(metrics.attrs.get("problems", [])))
    for r in roots:
        for d in study_dirs(r):
            problems += [f"run {run_id} is being run by {who} (not in this report yet)" for run_id, who in running(d)]
    duplicates = int(metrics.attrs.get("duplicates", 0))
    where = " or ".join(str(r) for r in roots)
    if metrics.empty:
        if problems:
            raise ReportError(f"{where}: no dualarm runs found ({len(problems)} file(s) skipped, first: {problems[0]})")
        raise ReportError(f"{where}: no dualarm runs found (no metrics.parquet below it)")
    extra: list[dict[str, Any]] = []
    configs: dict[str, dict[str, Any]] = {}
    recorded: dict[str, tuple[str, dict[str, Any] | None]] = {}
    keys: list[str] = []
    trusted: list[int] = []
    # only the columns the checks and the keys read: a row's dict of every metric costs more than the checks
    needed = [c for c in ("run_id", "config", "config_hash", "run_dir", "files", "source", "study_dir") if c in metrics]
    for i, rec in enumerate(metrics[needed].to_dict("records")):
        study = Path(rec["source"]) / str(rec["study_dir"])
        problem = row_problem(rec)
        if problem is not None:
            problems.append(f"skipped run {rec.get('run_id')!r} of {study}: {problem}")
            continue
        run = str(rec.get("run_dir") or "")
        key = _rel(study / run, base) if run else f"{_rel(study, base)}#{rec['run_id']}"
        cfg = json.loads(rec["config"])
        trusted.append(i)
        keys.append(key)
        configs[key] = cfg
        recorded[key] = (rec["run_id"], row_files(rec))
        row = {CFG + k: v for k, v in flatten(cfg, hashable=True).items()}
        row["config_json"] = rec["config"]  # the JSON the run wrote, checked above
        extra.append(row)
    if not trusted:
        raise ReportError(f"{where}: no dualarm run can be trusted ({len(problems)} skipped, first: {problems[0]})")
    metrics = metrics.iloc[trusted].reset_index(drop=True)
    # the config's flattened columns (group.key) give way to cfg.group.key; the drawn plant's (plant.*) stay
    flat = [c for c in metrics.columns if "." in c and not c.startswith(PLANT_PREFIX)]
    metrics = metrics.drop(columns=flat + ["config", "files"], errors="ignore")
    metrics["run_dir"] = keys
    if "scenario" not in metrics.columns:
        metrics["scenario"] = None
    metrics["scenario"] = metrics["scenario"].replace("", None)
    runs = pd.concat([metrics.reset_index(drop=True), pd.DataFrame(extra)], axis=1)
    for col in CHOICES:
        if col not in runs.columns:  # a table older than the group: its runs had the group's default
            runs[col] = CHOICE_DEFAULTS[col]
        if col in CHOICE_DEFAULTS:  # a merge of older and newer tables: the older rows had the default
            runs[col] = runs[col].fillna(CHOICE_DEFAULTS[col])
        runs[col] = runs[col].astype(str)
    runs["seed"] = runs["seed"].astype(int)
    for col in ("command", "version"):
        if col not in runs.columns:
            runs[col] = ""
        runs[col] = runs[col].fillna("").astype(str)
    runs = runs.sort_values(["run_dir"], kind="stable").reset_index(drop=True)
    if duplicates:
        problems.append(
            f"{duplicates} run(s) found in more than one folder (same config_hash): each counted once, "
            "from the first folder that has it"
        )
    return Results(
        root=roots[0], runs=runs, problems=problems, configs=configs, base=base, roots=roots, duplicates=duplicates,
        recorded=recorded,
    )  # fmt: skip
