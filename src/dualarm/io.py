"""Parquet results: the one module that writes and reads what runs produce.

A run folder holds:

- ``timeseries.parquet``: one row per control step, the column scheme of
  :mod:`dualarm.simulation`;
- ``metrics.parquet``: one row, the run's choices (path, controller, disturbance, noise,
  payload, uncertainty, object, seed) beside every metric of :mod:`dualarm.metrics`,
  plus ``run_id``, ``config_hash``, ``status`` and ``reason``.

Both files carry, in their Arrow schema metadata, ``dualarm.config`` (the resolved
configuration as JSON), ``dualarm.version``, ``dualarm.run_id`` and any extra
metadata the caller passes (e.g. ``dualarm.command``).

Writes are atomic: each file is written to a temporary name in the same folder and
renamed into place; ``metrics.parquet`` is written last, so its presence marks a
complete run. A run whose ``metrics.parquet`` is missing is incomplete.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dualarm.config import Config

TIMESERIES = "timeseries.parquet"
METRICS = "metrics.parquet"
META_CONFIG = b"dualarm.config"
META_VERSION = b"dualarm.version"
META_RUN_ID = b"dualarm.run_id"
META_PREFIX = "dualarm."


class ResultsError(RuntimeError):
    """A results folder cannot be read (missing, empty or foreign)."""


def config_hash(config: Config) -> str:
    """Short stable hash of a resolved configuration (16 hex digits)."""
    text = json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _version() -> str:
    from dualarm import __version__

    return __version__


def _metadata(config: Config, run_id: str, extra: dict[str, str] | None) -> dict[bytes, bytes]:
    meta = {
        META_CONFIG: json.dumps(config.to_dict(), sort_keys=True).encode(),
        META_VERSION: _version().encode(),
        META_RUN_ID: run_id.encode(),
    }
    for key, value in (extra or {}).items():
        meta[(META_PREFIX + key).encode()] = str(value).encode()
    return meta


def write_table_atomic(
    df: pd.DataFrame | pa.Table, path: Path, metadata: dict[bytes, bytes], use_dictionary: bool = True
) -> None:
    """Write a table to Parquet at ``path`` atomically, with schema metadata.

    Parameters
    ----------
    df : pandas.DataFrame or pyarrow.Table
    path : pathlib.Path
        Final file name; a temporary file in the same folder is renamed onto it.
    metadata : dict of bytes to bytes
        Added to the Arrow schema metadata.
    use_dictionary : bool
        Parquet dictionary encoding. Off for float time series: it saves nothing on
        them and costs two thirds of the write time.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = df if isinstance(df, pa.Table) else pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp, use_dictionary=use_dictionary)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def timeseries_table(result: Any) -> pa.Table:
    """The time series of a :class:`~dualarm.simulation.SimResult` as an Arrow table.

    Built straight from ``result.data`` (one contiguous copy, no pandas), with the
    column names of ``result.columns``; equal to ``pa.Table.from_pandas(result.to_pandas())``.
    """
    cols = np.ascontiguousarray(result.data.T)
    return pa.Table.from_arrays([pa.array(c) for c in cols], names=list(result.columns))


def metrics_row(result: Any, run_id: str) -> pd.DataFrame:
    """The one-row metrics table of a :class:`~dualarm.simulation.SimResult`."""
    row: dict[str, Any] = dict(result.config.choices)
    row["seed"] = int(result.config.sim.seed)
    row["run_id"] = run_id
    row["config_hash"] = config_hash(result.config)
    row.update(result.metrics)
    return pd.DataFrame([row])


def write_run(
    run_dir: str | Path, result: Any, run_id: str, extra_meta: dict[str, str] | None = None, timeseries: bool = True
) -> None:
    """Write a run's time series and metrics into ``run_dir``.

    Parameters
    ----------
    run_dir : path
        The run's folder (created if needed).
    result : SimResult
        What :func:`dualarm.simulate` returned (failed runs included: their partial
        time series is kept and the metrics row has ``status = "failed"``).
    run_id : str
        Unique id of the run (also the Rerun recording id).
    extra_meta : dict, optional
        More metadata, stored under ``dualarm.<key>`` (e.g. ``command``).
    timeseries : bool
        Write ``timeseries.parquet`` too (always, unless a large study turns it off).
    """
    run_dir = Path(run_dir)
    meta = _metadata(result.config, run_id, extra_meta)
    if timeseries:
        write_table_atomic(timeseries_table(result), run_dir / TIMESERIES, meta, use_dictionary=False)
    write_table_atomic(metrics_row(result, run_id), run_dir / METRICS, meta)


def read_meta(path: str | Path) -> dict[str, Any]:
    """Metadata of a dualarm Parquet file: config (dict), version, run_id and extras.

    Raises
    ------
    ResultsError
        If the file is not Parquet or has no dualarm metadata.
    """
    try:
        schema = pq.read_schema(path)
    except Exception as exc:  # pyarrow raises several types for corrupt files
        raise ResultsError(f"{path}: not a readable Parquet file ({exc})") from None
    raw = schema.metadata or {}
    if META_CONFIG not in raw:
        raise ResultsError(f"{path}: not a dualarm file (no {META_CONFIG.decode()} in its metadata)")
    meta: dict[str, Any] = {}
    for key, value in raw.items():
        k = key.decode(errors="replace")
        if k.startswith(META_PREFIX):
            meta[k[len(META_PREFIX) :]] = value.decode(errors="replace")
    meta["config"] = json.loads(meta["config"])
    return meta


def read_timeseries(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A run's time series and its metadata (see :func:`read_meta`)."""
    path = Path(path)
    if path.is_dir():
        path = path / TIMESERIES
    meta = read_meta(path)
    return pq.read_table(path).to_pandas(), meta


def read_metrics(root: str | Path) -> tuple[pd.DataFrame, list[str]]:
    """Every complete run's metrics row below ``root``.

    Corrupt or foreign Parquet files are skipped and reported, never raised.

    Parameters
    ----------
    root : path
        A study, a sweep or a single run folder.

    Returns
    -------
    metrics : pandas.DataFrame
        One row per run, with a ``run_dir`` column (path relative to ``root``).
    problems : list of str
        One line per file that was skipped, and per run folder with a time series but
        no metrics (an interrupted run).
    """
    root = Path(root)
    if not root.exists():
        raise ResultsError(f"{root}: no such folder")
    rows, problems = [], []
    for path in sorted(root.rglob(METRICS)):
        try:
            read_meta(path)
            df = pq.read_table(path).to_pandas()
        except ResultsError as exc:
            problems.append(f"skipped {exc}")
            continue
        except Exception as exc:
            problems.append(f"skipped {path}: unreadable ({exc})")
            continue
        df["run_dir"] = str(path.parent.relative_to(root)) if path.parent != root else "."
        rows.append(df)
    for path in sorted(root.rglob(TIMESERIES)):
        if not (path.parent / METRICS).exists():
            problems.append(f"incomplete run {path.parent}: time series but no metrics (interrupted?)")
    metrics = pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()
    return metrics, problems


def is_complete(run_dir: str | Path, cfg_hash: str) -> bool:
    """True if ``run_dir`` holds a readable metrics file of the same resolved config."""
    path = Path(run_dir) / METRICS
    if not path.exists():
        return False
    try:
        df = pq.read_table(path, columns=["config_hash"]).to_pandas()
    except Exception:
        return False
    return len(df) == 1 and df["config_hash"].iloc[0] == cfg_hash
