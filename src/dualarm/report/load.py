"""Reading a results folder for the report: metrics rows, their configs, their time series.

Everything comes from what runs wrote; nothing is simulated. Two layouts are read, in
any mix, through :func:`dualarm.batch.merge_results` (each run counted once, by its
``config_hash``):

- per-run folders (``<run>/metrics.parquet`` and ``timeseries.parquet``, as the Hydra
  runner writes them; :func:`dualarm.io.read_metrics`, :func:`dualarm.io.read_meta`);
- batched datasets (``<study>/metrics/controller=.../<unit>.parquet``, one row per run,
  the run's config in its ``config`` column; time series under ``traces/`` only when the
  study wrote them). Any folder below the results folder that holds a ``metrics/``
  dataset folder is read as one. A batched run's ``run_dir`` is
  ``<unit file>#<run_id>``; its time series is read on demand from the unit's traces
  file, filtered by ``run_id`` (never all traces at once).

Each metrics row gets the run's resolved configuration flattened into columns named
``cfg.<group>.<key>`` (e.g. ``cfg.controller.eps``), plus ``command`` and ``version`` from
the file's metadata, so that sweeps over a parameter can be tabulated and plotted.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow.parquet as pq

from dualarm.io import METRICS, TIMESERIES, ResultsError, read_meta, read_timeseries

CHOICES = ["path", "controller", "disturbance", "noise", "payload", "uncertainty", "object"]
CFG = "cfg."


class ReportError(RuntimeError):
    """The report cannot be built (an empty, missing or foreign results folder)."""


def flatten(config: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested config dict -> ``{"group.key": value}``; lists become tuples (hashable)."""
    out: dict[str, Any] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, list):
            out[name] = tuple(value)
        else:
            out[name] = value
    return out


