"""Parquet results: the one module that writes and reads what runs produce.

The results of a study folder (``<out_root>/<study>/``, names in :mod:`dualarm.locations`):

- ``metrics.parquet``: **the study's metrics table**, one row per run: its id and folder,
  its choices (path, controller, ..., seed), every value of its resolved configuration
  as a column named by its key (``controller.eps``, ``sim.dt``; vectors as lists), every
  metric of :mod:`dualarm.metrics`, and the run's provenance (package version, command,
  value overrides, finish time, the whole config as JSON). Any Parquet reader reads it as
  one table: ``pyarrow.parquet.read_table``, DuckDB's ``read_parquet`` or polars'
  ``read_parquet``, with no dualarm code.
- ``<run>/timeseries.parquet``: one row per control step (the column scheme of
  :mod:`dualarm.simulation`), reached from the table by ``run_dir`` (the folder, relative
  to the study) or ``run_id``.
- ``.parts/*.arrow``: rows of runs that are complete but not yet merged into the table
  (a sweep in progress, or one that was killed), as Arrow IPC files (see
  :data:`PART_SUFFIX`). :func:`consolidate` merges them, under the study's lock;
  :func:`read_study` reads the table and the parts together.

Every file carries, in its Arrow schema metadata, ``dualarm.version`` and, for a time
series, ``dualarm.config`` (the resolved configuration as JSON) and ``dualarm.run_id``.

Writes are atomic: each file is written under a hidden temporary name in its folder
(``.<name>~<pid>~<token>~<host>.tmp``) and renamed into place, with the permissions the
process's umask gives (not the 0600 of a bare temporary file). A run's row is written
only after its time series, so a row marks a complete run.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import secrets
import socket
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.ipc
import pyarrow.parquet as pq

from dualarm.config import Config
from dualarm.locations import LOCK, METRICS, PARTS_DIR, TIMESERIES

META_CONFIG = b"dualarm.config"
META_VERSION = b"dualarm.version"
META_RUN_ID = b"dualarm.run_id"
META_PREFIX = "dualarm."
HOST = socket.gethostname()

#: Columns that identify a run and where it came from (first in every table row).
ID_COLUMNS = ("run_id", "run_dir", "study", "scenario")
#: The choice columns: the option name of every group, and the seed.
CHOICE_COLUMNS = ("path", "controller", "disturbance", "noise", "payload", "uncertainty", "object", "seed")


class ResultsError(RuntimeError):
    """A results folder cannot be read (missing, empty or foreign)."""


def config_hash(config: Config) -> str:
    """Short stable hash of a resolved configuration (16 hex digits); a run's id."""
    text = json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _version() -> str:
    from dualarm import __version__

    return __version__


# --------------------------------------------------------------------------- atomic files


def _file_mode() -> int:
    """The mode a new file gets under this process's umask (0644 under umask 022)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_MODE = _file_mode()


def temporary_name(path: Path) -> Path:
    """A hidden temporary name beside ``path``, naming this process and host: ``.<name>~<pid>~<token>~<host>.tmp``."""
    return path.with_name(f".{path.name}~{os.getpid()}~{secrets.token_hex(3)}~{HOST}.tmp")


def temporary_owner(path: Path) -> tuple[str, int] | None:
    """(host, pid) of a name made by :func:`temporary_name` (or a claim being made), else None."""
    stem = path.name.removesuffix(".tmp")
    parts = stem.rsplit("~", 3)
    if len(parts) != 4 or not parts[1].isdigit():
        return None
    return parts[3], int(parts[1])


@contextlib.contextmanager
def atomic_file(path: str | Path) -> Iterator[Path]:
    """Write ``path`` through a temporary file renamed into place on success.

    Yields the temporary path; on an exception the temporary file is removed and
    ``path`` is left as it was. The file gets the umask's permissions.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_name(path)
    try:
        yield tmp
        os.chmod(tmp, _MODE)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


#: Parquet settings of a time series: ~100 float64 columns of smooth signals. Byte-stream-split
#: encoding with LZ4 makes the file 20 % smaller and the write 20 % faster than the default
#: (dictionary encoding and snappy); no column statistics (a time series is always read whole).
#: Measured on the default run: 2.7 MB in 10.7 ms against 3.4 MB in 13.2 ms. pyarrow, DuckDB
#: and polars read it.
TIMESERIES_WRITE = dict(use_dictionary=False, compression="lz4", use_byte_stream_split=True, write_statistics=False)


