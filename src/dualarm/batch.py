"""Batched studies: many runs per process, one partitioned Parquet dataset per study.

A Monte Carlo study is thousands of short runs. Run as separate Hydra jobs, each one
pays for a process start, the imports and the Hydra composition, and writes its own
small files. This module runs a *block* of runs (seeds x controllers x scenarios) in
one process with the compiled core (:func:`dualarm.simulate`) and writes one Parquet
file per block, into one hive-partitioned dataset per study::

    <out_dir>/metrics/controller=smc/disturbance=none/noise=encoder/<unit>.parquet
    <out_dir>/traces/controller=smc/disturbance=none/noise=encoder/<unit>.parquet  (traces=True only)
    <out_dir>/_running/<unit>.<host>.<pid>                                          (while a block runs)

``pyarrow.dataset.dataset(out_dir / "metrics", partitioning="hive")`` reads the layout
(it is the layout ``pyarrow.parquet.write_to_dataset`` makes); :func:`read_batched`
does the same but skips, and reports, unreadable files.

Common random numbers: :func:`dualarm.simulate` draws the sensor noise from
``numpy.random.default_rng(config.sim.seed)``, so the SMC and the PD run of one seed
see the same noise sequence, whichever process or machine runs them.

Completion is atomic. A *unit* is one (controller, scenario) pair over a block's
seeds; it is written to a hidden temporary name (``.<name>.*.tmp``, ignored by
pyarrow datasets and by :func:`read_batched`) and renamed into place when all its runs
are done. A unit is complete iff its file exists, is readable, and carries the hash
of the configurations it should hold (``dualarm.block_hash``). A worker killed
mid-block leaves at most a hidden temporary file, never a file that looks complete,
and rerunning a study simulates only the missing units.

Each row of the metrics dataset is one run: its choices (the partition columns are
restored from the path), ``scenario``, ``seed``, ``run_id``, ``config_hash``, every
metric of :mod:`dualarm.metrics`, ``wall_time`` [s], ``block_id`` and ``config`` (the
run's resolved configuration as JSON). The time-series dataset has the column scheme
of :mod:`dualarm.simulation` plus ``run_id``, ``seed`` and ``scenario``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import socket
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote, unquote

import pandas as pd
import pyarrow.parquet as pq

from dualarm.config import Config, ConfigError
from dualarm.io import META_CONFIG, META_PREFIX, ResultsError, config_hash, read_metrics, write_table_atomic
from dualarm.model.arm import KinematicsError
from dualarm.simulation import simulate

METRICS_DIR = "metrics"
TRACES_DIR = "traces"
RUNNING_DIR = "_running"
PARTITION_COLS: tuple[str, ...] = ("controller", "disturbance", "noise")
META_BLOCK_HASH = b"dualarm.block_hash"
META_BLOCK_ID = b"dualarm.block_id"
META_STUDY = b"dualarm.study"

Overrides = Mapping[str, Any]


# ----------------------------------------------------------------------------- study


@dataclass(frozen=True)
class Study:
    """A named study: one configuration per (controller, scenario), run over common seeds.

    Attributes
    ----------
    name : str
        Study name (``dualarm.study`` in every file).
    templates : dict of (str, str) to Config
        ``(controller, scenario) -> Config``; each run is its template with
        ``sim.seed`` replaced. The controller label is the template's
        ``controller.name`` (the ``controller`` column).
    seeds : tuple of int
        The seeds every (controller, scenario) runs: common random numbers.
    traces : bool
        Also write every run's time series (large: about 5 MB per 5 s run).
    block_size : int
        Seeds per block (one block = one Parquet file).
    description : str
        What the study is for.
    """

    name: str
    templates: Mapping[tuple[str, str], Config]
    seeds: tuple[int, ...] = tuple(range(100))
    traces: bool = False
    block_size: int = 25
    description: str = ""

    def __post_init__(self) -> None:
        if not self.templates:
            raise ConfigError("study", "at least one (controller, scenario) is needed")
        if not self.seeds:
            raise ConfigError("study.seeds", "at least one seed is needed")
        if self.block_size < 1:
            raise ConfigError("study.block_size", f"must be >= 1, got {self.block_size}")
        for (c, s), cfg in self.templates.items():
            for label in (c, s):
                if not label or any(ch in label for ch in "/\\.= "):
                    raise ConfigError("study", f"label {label!r} must be non-empty, without '/', '.', '=' or spaces")
            if cfg.controller.name != c:
                raise ConfigError("study", f"template ({c}, {s}) has controller.name {cfg.controller.name!r}")

    @property
    def controllers(self) -> list[str]:
        """Controller labels, in order of first appearance."""
        return list(dict.fromkeys(c for c, _ in self.templates))

    @property
    def scenarios(self) -> list[str]:
        """Scenario labels, in order of first appearance."""
        return list(dict.fromkeys(s for _, s in self.templates))

    def seed_list(self, n_seeds: int | None = None) -> list[int]:
        """The study's seeds, or ``n_seeds`` consecutive seeds from its first one."""
        if n_seeds is None:
            return list(self.seeds)
        if n_seeds < 1:
            raise ConfigError("n_seeds", f"must be >= 1, got {n_seeds}")
        return list(range(self.seeds[0], self.seeds[0] + int(n_seeds)))

    def config(self, controller: str, scenario: str, seed: int) -> Config:
        """The resolved configuration of one run."""
        try:
            cfg = self.templates[(controller, scenario)]
        except KeyError:
            raise ConfigError("study", f"no run ({controller}, {scenario}) in study {self.name!r}") from None
        return cfg.replace(sim=dict(seed=int(seed)))

    @classmethod
    def from_overrides(
        cls,
        name: str,
        base: Config,
        controllers: Mapping[str, Overrides],
        scenarios: Mapping[str, Overrides],
        seeds: Sequence[int] = tuple(range(100)),
        **kwargs: Any,
    ) -> Study:
        """Build a study in Python: every controller under every scenario.

        Parameters
        ----------
        name : str
        base : Config
            What every run shares.
        controllers, scenarios : mapping of str to overrides
            Label -> ``{group: {field: value}}`` applied to ``base`` (controller first).
        seeds : sequence of int
        **kwargs
            ``traces``, ``block_size``, ``description``.
        """
        templates = {
            (c, s): make_config(base, c_over, s_over, 0, c)
            for s, s_over in scenarios.items()
            for c, c_over in controllers.items()
        }
        return cls(name=name, templates=templates, seeds=tuple(int(x) for x in seeds), **kwargs)