@dataclass
class Results:
    """What a results folder holds.

    Attributes
    ----------
    root : pathlib.Path
        The folder the report was asked for (the first one, when several are merged).
    runs : pandas.DataFrame
        One row per distinct run (by ``config_hash``): the metrics row, ``run_dir``,
        ``source``, ``command``, ``version``, ``config_json`` and ``cfg.<group>.<key>``
        columns; batched runs also have ``scenario`` and ``block_id``.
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
    _traces: dict[str, tuple[Path, str]] = field(default_factory=dict, repr=False)
    _ts: dict[str, pd.DataFrame] = field(default_factory=dict, repr=False)
    _bad_ts: set[str] = field(default_factory=set, repr=False)
    _swept: list[str] | None = field(default=None, repr=False)
    _group_swept: dict[tuple, list[str]] | None = field(default=None, repr=False)

    def timeseries(self, run_dir: str) -> pd.DataFrame:
        """The time series of one run (cached), read with :func:`dualarm.io.read_timeseries`.

        Raises
        ------
        dualarm.io.ResultsError
            If the run wrote no (readable) time series.
        """
        if run_dir not in self._ts:
            if run_dir in self._traces:
                path, run_id = self._traces[run_dir]
                table = pq.read_table(path, partitioning=None, filters=[("run_id", "==", run_id)])
                df = table.to_pandas().drop(columns=["run_id", "seed", "scenario"], errors="ignore")
                if df.empty:
                    raise ResultsError(f"{path}: no time series of run {run_id}")
            else:
                df, _ = read_timeseries(self._base / run_dir)
            self._ts[run_dir] = df
        return self._ts[run_dir]

    @property
    def _base(self) -> Path:
        return self.base if self.base is not None else self.root

    def has_timeseries(self, run_dir: str) -> bool:
        """True if the run wrote a readable time series (an unreadable one is listed in ``problems``).

        A batched run without traces answers False without reading anything.
        """
        if run_dir in self._ts:
            return True
        if run_dir in self._bad_ts:
            return False
        if run_dir not in self._traces and not (self._base / run_dir / TIMESERIES).exists():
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
        out = []
        for col in cols:
            n = self.runs.groupby(keys, dropna=False)[col].nunique(dropna=False)
            if (n > 1).any():
                out.append(col)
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


def _batched_roots(root: Path) -> list[Path]:
    """Folders at or below ``root`` that hold a batched ``metrics/`` dataset folder."""
    from dualarm.batch import METRICS_DIR

    out = []
    for path in sorted(root.rglob(METRICS_DIR)):
        rel = path.relative_to(root).parts
        if path.is_dir() and not any(p.startswith((".", "_")) for p in rel):
            out.append(path.parent)
    return out


@dataclass
class _Unit:
    """A batched unit file: where it is, its traces file (if any) and its metadata."""

    path: Path
    traces: Path | None
    meta: dict[str, str]


def _units(broot: Path) -> dict[str, _Unit]:
    """``block_id -> _Unit`` of the unit files of one batched folder (metadata read once per file)."""
    from dualarm.batch import METRICS_DIR, TRACES_DIR

    out: dict[str, _Unit] = {}
    mroot = broot / METRICS_DIR
    for path in sorted(mroot.rglob("*.parquet")):
        try:
            raw = pq.read_schema(path).metadata or {}
        except Exception:  # read_batched lists it as a problem
            continue
        meta = {k.decode(errors="replace"): v.decode(errors="replace") for k, v in raw.items()}
        block = meta.get("dualarm.block_id", path.stem)
        tpath = broot / TRACES_DIR / path.relative_to(mroot)
        out[block] = _Unit(path, tpath if tpath.is_file() else None, meta)
    return out


def _rel(path: Path, base: Path) -> str:
    rel = os.path.relpath(path, base)
    return Path(rel).as_posix()


def load(root: str | Path | Sequence[str | Path]) -> Results:
    """Read every complete run below ``root`` (or below each of several folders).

    Parameters
    ----------
    root : path or sequence of path
        A study, a sweep or a single run folder, per-run or batched; several folders
        (e.g. one per machine) are merged, each run counted once by ``config_hash``.

    Returns
    -------
    Results

    Raises
    ------
    ReportError
        If a folder does not exist or none holds a readable dualarm run.
    """
    from dualarm.batch import merge_results

    roots = [Path(root)] if isinstance(root, (str, os.PathLike)) else [Path(r) for r in root]
    if not roots:
        raise ReportError("no results folder given")
    for r in roots:
        if not r.is_dir():
            raise ReportError(f"{r}: no such folder")
    base = roots[0] if len(roots) == 1 else Path(os.path.commonpath([str(r.resolve()) for r in roots]))
    dirs: list[Path] = []
    for r in roots:
        dirs += [r, *(b for b in _batched_roots(r) if b != r)]
    try:
        metrics = merge_results(dirs)
    except ResultsError as exc:
        raise ReportError(str(exc)) from None
    problems = list(dict.fromkeys(metrics.attrs.get("problems", [])))  # a subfolder is read twice
    duplicates = int(metrics.attrs.get("duplicates", 0))
    where = " or ".join(str(r) for r in roots)
    if metrics.empty:
        if problems:
            raise ReportError(f"{where}: no dualarm runs found ({len(problems)} file(s) skipped, first: {problems[0]})")
        raise ReportError(f"{where}: no dualarm runs found (no {METRICS} or batched metrics/ dataset below)")
    if "run_dir" not in metrics.columns:
        metrics["run_dir"] = None
    units: dict[str, dict[str, _Unit]] = {}
    extra: list[dict[str, Any]] = []
    configs: dict[str, dict[str, Any]] = {}
    traces: dict[str, tuple[Path, str]] = {}
    run_dirs: list[str] = []
    for rec in metrics.to_dict("records"):
        source = Path(rec["source"])
        if isinstance(rec.get("run_dir"), str):  # a per-run folder
            full = source / rec["run_dir"]
            run_dir = _rel(full, base)
            meta = read_meta(full / METRICS)
            cfg = meta["config"]
            command, version = meta.get("command", ""), meta.get("version", "")
        else:  # a row of a batched unit
            if str(source) not in units:
                units[str(source)] = _units(source)
            unit = units[str(source)].get(str(rec.get("block_id")))
            cfg = json.loads(rec["config"])
            run_id = str(rec["run_id"])
            where_unit = _rel(unit.path, base) if unit else _rel(source, base) + f"/{rec.get('block_id')}"
            run_dir = f"{where_unit}#{run_id}"
            meta = unit.meta if unit else {}
            study = meta.get("dualarm.study", "?")
            command = f"batched: study {study}, unit {rec.get('block_id')}, seed {rec['seed']} (dualarm.batch)"
            version = meta.get("dualarm.version", "")
            if unit is not None and unit.traces is not None:
                traces[run_dir] = (unit.traces, run_id)
        run_dirs.append(run_dir)
        configs[run_dir] = cfg
        row = {CFG + k: v for k, v in flatten(cfg).items()}
        row["command"] = command
        row["version"] = version
        row["config_json"] = json.dumps(cfg, sort_keys=True, indent=1)
        extra.append(row)
    metrics["run_dir"] = run_dirs
    metrics = metrics.drop(columns=["config"], errors="ignore")
    runs = pd.concat([metrics.reset_index(drop=True), pd.DataFrame(extra)], axis=1)
    for col in CHOICES:
        runs[col] = runs[col].astype(str)
    runs["seed"] = runs["seed"].astype(int)
    runs = runs.sort_values(["run_dir"], kind="stable").reset_index(drop=True)
    if duplicates:
        problems.append(
            f"{duplicates} run(s) found in more than one folder (same config_hash): each counted once, "
            "from the first folder that has it"
        )
    return Results(
        root=roots[0],
        runs=runs,
        problems=problems,
        configs=configs,
        base=base,
        roots=roots,
        duplicates=duplicates,
        _traces=traces,
    )