def write_table_atomic(
    table: pa.Table | Any,
    path: str | Path,
    metadata: Mapping[bytes, bytes] | None = None,
    use_dictionary: bool = True,
    **options: Any,
) -> None:
    """Write a table to Parquet at ``path`` atomically, with schema metadata.

    Parameters
    ----------
    table : pyarrow.Table or pandas.DataFrame
    path : path
        Final file name.
    metadata : mapping of bytes to bytes, optional
        Added to the Arrow schema metadata.
    use_dictionary : bool
        Parquet dictionary encoding.
    **options
        More options of :func:`pyarrow.parquet.write_table` (see :data:`TIMESERIES_WRITE`).
    """
    if not isinstance(table, pa.Table):
        table = pa.Table.from_pandas(table, preserve_index=False)
    if metadata:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
    with atomic_file(path) as tmp:
        pq.write_table(table, tmp, **{"use_dictionary": use_dictionary, **options})


def dead_temporaries(folder: str | Path) -> list[Path]:
    """Temporary files below ``folder`` left by processes of this host that are gone."""
    out = []
    for tmp in Path(folder).rglob(".*.tmp"):
        who = temporary_owner(tmp)
        if who is not None and who[0] == HOST and not pid_alive(who[1]):
            out.append(tmp)
    return out


def pid_alive(pid: int) -> bool:
    """Whether a process of this host with this pid exists."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_parquet(path: str | Path, columns: Sequence[str] | None = None) -> pa.Table:
    """One Parquet file as an Arrow table (``ParquetFile``: it avoids ``pyarrow.dataset``, 0.3 s to import).

    Columns asked for that the file does not have are left out.
    """
    with pq.ParquetFile(path) as f:
        if columns is not None:
            names = set(f.schema_arrow.names)
            columns = [c for c in columns if c in names]
        return f.read(columns=columns)


# --------------------------------------------------------------------------- time series


def metadata(config: Config, run_id: str, extra: Mapping[str, str] | None = None) -> dict[bytes, bytes]:
    """The schema metadata of a run's files: config, version, run id and extras (``dualarm.<key>``)."""
    meta = {
        META_CONFIG: json.dumps(config.to_dict(), sort_keys=True).encode(),
        META_VERSION: _version().encode(),
        META_RUN_ID: run_id.encode(),
    }
    for key, value in (extra or {}).items():
        meta[(META_PREFIX + key).encode()] = str(value).encode()
    return meta


def timeseries_table(result: Any) -> pa.Table:
    """The time series of a :class:`~dualarm.simulation.SimResult` as an Arrow table.

    Built straight from ``result.data`` (one contiguous copy, no pandas), with the
    column names of ``result.columns``; equal to ``pa.Table.from_pandas(result.to_pandas())``.
    """
    cols = np.ascontiguousarray(result.data.T)
    return pa.Table.from_arrays([pa.array(c) for c in cols], names=list(result.columns))


def write_timeseries(
    run_dir: str | Path, result: Any, run_id: str, extra_meta: Mapping[str, str] | None = None
) -> Path:
    """Write ``<run_dir>/timeseries.parquet`` atomically; returns its path."""
    path = Path(run_dir) / TIMESERIES
    meta = metadata(result.config, run_id, extra_meta)
    write_table_atomic(timeseries_table(result), path, meta, **TIMESERIES_WRITE)
    return path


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