def _apply(cfg: Config, overrides: Overrides, where: str) -> Config:
    groups = {f.name for f in dataclasses.fields(Config)}
    changes: dict[str, Any] = {}
    for group, value in overrides.items():
        if group not in groups:
            raise ConfigError(f"{where}.{group}", f"unknown group; known: {', '.join(sorted(groups))}")
        if dataclasses.is_dataclass(value):
            changes[group] = value
            continue
        schema = type(getattr(cfg, group))
        known = {f.name for f in dataclasses.fields(schema)}
        unknown = set(value) - known
        if unknown:
            bad = sorted(unknown)[0]
            raise ConfigError(f"{where}.{group}.{bad}", f"unknown key; known: {', '.join(sorted(known))}")
        changes[group] = dict(value)
    return cfg.replace(**changes)


def make_config(base: Config, controller: Overrides, scenario: Overrides, seed: int, label: str) -> Config:
    """``base`` with a controller's and a scenario's overrides and a seed.

    Parameters
    ----------
    base : Config
    controller, scenario : mapping
        ``{group: {field: value}}`` (or ``{group: <dataclass>}``).
    seed : int
        ``sim.seed``: the seed of the sensor noise.
    label : str
        The controller's label, stored as ``controller.name``.
    """
    cfg = _apply(base, controller, "controller")
    cfg = _apply(cfg, scenario, "scenario")
    return cfg.replace(controller=dict(name=label), sim=dict(seed=int(seed)))


