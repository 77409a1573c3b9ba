"""Reading a results folder for the report: metrics rows, their configs, their time series.

Everything comes from what runs wrote (:func:`dualarm.io.read_metrics`,
:func:`dualarm.io.read_meta`, :func:`dualarm.io.read_timeseries`); nothing is simulated.

Each metrics row gets the run's resolved configuration flattened into columns named
``cfg.<group>.<key>`` (e.g. ``cfg.controller.eps``), plus ``command`` and ``version`` from
the file's metadata, so that sweeps over a parameter can be tabulated and plotted.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from dualarm.io import METRICS, ResultsError, read_meta, read_metrics, read_timeseries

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
        The folder the report was asked for.
    runs : pandas.DataFrame
        One row per complete run: the metrics row, ``run_dir``, ``command``, ``version``,
        ``config_json`` and ``cfg.<group>.<key>`` columns.
    problems : list of str
        Files that were skipped (corrupt, foreign) and interrupted runs.
    configs : dict
        ``run_dir`` -> the run's full config dict.
    """

    root: Path
    runs: pd.DataFrame
    problems: list[str] = field(default_factory=list)
    configs: dict[str, dict[str, Any]] = field(default_factory=dict)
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
            path = self.root / run_dir
            df, _ = read_timeseries(path)
            self._ts[run_dir] = df
        return self._ts[run_dir]

    def has_timeseries(self, run_dir: str) -> bool:
        """True if the run folder holds a readable time series (an unreadable one is listed in ``problems``)."""
        if run_dir in self._ts:
            return True
        if run_dir in self._bad_ts or not (self.root / run_dir / "timeseries.parquet").exists():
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


def load(root: str | Path) -> Results:
    """Read every complete run below ``root``.

    Parameters
    ----------
    root : path
        A study, a sweep or a single run folder.

    Returns
    -------
    Results

    Raises
    ------
    ReportError
        If the folder does not exist or holds no readable dualarm run.
    """
    root = Path(root)
    if not root.is_dir():
        raise ReportError(f"{root}: no such folder")
    try:
        metrics, problems = read_metrics(root)
    except ResultsError as exc:
        raise ReportError(str(exc)) from None
    if metrics.empty:
        if problems:
            raise ReportError(f"{root}: no dualarm runs found ({len(problems)} file(s) skipped, first: {problems[0]})")
        raise ReportError(f"{root}: no dualarm runs found (no {METRICS} below this folder)")
    extra: list[dict[str, Any]] = []
    configs: dict[str, dict[str, Any]] = {}
    for run_dir in metrics["run_dir"]:
        meta = read_meta(root / run_dir / METRICS)
        cfg = meta["config"]
        configs[run_dir] = cfg
        row = {CFG + k: v for k, v in flatten(cfg).items()}
        row["command"] = meta.get("command", "")
        row["version"] = meta.get("version", "")
        row["config_json"] = json.dumps(cfg, sort_keys=True, indent=1)
        extra.append(row)
    runs = pd.concat([metrics.reset_index(drop=True), pd.DataFrame(extra)], axis=1)
    for col in CHOICES:
        runs[col] = runs[col].astype(str)
    runs["seed"] = runs["seed"].astype(int)
    runs = runs.sort_values(["run_dir"], kind="stable").reset_index(drop=True)
    return Results(root=root, runs=runs, problems=list(problems), configs=configs)