def read_timeseries(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """A run's time series (a :class:`pandas.DataFrame`) and its metadata (see :func:`read_meta`)."""
    path = Path(path)
    if path.is_dir():
        path = path / TIMESERIES
    meta = read_meta(path)
    return read_parquet(path).to_pandas(), meta


def timeseries_rows(path: str | Path) -> int | None:
    """Rows of a time series file by its footer, or None when it is missing or unreadable."""
    try:
        return int(pq.read_metadata(path).num_rows)
    except Exception:  # missing, truncated, foreign
        return None


# --------------------------------------------------------------------------- the metrics table


def flatten(config: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested config dict -> ``{"group.key": value}`` (lists stay lists)."""
    out: dict[str, Any] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = list(value) if isinstance(value, tuple) else value
    return out


def metrics_row(
    result: Any,
    *,
    run_id: str,
    run_dir: str = "",
    study: str = "",
    scenario: str = "",
    timeseries: bool = False,
    recording: bool = False,
    extra: Mapping[str, Any] | None = None,
    cfg_hash: str | None = None,
) -> dict[str, Any]:
    """One row of the metrics table for a :class:`~dualarm.simulation.SimResult`.

    Parameters
    ----------
    result : SimResult
    run_id : str
        The run's id (its config hash).
    run_dir : str
        The run's folder relative to the study folder ("" when the run wrote no files).
    study, scenario : str
        The study, and the block of the study the run belongs to.
    timeseries, recording : bool
        Whether the run's time series and Rerun recording were written.
    extra : mapping, optional
        More columns (``command``, ``overrides`` ...).
    cfg_hash : str, optional
        :func:`config_hash` of the run's config, when the caller has it (a job's run id).
    """
    cfg = result.config
    d = cfg.to_dict()
    row: dict[str, Any] = {"run_id": run_id, "run_dir": run_dir, "study": study, "scenario": scenario}
    row.update(cfg.choices)
    row["seed"] = int(cfg.sim.seed)
    row["config_hash"] = cfg_hash or config_hash(cfg)
    row.update(result.metrics)
    row["wall_time"] = float(result.wall_time)
    row["rows"] = int(len(result.data))
    row["timeseries"] = bool(timeseries)
    row["recording"] = bool(recording)
    row["version"] = _version()
    row["finished"] = time.time()
    row.update(extra or {})
    row.update(flatten(d))
    row["config"] = json.dumps(d, sort_keys=True)
    return row


def rows_table(rows: Sequence[Mapping[str, Any]]) -> pa.Table:
    """Rows (dicts) as an Arrow table, columns in the order of first appearance."""
    names = list(dict.fromkeys(k for r in rows for k in r))
    return pa.table({n: pa.array([r.get(n) for r in rows]) for n in names})


#: File suffix of a part of a study's table: an Arrow IPC file. Parts are the engine's own
#: (hidden, merged into ``metrics.parquet`` at the end of every sweep); IPC reads a part of
#: ~150 columns and a dozen rows in 0.3 ms against 6-7 ms for Parquet, which made merging
#: the ~80 parts of a 1,008-run grid cost 0.35 s. Parts written as Parquet (earlier
#: versions) are still read.
PART_SUFFIX = ".arrow"


def write_part(study_dir: str | Path, rows: Sequence[Mapping[str, Any]]) -> Path | None:
    """Write rows of complete runs as a new part of the study's table (atomically)."""
    if not rows:
        return None
    name = f"{HOST}-{os.getpid()}-{time.time_ns()}-{secrets.token_hex(2)}{PART_SUFFIX}"
    path = Path(study_dir) / PARTS_DIR / name
    table = rows_table(rows)
    with atomic_file(path) as tmp, pa.OSFile(str(tmp), "wb") as sink, pa.ipc.new_file(sink, table.schema) as writer:
        writer.write_table(table)
    return path


def read_table_file(path: str | Path, columns: Sequence[str] | None = None) -> pa.Table:
    """A table file of a study (``metrics.parquet``, or a part: Arrow IPC or Parquet).

    Columns asked for that the file does not have are left out.
    """
    if Path(path).suffix != PART_SUFFIX:
        return read_parquet(path, columns)
    with pa.OSFile(str(path), "rb") as source:
        table = pa.ipc.open_file(source).read_all()
    if columns is not None:
        table = table.select([c for c in columns if c in table.column_names])
    return table


def _concat(tables: Sequence[pa.Table]) -> pa.Table:
    """Concatenate tables whose columns may differ (missing ones become nulls)."""
    tables = [t.replace_schema_metadata(None) for t in tables if t.num_rows]
    if not tables:
        return pa.table({})
    return pa.concat_tables(tables, promote_options="permissive")


def _latest(table: pa.Table) -> pa.Table:
    """Keep the latest row of each run (by ``finished``): a re-run replaces its old row.

    Runs are the same when their ``run_id`` is, or when they wrote the same folder.
    """
    if table.num_rows == 0 or "finished" not in table.column_names:
        return table
    finished = np.array([np.nan if v is None else v for v in table.column("finished").to_pylist()], dtype=float)
    order = np.argsort(finished, kind="stable")
    ids = table.column("run_id").to_pylist()
    dirs = table.column("run_dir").to_pylist() if "run_dir" in table.column_names else [""] * len(ids)
    seen_id: set[str] = set()
    seen_dir: set[str] = set()
    keep = []
    for i in order[::-1]:
        if ids[i] in seen_id or (dirs[i] and dirs[i] in seen_dir):
            continue
        seen_id.add(ids[i])
        if dirs[i]:
            seen_dir.add(dirs[i])
        keep.append(i)
    if len(keep) == table.num_rows:  # no run twice (the usual case): ``take`` on ~100 chunked columns costs 0.2 s
        return table
    return table.take(sorted(keep))


def part_files(study_dir: str | Path) -> list[Path]:
    """The parts of a study's table that are not merged yet (in name order)."""
    folder = Path(study_dir) / PARTS_DIR
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.suffix in (PART_SUFFIX, ".parquet") and not p.name.startswith("."))