def _compose(conf_dir: Path, overrides: list[str]) -> Config:
    """The Config the ``dualarm`` Hydra command would run for these overrides."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from dualarm import schema

    schema.register()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(conf_dir), version_base="1.3"):
            return schema.to_app_config(compose("config", overrides=overrides)).config
    finally:
        GlobalHydra.instance().clear()


def load_study(path: str | Path, conf_dir: str | Path | None = None, overrides: Sequence[str] = ()) -> Study:
    """Read a study file of ``experiments/`` (the format ``dualarm-study`` runs).

    The file has ``description``, ``sweeps: {scenario: "hydra overrides"}`` and an
    optional ``batch: {block_size, traces}``. Each sweep line is what the Hydra path
    runs as one multirun; here it may sweep only ``controller`` (the controllers to
    compare) and ``sim.seed`` (the seeds, the same in every line: common random
    numbers). Every other override is fixed per scenario. Each (controller, scenario)
    is composed once with the project's ``conf/`` and schema, so a batched run has the
    configuration (and the ``config_hash``) of the same run made by ``dualarm``.

    Parameters
    ----------
    path : path
        The YAML file, e.g. ``experiments/monte_carlo.yaml``, or a study name
        (``monte_carlo``) of the ``experiments/`` folder the ``dualarm-study`` command uses.
    conf_dir : path, optional
        The Hydra config folder (default: the one the ``dualarm`` command uses).
    overrides : sequence of str
        Hydra overrides appended to every sweep line (the command line's, e.g.
        ``sim.duration=1``); they may not sweep.

    Raises
    ------
    ConfigError
        Naming the sweep and the override that the batched path cannot run.
    """
    import shlex

    import yaml
    from hydra.core.override_parser.overrides_parser import OverridesParser

    path = Path(path)
    if not path.is_file() and path.suffix not in (".yaml", ".yml"):
        from dualarm.cli import EXPERIMENTS_DIR

        path = EXPERIMENTS_DIR / f"{path}.yaml"
    if not path.is_file():
        raise ConfigError("study", f"no such study file: {path}")
    data = yaml.safe_load(path.read_text()) or {}
    sweeps = data.get("sweeps")
    if not isinstance(sweeps, Mapping) or not sweeps:
        raise ConfigError(f"{path.name}: sweeps", "expected a mapping 'sweeps: {scenario: overrides}'")
    opts = dict(data.get("batch") or {})
    unknown = set(opts) - {"block_size", "traces"}
    if unknown:
        raise ConfigError(f"{path.name}: batch.{sorted(unknown)[0]}", "unknown key; known: block_size, traces")
    if conf_dir is None:
        from dualarm.cli import CONF_DIR as conf_dir
    parser = OverridesParser.create()
    templates: dict[tuple[str, str], Config] = {}
    seeds: list[int] | None = None
    for scenario, line in sweeps.items():
        where = f"{path.name}: sweeps.{scenario}"
        try:
            tokens = shlex.split(line) if isinstance(line, str) else [str(x) for x in line]
            parsed = parser.parse_overrides([*tokens, *map(str, overrides)])
        except Exception as exc:  # hydra's OverrideParseException
            raise ConfigError(where, str(exc).splitlines()[0]) from None
        controllers, these_seeds, fixed = ["smc"], None, []
        for o in parsed:
            key = o.key_or_group
            values = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.get_value_element_as_str()]
            if key == "controller":
                controllers = values
            elif key == "sim.seed":
                these_seeds = [int(v) for v in (o.sweep_iterator() if o.is_sweep_override() else values)]
            elif o.is_sweep_override():
                raise ConfigError(
                    where,
                    f"{o.input_line}: the batched path sweeps only controller and sim.seed; make one sweep per value",
                )
            else:
                fixed.append(o.input_line)
        if these_seeds is None:
            raise ConfigError(where, "no sim.seed sweep (e.g. sim.seed=range(0,100))")
        if seeds is not None and these_seeds != seeds:
            raise ConfigError(where, "every sweep must use the same seeds (common random numbers)")
        seeds = these_seeds
        for c in controllers:
            templates[(c, str(scenario))] = _compose(Path(conf_dir), [*fixed, f"controller={c}"])
    return Study(
        name=path.stem,
        templates=templates,
        seeds=tuple(seeds or ()),
        description=str(data.get("description", "")).strip(),
        **opts,
    )


# ----------------------------------------------------------------------------- blocks


def unit_id(controller: str, scenario: str, seeds: Sequence[int]) -> str:
    """File stem of one (controller, scenario) over some seeds, e.g. ``noise.smc.s000000-000024``."""
    seeds = list(seeds)
    stem = f"{scenario}.{controller}.s{seeds[0]:06d}-{seeds[-1]:06d}"
    if seeds != list(range(seeds[0], seeds[0] + len(seeds))):
        stem += "." + hashlib.sha256(json.dumps(seeds).encode()).hexdigest()[:8]
    return stem


def _partition_path(cfg: Config, partition_cols: Sequence[str]) -> Path:
    choices = cfg.choices
    return Path(*[f"{col}={quote(str(choices[col]), safe='')}" for col in partition_cols])


def _block_hash(configs: Iterable[Config]) -> str:
    text = ",".join(config_hash(c) for c in configs)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def unit_path(out_dir: str | Path, cfg: Config, uid: str, partition_cols: Sequence[str] = PARTITION_COLS) -> Path:
    """Where the metrics file of unit ``uid`` (whose runs have choices like ``cfg``) lives."""
    return Path(out_dir) / METRICS_DIR / _partition_path(cfg, partition_cols) / f"{uid}.parquet"


def _file_meta(path: Path) -> dict[bytes, bytes] | None:
    try:
        return pq.read_schema(path).metadata or {}
    except Exception:  # missing, truncated or foreign: not complete
        return None


def unit_complete(path: str | Path, configs: Sequence[Config]) -> bool:
    """True iff ``path`` is a readable unit file holding exactly these configurations."""
    path = Path(path)
    if not path.exists():
        return False
    meta = _file_meta(path)
    if meta is None or meta.get(META_BLOCK_HASH) != _block_hash(configs).encode():
        return False
    try:
        return pq.ParquetFile(path).metadata.num_rows == len(configs)
    except Exception:
        return False


def _claim(out_dir: Path, uid: str) -> Path:
    claim = out_dir / RUNNING_DIR / f"{uid}.{socket.gethostname()}.{os.getpid()}"
    claim.parent.mkdir(parents=True, exist_ok=True)
    claim.write_text(f"{time.time():.3f}\n")
    return claim


def run_id_of(cfg: Config, scenario: str) -> str:
    """Readable, deterministic run id: ``<scenario>-<controller>-seed<seed>-<hash8>``."""
    return f"{scenario}-{cfg.controller.name}-seed{cfg.sim.seed}-{config_hash(cfg)[:8]}"


def _metrics_row(res: Any, scenario: str, block: str) -> dict[str, Any]:
    cfg = res.config
    row: dict[str, Any] = dict(cfg.choices)
    row["scenario"] = scenario
    row["seed"] = int(cfg.sim.seed)
    row["run_id"] = run_id_of(cfg, scenario)
    row["config_hash"] = config_hash(cfg)
    row.update(res.metrics)
    row["wall_time"] = float(res.wall_time)
    row["block_id"] = block
    row["config"] = json.dumps(cfg.to_dict(), sort_keys=True)
    return row


def run_block(
    base_config: Config,
    seeds: Sequence[int],
    controllers: Mapping[str, Overrides],
    scenarios: Mapping[str, Overrides],
    out_dir: str | Path,
    traces: bool = False,
    *,
    study: str = "study",
    partition_cols: Sequence[str] = PARTITION_COLS,
    pause: float = 0.0,
) -> pd.DataFrame:
    """Simulate seeds x controllers x scenarios in this process and write them.

    Each (controller, scenario) pair is one unit, written as one Parquet file when its
    last seed is done (atomically: temporary name, then rename). Units whose file is
    already complete are read back, not simulated again.

    Parameters
    ----------
    base_config : Config
        What every run shares.
    seeds : sequence of int
        The seeds (``sim.seed``); the same seeds for every controller and scenario, so
        that the comparison uses common random numbers.
    controllers, scenarios : mapping of str to overrides
        Label -> ``{group: {field: value}}`` (see :class:`Study`).
    out_dir : path
        The study's results folder (the dataset roots ``metrics/`` and ``traces/`` go
        under it). Must be storage every worker shares.
    traces : bool
        Also write each run's time series.
    study : str
        Study name stored in the files' metadata.
    partition_cols : sequence of str
        Choices (keys of :attr:`Config.choices`) to partition the dataset by.
    pause : float
        Seconds to sleep after each run (only to let tests interrupt a block).

    Returns
    -------
    pandas.DataFrame
        One row per run, ``len(seeds) * len(controllers) * len(scenarios)`` rows, in
        the layout of :func:`read_batched`.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ConfigError("seeds", "at least one seed is needed")
    frames = []
    for c_label, c_over in controllers.items():
        for s_label, s_over in scenarios.items():
            template = make_config(base_config, c_over, s_over, seeds[0], c_label)
            frames.append(run_unit(template, s_label, seeds, out_dir, traces, study, partition_cols, pause))
    return pd.concat(frames, ignore_index=True)


def run_unit(
    template: Config,
    scenario: str,
    seeds: Sequence[int],
    out_dir: str | Path,
    traces: bool = False,
    study: str = "study",
    partition_cols: Sequence[str] = PARTITION_COLS,
    pause: float = 0.0,
) -> pd.DataFrame:
    """One unit: ``template`` over ``seeds``, written as one Parquet file (see :func:`run_block`).

    Returns the unit's rows; read back from its file if it was already complete.
    """
    from dualarm import __version__

    out_dir = Path(out_dir)
    seeds = [int(s) for s in seeds]
    configs = [template.replace(sim=dict(seed=seed)) for seed in seeds]
    uid = unit_id(template.controller.name, scenario, seeds)
    path = unit_path(out_dir, template, uid, partition_cols)
    if unit_complete(path, configs):
        return _read_unit(path, out_dir / METRICS_DIR)
    claim = _claim(out_dir, uid)
    try:
        rows, series = [], []
        for cfg in configs:
            res = simulate(cfg)
            rows.append(_metrics_row(res, scenario, uid))
            if traces:
                ts = res.to_pandas()
                ts.insert(0, "scenario", scenario)
                ts.insert(0, "seed", cfg.sim.seed)
                ts.insert(0, "run_id", rows[-1]["run_id"])
                series.append(ts)
            if pause > 0:
                time.sleep(pause)
        df = pd.DataFrame(rows)
        meta = {
            META_CONFIG: json.dumps(configs[0].to_dict(), sort_keys=True).encode(),
            (META_PREFIX + "version").encode(): __version__.encode(),
            (META_PREFIX + "seeds").encode(): json.dumps(seeds).encode(),
            META_STUDY: study.encode(),
            META_BLOCK_ID: uid.encode(),
            META_BLOCK_HASH: _block_hash(configs).encode(),
        }
        if traces:  # before the metrics file: the metrics file marks the unit complete
            tpath = out_dir / TRACES_DIR / path.relative_to(out_dir / METRICS_DIR)
            write_table_atomic(pd.concat(series, ignore_index=True), tpath, meta)
        write_table_atomic(df.drop(columns=list(partition_cols)), path, meta)
    finally:  # a Python error frees the claim; a killed worker leaves it (see _dead_claims)
        claim.unlink(missing_ok=True)
    return df