def read_study(study_dir: str | Path) -> tuple[pa.Table, list[str]]:
    """The metrics table of one study folder, its unmerged parts included.

    Returns
    -------
    table : pyarrow.Table
        One row per run (the latest, when a run was re-run); no rows if there are none.
    problems : list of str
        One line per file that was skipped (unreadable, or not a dualarm table).
    """
    study_dir = Path(study_dir)
    tables, problems = [], []
    for path in [study_dir / METRICS, *part_files(study_dir)]:
        if not path.is_file():
            continue
        try:
            t = read_table_file(path)
        except Exception as exc:  # truncated or foreign
            problems.append(f"skipped {path}: unreadable ({str(exc).splitlines()[0]})")
            continue
        if "run_id" not in t.column_names:
            problems.append(f"skipped {path}: not a dualarm metrics table (no run_id column)")
            continue
        tables.append(t)
    table = _latest(_concat(tables))
    known = set(table.column("run_dir").to_pylist()) if "run_dir" in table.column_names else set()
    for sub in sorted(study_dir.iterdir()) if study_dir.is_dir() else []:
        if sub.is_dir() and not sub.name.startswith(".") and sub.name not in known and (sub / TIMESERIES).exists():
            problems.append(
                f"interrupted run {sub}: a time series but no row in the table (rerunning the sweep completes it)"
            )
    return table, problems


@contextlib.contextmanager
def study_lock(study_dir: str | Path) -> Iterator[None]:
    """Hold the study's lock (a POSIX record lock on ``<study>/.lock``, also honoured over NFS)."""
    path = Path(study_dir) / LOCK
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+b") as fh:
        fcntl.lockf(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.lockf(fh, fcntl.LOCK_UN)


def consolidate(study_dir: str | Path) -> int:
    """Merge the study's parts into ``metrics.parquet`` (atomically, under the study's lock).

    Returns the number of part files merged. Unreadable parts are left in place (and
    reported by :func:`read_study`); nothing is merged when the table itself is unreadable.
    """
    study_dir = Path(study_dir)
    if not part_files(study_dir):
        return 0
    with study_lock(study_dir):
        parts = part_files(study_dir)
        tables, used = [], []
        main = study_dir / METRICS
        if main.is_file():
            try:
                tables.append(read_parquet(main))
            except Exception:
                return 0  # never replace a table we cannot read; read_study reports it
        for path in parts:
            try:
                tables.append(read_table_file(path))
                used.append(path)
            except Exception:
                continue
        if not used:
            return 0
        write_table_atomic(_latest(_concat(tables)), main)
        for path in used:
            path.unlink(missing_ok=True)
    return len(used)


def study_dirs(root: str | Path) -> list[Path]:
    """Study folders at or below ``root``: folders holding a ``metrics.parquet`` or ``.parts/``."""
    root = Path(root)
    found = {p.parent for p in root.rglob(METRICS)} | {p.parent for p in root.rglob(PARTS_DIR) if p.is_dir()}
    return sorted(d for d in found if not any(part.startswith(".") for part in d.relative_to(root).parts))


def read_metrics(root: str | Path) -> tuple[Any, list[str]]:
    """Every run of every study folder at or below ``root``, as a :class:`pandas.DataFrame`.

    Returns
    -------
    metrics : pandas.DataFrame
        One row per run, with ``study_dir`` (the study folder relative to ``root``) and
        ``run_dir`` (the run folder relative to its study folder).
    problems : list of str
        What was skipped.
    """
    import pandas as pd

    root = Path(root)
    if not root.is_dir():
        raise ResultsError(f"{root}: no such folder")
    frames, problems = [], []
    for d in study_dirs(root):
        table, probs = read_study(d)
        problems += probs
        if table.num_rows:
            df = table.to_pandas()
            df["study_dir"] = d.relative_to(root).as_posix() if d != root else "."
            frames.append(df)
    return (pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()), problems


def merge_results(dirs: Iterable[str | Path]) -> Any:
    """Merge the runs of several results folders, each run counted once.

    Runs are identified by ``config_hash`` (the hash of the resolved configuration, seed
    included): the same run found in several folders (e.g. copied from another machine)
    is kept once, from the first folder that has it.

    Returns
    -------
    pandas.DataFrame
        One row per distinct run, with a ``source`` column (the folder it came from);
        ``df.attrs["duplicates"]`` counts the rows dropped, ``df.attrs["problems"]``
        lists what was skipped.
    """
    import pandas as pd

    frames, problems = [], []
    for d in dirs:
        df, probs = read_metrics(d)
        problems += probs
        if not df.empty:
            df["source"] = str(d)
            frames.append(df)
    if not frames:
        out = pd.DataFrame()
        out.attrs.update(duplicates=0, problems=problems)
        return out
    df = pd.concat(frames, ignore_index=True)
    before = len(df)
    df = df.drop_duplicates(subset="config_hash", keep="first").reset_index(drop=True)
    df.attrs.update(duplicates=before - len(df), problems=problems)
    return df