# ----------------------------------------------------------------------------- reading


def _partition_values(path: Path, root: Path) -> dict[str, str]:
    values = {}
    for part in path.parent.relative_to(root).parts:
        if "=" in part:
            key, value = part.split("=", 1)
            values[key] = unquote(value)
    return values


def _visible(path: Path, root: Path) -> bool:
    return not any(p.startswith((".", "_")) for p in path.relative_to(root).parts)


def _read_unit(path: Path, root: Path) -> pd.DataFrame:
    df = pq.read_table(path, partitioning=None).to_pandas()
    for key, value in _partition_values(path, root).items():
        if key not in df.columns:
            df[key] = value
    return df


def read_batched(out_dir: str | Path) -> tuple[pd.DataFrame, list[str]]:
    """Every complete unit's rows of a batched study folder.

    Parameters
    ----------
    out_dir : path
        A folder that :func:`run_block` or :func:`run_study_batched` wrote into.

    Returns
    -------
    metrics : pandas.DataFrame
        One row per run (empty if there are none), partition columns restored.
    problems : list of str
        One line per file that was skipped (unreadable, or not a dualarm unit), and
        per block that is running or was interrupted.
    """
    root = Path(out_dir) / METRICS_DIR
    frames, problems = [], []
    if root.is_dir():
        for path in sorted(root.rglob("*.parquet")):
            if not _visible(path, root):
                continue
            meta = _file_meta(path)
            if meta is None or META_BLOCK_HASH not in meta:
                problems.append(f"skipped {path}: not a readable dualarm batch file")
                continue
            try:
                frames.append(_read_unit(path, root))
            except Exception as exc:
                problems.append(f"skipped {path}: unreadable ({exc})")
        for path in sorted(root.rglob(".*.tmp")):
            problems.append(f"ignored {path}: temporary file of an interrupted or running write")
    running = Path(out_dir) / RUNNING_DIR
    if running.is_dir():
        for claim in sorted(running.iterdir()):
            problems.append(f"claim {claim.name}: a block is running, or its worker died (<unit>.<host>.<pid>)")
    return (pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()), problems


def merge_results(dirs: Iterable[str | Path]) -> pd.DataFrame:
    """Merge the runs of several results folders, each run counted once.

    Reads batched datasets (:func:`read_batched`) and per-run folders
    (:func:`dualarm.io.read_metrics`) under each folder. Runs are identified by
    ``config_hash`` (the hash of the resolved configuration, seed included): the same
    run found in several folders (e.g. a block copied from another machine) is kept
    once, from the first folder that has it.

    Parameters
    ----------
    dirs : iterable of path
        Results folders, e.g. one per machine.

    Returns
    -------
    pandas.DataFrame
        One row per distinct run, with a ``source`` column (the folder it came from).
        ``df.attrs["duplicates"]`` is the number of rows dropped as duplicates and
        ``df.attrs["problems"]`` the lines of what was skipped.
    """
    frames, problems = [], []
    for d in dirs:
        d = Path(d)
        if not d.is_dir():
            raise ResultsError(f"{d}: no such results folder")
        batched, probs = read_batched(d)
        problems += probs
        if not batched.empty:
            batched["source"] = str(d)
            frames.append(batched)
        single, probs = read_metrics(d)
        problems += probs
        if not single.empty:
            single["source"] = str(d)
            frames.append(single)
    if not frames:
        df = pd.DataFrame()
        df.attrs.update(duplicates=0, problems=problems)
        return df
    df = pd.concat(frames, ignore_index=True)
    before = len(df)
    df = df.drop_duplicates(subset="config_hash", keep="first").reset_index(drop=True)
    df.attrs.update(duplicates=before - len(df), problems=problems)
    return df


# ----------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class Block:
    """One unit of work: a (controller, scenario) over consecutive seeds."""

    controller: str
    scenario: str
    seeds: tuple[int, ...]

    @property
    def block_id(self) -> str:
        return unit_id(self.controller, self.scenario, self.seeds)


@dataclass
class StudyRun:
    """What :func:`run_study_batched` did.

    Attributes
    ----------
    metrics : pandas.DataFrame
        Every complete run of the study in ``out_dir`` (this call's and earlier ones).
    done : list of str
        Blocks simulated by this call.
    skipped : list of str
        Blocks already complete before this call (not simulated again).
    failed : dict of str to str
        Block -> why it did not complete; rerun the study to complete them.
    n_runs : int
        Runs simulated by this call.
    wall_time : float
        Seconds for this call.
    """

    metrics: pd.DataFrame
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    n_runs: int = 0
    wall_time: float = 0.0

    @property
    def runs_per_second(self) -> float:
        return self.n_runs / self.wall_time if self.wall_time > 0 else math.nan


def plan_blocks(study: Study, n_seeds: int | None = None, block_size: int | None = None) -> list[Block]:
    """The study's blocks: every (controller, scenario) over chunks of ``block_size`` seeds."""
    seeds = study.seed_list(n_seeds)
    size = study.block_size if block_size is None else int(block_size)
    chunks = [tuple(seeds[i : i + size]) for i in range(0, len(seeds), size)]
    # Seed chunk outermost, so the first results cover every (controller, scenario).
    return [Block(c, s, chunk) for chunk in chunks for (c, s) in study.templates]


def _block_task(study: Study, block: Block, out_dir: str, traces: bool, pause: float) -> int:
    """Worker side: one block (runs in a spawned process)."""
    template = study.config(block.controller, block.scenario, block.seeds[0])
    run_unit(template, block.scenario, block.seeds, out_dir, traces, study.name, pause=pause)
    return len(block.seeds)


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _dead_claims(out_dir: Path, block_id: str) -> list[Path]:
    """Claims of this host's processes on ``block_id`` whose process is gone."""
    running = out_dir / RUNNING_DIR
    host = socket.gethostname()
    dead = []
    for claim in running.glob(f"{block_id}.*"):
        rest = claim.name[len(block_id) + 1 :]
        claim_host, _, pid = rest.rpartition(".")
        if claim_host != host or not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            dead.append(claim)
        except PermissionError:
            pass
    return dead


def run_study_batched(
    study: Study,
    n_seeds: int | None = None,
    n_workers: int | None = None,
    out_dir: str | Path = "results/monte_carlo",
    *,
    block_size: int | None = None,
    traces: bool | None = None,
    retries: int = 1,
    pause: float = 0.0,
    progress: Callable[[str], None] | None = _stderr,
) -> StudyRun:
    """Run a study in blocks spread over worker processes; complete only what is missing.

    Parameters
    ----------
    study : Study
    n_seeds : int, optional
        Number of consecutive seeds from the first (default: ``study.seeds``).
    n_workers : int, optional
        Worker processes (default: every core, ``os.cpu_count()``).
    out_dir : path
        Results folder. Several machines may share it (each writes only its own block
        files); a block already complete there is skipped.
    block_size : int, optional
        Seeds per block (default ``study.block_size``).
    traces : bool, optional
        Write time series too (default ``study.traces``).
    retries : int
        How many times blocks whose worker process died are run again in a fresh pool.
        Blocks that raised an error are not retried.
    pause : float
        Seconds each worker sleeps after each run (for tests only).
    progress : callable, optional
        Receives one progress line per finished block; ``None`` for silence.

    Returns
    -------
    StudyRun
        The metrics of every complete run, and which blocks were done, skipped or failed.

    Raises
    ------
    KinematicsError
        If a (controller, scenario) has a path out of reach (checked before any worker starts).
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    traces = study.traces if traces is None else bool(traces)
    n_workers = n_workers or os.cpu_count() or 1
    from dualarm.runner import check_reachable

    for (c, s), cfg in study.templates.items():  # a path out of reach fails here, before any worker starts
        try:
            check_reachable(cfg)
        except KinematicsError as exc:
            raise KinematicsError(f"study {study.name}, ({c}, {s}): {exc}") from None
    blocks = plan_blocks(study, n_seeds, block_size)
    say = progress or (lambda line: None)
    result = StudyRun(metrics=pd.DataFrame())
    todo = []
    for b in blocks:
        configs = [study.config(b.controller, b.scenario, s) for s in b.seeds]
        if unit_complete(unit_path(out_dir, configs[0], b.block_id), configs):
            result.skipped.append(b.block_id)
        else:
            todo.append(b)
    total_runs = sum(len(b.seeds) for b in todo)
    say(
        f"[{study.name}] {len(blocks)} blocks ({len(result.skipped)} already complete), "
        f"{total_runs} runs to do on {n_workers} workers -> {out_dir}"
    )
    ctx = multiprocessing.get_context("spawn")
    attempt = 0
    while todo:
        crashed: list[Block] = []
        finished = 0
        with ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx) as pool:
            futures = {pool.submit(_block_task, study, b, str(out_dir), traces, pause): b for b in todo}
            for fut in as_completed(futures):
                b = futures[fut]
                try:
                    n = fut.result()
                except BrokenProcessPool:
                    crashed.append(b)
                    continue
                except Exception as exc:  # a block's own error: reported, not retried
                    result.failed[b.block_id] = f"{type(exc).__name__}: {exc}"
                    say(f"[{study.name}] block {b.block_id} FAILED: {result.failed[b.block_id]}")
                    continue
                result.done.append(b.block_id)
                result.n_runs += n
                dt = time.perf_counter() - t0
                rate = result.n_runs / dt
                eta = (total_runs - result.n_runs) / rate if rate > 0 else math.nan
                finished += 1
                say(
                    f"[{study.name}] block {finished}/{len(todo)} {b.block_id}: {result.n_runs}/{total_runs} runs,"
                    f" {rate:.1f} runs/s, eta {eta:.0f} s"
                )
        for b in crashed:
            dead = _dead_claims(out_dir, b.block_id)
            if dead:
                pid = dead[0].name.rpartition(".")[2]
                why = (
                    f"worker process {pid} died mid-block (killed or crashed, or stopped by the pool when "
                    "another worker died); nothing of it was recorded"
                )
                for claim in dead:
                    claim.unlink(missing_ok=True)
            else:
                why = "not finished: the worker pool broke when a worker process died"
            result.failed[b.block_id] = why
        if crashed:
            say(f"[{study.name}] {len(crashed)} blocks lost to a dead worker process (attempt {attempt + 1})")
        if not crashed or attempt >= retries:
            break
        attempt += 1
        todo = crashed
        for b in crashed:
            result.failed.pop(b.block_id, None)
        say(f"[{study.name}] retrying {len(todo)} blocks in a fresh pool")
    result.metrics, _ = read_batched(out_dir)
    result.wall_time = time.perf_counter() - t0
    say(
        f"[{study.name}] done: {result.n_runs} runs in {result.wall_time:.1f} s "
        f"({result.runs_per_second:.1f} runs/s); {len(result.done)} blocks done, {len(result.skipped)} skipped, "
        f"{len(result.failed)} failed" + ("; rerun to complete the failed blocks" if result.failed else "")
    )
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dualarm.batch STUDY.yaml [--n-seeds N] [--workers W] [--out DIR]``."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m dualarm.batch", description="Run a study in batched blocks.")
    p.add_argument("study", help="study name (experiments/NAME.yaml) or file, e.g. monte_carlo")
    p.add_argument("--n-seeds", type=int, default=None, help="number of seeds (default: the study's)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    p.add_argument("--out", default=None, help="results folder (default: results/<study name>)")
    p.add_argument("--block-size", type=int, default=None, help="seeds per block (default: the study's)")
    p.add_argument("--traces", action="store_true", help="also write every run's time series")
    p.add_argument("--retries", type=int, default=1, help="reruns of blocks whose worker died (default 1)")
    args = p.parse_args(argv)
    try:
        study = load_study(args.study)
        out = args.out or f"results/{study.name}"
        res = run_study_batched(
            study,
            n_seeds=args.n_seeds,
            n_workers=args.workers,
            out_dir=out,
            block_size=args.block_size,
            traces=True if args.traces else None,
            retries=args.retries,
        )
    except (ConfigError, KinematicsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for block, why in res.failed.items():
        print(f"failed: {block}: {why}", file=sys.stderr)
    return 1 if res.failed else 0


if __name__ == "__main__":
    sys.exit(main())
