"""Command-line entry points: ``dualarm`` (the Hydra app), ``dualarm-study`` and ``dualarm-report``.

This is the only module that calls ``@hydra.main``; the work is done by the plain
functions of :mod:`dualarm.runner`.

``dualarm`` checks its input before Hydra starts: every job of a run or a sweep is
composed and validated (types, keys, ranges, a reachable path), so a bad input exits
with status 2 and one line naming the key and the problem, with no traceback and
nothing written. A sweep then ends with a summary of its jobs (see
:class:`dualarm.runner.Ledger`).

The config folder is the checkout's top-level ``conf/`` when running from a source
tree (editable install), else the copy shipped inside the package (``dualarm/conf``,
a symlink to ``../../conf`` in the source tree that the wheel build resolves).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import re
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import hydra
import yaml
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from dualarm import schema
from dualarm.config import ConfigError
from dualarm.model.arm import KinematicsError
from dualarm.runner import (
    Ledger,
    Outcome,
    check_reachable,
    progress_line,
    run_name,
    run_one,
    summary,
    value_overrides,
)


def _find(name: str) -> Path:
    """``<checkout>/<name>`` when running from a source tree, else ``<package>/<name>``."""
    here = Path(__file__).resolve().parent
    checkout = here.parent.parent
    if (checkout / "pyproject.toml").is_file() and (checkout / name).is_dir():
        return checkout / name
    return here / name


CONF_DIR = _find("conf")
EXPERIMENTS_DIR = _find("experiments")
CONFIG_NAME = "config"
EXIT_BAD_INPUT = 2
LOGS = ".hydra-logs"  # Hydra's logs and the sweep ledgers, inside <out_root>/<study>/ (see conf/config.yaml)


class BadInput(Exception):
    """A command-line input that cannot run; the message is the one line shown to the user."""


# --------------------------------------------------------------------------- errors


def describe(exc: BaseException) -> str:
    """One line naming the key and the problem, for any composition or validation error."""
    from hydra.errors import MissingConfigException
    from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

    if isinstance(exc, ConfigError):
        return str(exc)
    if isinstance(exc, KinematicsError):
        return f"path: out of reach or through a singularity: {exc}"
    if isinstance(exc, MissingConfigException):
        text = str(exc)
        m = re.search(r"Could not find '([^']+)'", text)
        missing = m.group(1) if m else (exc.missing_cfg_file or "?")
        group, _, option = missing.rpartition("/")
        options = re.findall(r"^\t(\S+)$", text.split("Config search path")[0], flags=re.M)
        if group:
            avail = f"; available: {', '.join(options)}" if options else ""
            return f"{group}={option}: no such option{avail}"
        return text.splitlines()[0]
    cause = exc.__cause__ if isinstance(exc.__cause__, OmegaConfBaseException) else None
    if isinstance(exc, OmegaConfBaseException):
        cause = exc
    if cause is not None:
        key = getattr(cause, "full_key", None) or "?"
        msg = str(cause).splitlines()[0]
        if isinstance(cause, (ConfigKeyError, AttributeError)):
            leaf = key.rsplit(".", 1)[-1]
            parent = key.rsplit(".", 1)[0] if "." in key else ""
            known = _known_keys(parent)
            hint = f"; known keys{' of ' + parent if parent else ''}: {', '.join(known)}" if known else ""
            return f"{key}: unknown key {leaf!r}{hint}"
        return f"{key}: {msg}"
    lines = [ln for ln in str(exc).splitlines() if ln.strip()]
    first = lines[0] if lines else type(exc).__name__
    if first.startswith("Ambiguous value"):
        first += ": add -m (--multirun) to sweep over it, or write a list as key=[a,b]"
    return first


def _known_keys(parent: str) -> list[str]:
    node: Any = schema.AppConfig()
    for part in [p for p in parent.split(".") if p]:
        node = getattr(node, part, None)
    return [f.name for f in dataclasses.fields(node)] if dataclasses.is_dataclass(node) else []


def _fail(message: str, prog: str = "dualarm") -> NoReturn:
    print(f"{prog}: error: {message}", file=sys.stderr)
    raise SystemExit(EXIT_BAD_INPUT)


# --------------------------------------------------------------------------- planning


def _groups() -> set[str]:
    return {p.name for p in CONF_DIR.iterdir() if p.is_dir()}


def expand(overrides: Sequence[str], multirun: bool) -> list[list[str]]:
    """The override list of every job, as Hydra's basic sweeper will launch them.

    Raises
    ------
    BadInput
        If an override cannot be parsed.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
        if not multirun:
            return [list(overrides)]
        return BasicSweeper.split_arguments(parsed, None)[0]
    except Exception as exc:  # OverrideParseException, HydraException (unsupported sweep)
        raise BadInput(describe(exc)) from None


def validate(jobs: Sequence[Sequence[str]], check_values: bool = True) -> None:
    """Compose and validate every job before anything runs.

    Jobs that select the same group options share one Hydra composition; their value
    overrides are applied to a copy as Hydra applies them.

    Raises
    ------
    BadInput
        For the first job that does not compose, has an out-of-range value or a path
        out of reach.
    """
    from hydra import compose, initialize_config_dir
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.core.override_parser.overrides_parser import OverridesParser

    groups = _groups()
    parser = OverridesParser.create()
    cache: dict[tuple[str, ...], Any] = {}
    reachable: set[tuple[Any, ...]] = set()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            for job in jobs:
                where = f" (in job {' '.join(job)})" if len(jobs) > 1 else ""
                try:
                    parsed = parser.parse_overrides([o for o in job if not _override_key(o).startswith("hydra")])
                    group_ovs = tuple(o.input_line for o in parsed if o.key_or_group in groups)
                    value_ovs = [o for o in parsed if o.key_or_group not in groups]
                    if group_ovs not in cache:
                        cache[group_ovs] = compose(CONFIG_NAME, overrides=list(group_ovs))
                    cfg = copy.deepcopy(cache[group_ovs])  # keeps the schema types
                    ConfigLoaderImpl._apply_overrides_to_config(value_ovs, cfg)
                    if check_values:
                        config = schema.to_app_config(cfg).config
                        # The reference depends on these groups only (not on the seed or the controller).
                        key = (config.arm, config.object, config.payload, config.path, config.uncertainty)
                        key += (config.sim.duration, config.sim.dt, config.sim.gravity)
                        if key not in reachable:
                            check_reachable(config)
                            reachable.add(key)
                except Exception as exc:
                    raise BadInput(describe(exc) + where) from None
    finally:
        GlobalHydra.instance().clear()


def _override_key(override: str) -> str:
    return override.lstrip("+~").split("=", 1)[0]


# --------------------------------------------------------------------------- the Hydra app


@hydra.main(config_path=str(CONF_DIR), config_name=CONFIG_NAME, version_base="1.3")
def _app(cfg: DictConfig) -> None:
    """One job: validate, run (or skip), write, report. Never raises in a sweep."""
    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    overrides = list(hc.overrides.task)
    choices = {k: str(v) for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    ledger = Ledger.from_env()
    t0 = time.perf_counter()
    try:
        app = schema.to_app_config(cfg)
        config = app.config
        name = run_name(config, overrides, choices)
        out_dir = Path(app.out_root) / app.study
        command = " ".join(["dualarm", *(shlex.quote(o) for o in overrides)])
        outcome = run_one(
            config,
            out_dir,
            name=name,
            rerun=app.rerun,
            force=app.force,
            timeseries=app.timeseries,
            extra_meta={"command": command, "run_name": name, "overrides": json.dumps(value_overrides(overrides))},
        )
    except (ConfigError, KinematicsError) as exc:
        if not multirun:
            _fail(describe(exc))
        outcome = Outcome(" ".join(overrides), "", "invalid", describe(exc), time.perf_counter() - t0)
    except Exception as exc:  # a bug, not the input: report it, keep the sweep going
        if not multirun:
            raise
        import traceback

        traceback.print_exc()
        outcome = Outcome(" ".join(overrides), "", "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
    if multirun:
        done = ledger.record(outcome) if ledger else None
        print(progress_line(outcome, done, ledger.total if ledger else None), flush=True)
    else:
        print(progress_line(outcome), flush=True)
        if outcome.status != "skipped":
            print(f"results: {outcome.run_dir}", flush=True)


def _launch(argv: Sequence[str]) -> None:
    """Run the Hydra app on ``argv`` in this process (Hydra reads ``sys.argv``)."""
    saved = sys.argv
    sys.argv = [saved[0] if saved else "dualarm", *argv]
    try:
        GlobalHydra.instance().clear()
        _app()
    except ValueError as exc:  # Hydra's check of its own flags (e.g. -m with --cfg)
        if not str(exc).startswith("Only one of"):
            raise
        _fail(str(exc))
    finally:
        sys.argv = saved
        GlobalHydra.instance().clear()


def _print_summary(ledger: Ledger, seconds: float, where: str | None = None) -> list[Outcome]:
    outcomes = ledger.outcomes()
    print("\n".join(summary(outcomes, seconds, ledger.total)), flush=True)
    if where:
        print(f"results: {where}", flush=True)
    return outcomes


def _exit_code(outcomes: Sequence[Outcome]) -> int:
    if any(o.status == "error" for o in outcomes):
        return 1
    if any(o.status == "invalid" for o in outcomes):
        return EXIT_BAD_INPUT
    return 0


def _out_dir(jobs: Sequence[Sequence[str]]) -> str | None:
    """``<out_root>/<study>`` as the overrides set them (for the summary)."""
    values = {"out_root": "results", "study": "runs"}
    for o in jobs[0] if jobs else []:
        key = _override_key(o)
        if key in values:
            values[key] = o.split("=", 1)[1]
    return str(Path(values["out_root"]) / values["study"])


def main(argv: Sequence[str] | None = None) -> None:
    """``dualarm``: one run, or a sweep with ``-m``; Hydra's flags (``--help``, ``--cfg``, ``--info``) work."""
    from hydra._internal.utils import get_args_parser

    argv = list(sys.argv[1:] if argv is None else argv)
    args = get_args_parser().parse_args(argv)
    informative = args.help or args.hydra_help or args.info or args.shell_completion
    custom = args.config_path or args.config_dir or args.config_name or args.experimental_rerun
    jobs: list[list[str]] = [list(args.overrides)]
    if not informative and not custom:
        if not args.multirun and not args.cfg:
            _prestart_writer([args.overrides])  # it imports rerun while this process validates and starts the run
        try:
            jobs = expand(args.overrides, args.multirun)
            validate(jobs, check_values=not args.cfg)
        except BadInput as exc:
            _fail(str(exc))
    if not args.multirun or informative or args.cfg:
        _launch(argv)
        _hold_servers()
        return
    where = _out_dir(jobs)
    outcomes = _run_sweeps([argv], total=len(jobs) if not custom else None, where=where, prog="dualarm")
    _hold_servers()
    raise SystemExit(_exit_code(outcomes))


def _run_sweeps(launches: Sequence[list[str]], total: int | None, where: str, prog: str) -> list[Outcome]:
    """Launch Hydra multiruns one after the other; print the summary from the ledger.

    The summary is printed even when a job fails or the user interrupts (Hydra's
    ``on_multirun_end`` is not called then); Ctrl-C exits 130 after it.
    """
    ledger = Ledger.create(total=total, root=Path(where) / LOGS)
    t0 = time.perf_counter()
    # The jobs of the basic launcher run in this process and share its helper.
    _prestart_writer([a for a in launches if not any(o.startswith("hydra/launcher=") for o in a)])
    try:
        for argv in launches:
            _launch(argv)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; the same command resumes (complete runs are skipped)", file=sys.stderr)
        raise SystemExit(130) from None
    finally:
        outcomes = _print_summary(ledger, time.perf_counter() - t0, where)
        ledger.remove()
    return outcomes


def _uses_writer(overrides: Sequence[str]) -> bool:
    """Whether runs with these overrides stream through the Rerun writer process.

    Decided from the command line alone (the schema defaults are ``rerun=save`` and
    ``rerun.writer=process``), so that the writer can start before Hydra composes the run;
    a wrong guess costs an idle helper process, never a wrong run.
    """
    for override in overrides:
        key, _, value = override.lstrip("+").partition("=")
        if (key in ("rerun", "rerun.mode") and value == "off") or (key == "rerun.writer" and value != "process"):
            return False
    return True


def _prestart_writer(launches: Sequence[Sequence[str]]) -> None:
    """Start the Rerun writer process now if runs of this process will use it (see :func:`_uses_writer`)."""
    if any(_uses_writer(overrides) for overrides in launches):
        from dualarm.sinks import writer

        writer.start()


def _hold_servers() -> None:
    """With ``rerun=serve``, keep this process's gRPC servers up until Ctrl-C.

    The servers live in this process (or in its Rerun writer process) and keep every
    run's data for late viewers; without this wait they would stop as soon as the last
    run ended. Only on a terminal: a command without one (a script, CI) returns at once,
    saying so in one line.
    """
    from dualarm.sinks import served_urls

    urls = served_urls()
    if not urls:
        return
    if not sys.stdin.isatty():
        print(f"dualarm: the Rerun server at {', '.join(urls)} stops with this process (no terminal to wait on)")
        return
    print(f"dualarm: serving the recordings at {', '.join(urls)}; connect with `rerun --connect {urls[0]}`.")
    print("dualarm: press Ctrl-C to stop the server.")
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("dualarm: server stopped")


# --------------------------------------------------------------------------- studies


def load_study(name: str, experiments: str | Path | None = None) -> tuple[str, dict[str, list[str]], str]:
    """Read a study file: ``(name, {block: overrides}, description)``.

    Parameters
    ----------
    name : str
        A study name (``experiments/<name>.yaml``) or the path of a study file.
    experiments : path, optional
        The folder of study files; the checkout's ``experiments/`` by default.
    """
    path = Path(name)
    if path.suffix not in (".yaml", ".yml") or not path.is_file():
        folder = Path(experiments) if experiments else EXPERIMENTS_DIR
        path = folder / f"{name}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []
            raise BadInput(f"study {name!r}: no {path}; known studies: {', '.join(known) or 'none'}")
    try:
        data = yaml.safe_load(path.read_text())
        sweeps = data["sweeps"]
        blocks = {str(k): shlex.split(v) if isinstance(v, str) else [str(x) for x in v] for k, v in sweeps.items()}
    except Exception as exc:
        raise BadInput(f"study file {path}: expected a mapping 'sweeps: {{block: overrides}}' ({exc})") from None
    return path.stem, blocks, str(data.get("description", "")).strip()


def study_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-study NAME``: run every sweep block of a named study, then summarise it."""
    parser = argparse.ArgumentParser(
        prog="dualarm-study",
        description="Run a named study (experiments/NAME.yaml) as Hydra multiruns into OUT/NAME/.",
        epilog="Extra overrides apply to every block, e.g. sim.duration=8 or hydra/launcher=joblib.",
    )
    parser.add_argument("name", nargs="?", help="study name (experiments/NAME.yaml) or a study file")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides added to every block")
    parser.add_argument("--out", default="results", help="results root (default: results)")
    parser.add_argument(
        "--jobs", type=int, default=None,
        help="parallel jobs via hydra-joblib-launcher (default: 1); with --batched: worker processes "
        "(default: every core)",
    )  # fmt: skip
    parser.add_argument("--force", action="store_true", help="re-run runs that are already complete")
    parser.add_argument("--experiments", default=None, help=f"folder of study files (default: {EXPERIMENTS_DIR})")
    parser.add_argument("--no-report", action="store_true", help="do not build the report at the end")
    parser.add_argument("--dry-run", action="store_true", help="compose and validate every job, print the plan, exit")
    parser.add_argument("--list", action="store_true", help="list the known studies and exit")
    parser.add_argument(
        "--batched", action="store_true",
        help="run through dualarm.batch: blocks of seeds per process, one Parquet dataset in OUT/NAME/metrics/ "
        "(sweeps may vary only controller and sim.seed)",
    )  # fmt: skip
    parser.add_argument(
        "--n-seeds", type=int, default=None, metavar="N",
        help="run N consecutive seeds from the study's first one instead of its sim.seed sweep",
    )  # fmt: skip
    args = parser.parse_intermixed_args(argv)
    folder = Path(args.experiments) if args.experiments else EXPERIMENTS_DIR
    if args.list or not args.name:
        for path in sorted(folder.glob("*.yaml")):
            try:
                description = load_study(str(path))[2]
            except BadInput as exc:
                description = f"(unreadable: {exc})"
            print(f"{path.stem}: {(description.splitlines() or [''])[0]}")
        return
    if args.n_seeds is not None and args.n_seeds < 1:
        _fail(f"--n-seeds: must be >= 1, got {args.n_seeds}", prog="dualarm-study")
    if args.batched:
        _study_batched(args, folder)
        return
    try:
        name, blocks, _ = load_study(args.name, folder)
        if args.n_seeds is not None:
            blocks = {block: _with_seeds(ovs, args.n_seeds) for block, ovs in blocks.items()}
        common = [f"study={name}", f"out_root={args.out}", *(["force=true"] if args.force else [])]
        if args.jobs is not None and args.jobs > 1:
            try:
                import hydra_plugins.hydra_joblib_launcher  # noqa: F401
            except ImportError:
                raise BadInput("--jobs needs hydra-joblib-launcher: pip install 'dualarm[joblib]'") from None
            common += ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}"]
        plan = {block: [*ovs, *common, *args.overrides] for block, ovs in blocks.items()}
        jobs = {block: expand(ovs, multirun=True) for block, ovs in plan.items()}
        validate([job for js in jobs.values() for job in js])
    except BadInput as exc:
        _fail(str(exc), prog="dualarm-study")
    total = sum(len(js) for js in jobs.values())
    study_dir = Path(args.out) / name
    print(f"study {name}: {total} jobs in {len(plan)} sweeps -> {study_dir}", flush=True)
    if args.dry_run:
        for block, ovs in plan.items():
            print(f"  {block}: {len(jobs[block])} jobs: dualarm -m {' '.join(shlex.quote(o) for o in ovs)}")
        return
    outcomes = _run_sweeps(
        [["-m", *ovs] for ovs in plan.values()], total=total, where=str(study_dir), prog="dualarm-study"
    )
    if not args.no_report:
        _build_report(study_dir)
    raise SystemExit(_exit_code(outcomes))


def _first_seed(override: str) -> int:
    """The first seed of a ``sim.seed=...`` override (a value, a range or a list)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    (o,) = OverridesParser.create().parse_overrides([override])
    if o.is_sweep_override():
        return int(next(iter(o.sweep_iterator())))
    return int(o.get_value_element_as_str())


def _with_seeds(overrides: Sequence[str], n_seeds: int) -> list[str]:
    """A block's overrides with its ``sim.seed`` sweep replaced by ``n_seeds`` consecutive seeds."""
    seeds = [o for o in overrides if _override_key(o) == "sim.seed"]
    try:
        first = _first_seed(seeds[0]) if seeds else 0
    except Exception as exc:
        raise BadInput(f"{seeds[0]}: {describe(exc)}") from None
    rest = [o for o in overrides if _override_key(o) != "sim.seed"]
    return [*rest, f"sim.seed=range({first},{first + n_seeds})"]


def _batched_study(args: argparse.Namespace, folder: Path) -> Any:
    """The :class:`dualarm.batch.Study` of a study file, with the command line's overrides in every sweep.

    :func:`dualarm.batch.load_study` composes each sweep line, the overrides appended,
    with the project's ``conf/``: a batched run has the configuration (and the
    ``config_hash``) of the same run made by ``dualarm``.
    """
    from dualarm import batch

    name, _, _ = load_study(args.name, folder)
    path = Path(args.name)
    if path.suffix not in (".yaml", ".yml") or not path.is_file():
        path = folder / f"{name}.yaml"
    for o in args.overrides:
        key = _override_key(o)
        if key.startswith("hydra") or key in ("study", "out_root", "force", "rerun", "timeseries"):
            raise BadInput(f"{o}: not an override of the runs; --batched takes config values (e.g. sim.duration=1)")
    return batch.load_study(path, conf_dir=CONF_DIR, overrides=args.overrides)


def _study_batched(args: argparse.Namespace, folder: Path) -> NoReturn:
    """``dualarm-study NAME --batched``: the study through :func:`dualarm.batch.run_study_batched`, then the report."""
    from dualarm import batch
    from dualarm.io import config_hash

    prog = "dualarm-study"
    if args.force:
        _fail("--force is not supported with --batched: delete OUT/NAME/metrics to run complete blocks again", prog)
    try:
        study = _batched_study(args, folder)
        blocks = batch.plan_blocks(study, args.n_seeds)
    except BadInput as exc:
        _fail(str(exc), prog)
    except Exception as exc:  # ConfigError, Hydra's composition errors: one line
        _fail(describe(exc), prog)
    study_dir = Path(args.out) / study.name
    n_runs = sum(len(b.seeds) for b in blocks)
    seeds = study.seed_list(args.n_seeds)
    print(
        f"study {study.name} (batched): {n_runs} runs = {len(study.templates)} (controller, scenario) x "
        f"{len(seeds)} seeds, in {len(blocks)} blocks -> {study_dir}",
        flush=True,
    )
    if args.dry_run:
        for c, s in study.templates:
            first = config_hash(study.config(c, s, seeds[0]))
            print(f"  {s} / {c}: seeds {seeds[0]}..{seeds[-1]}, config hash of seed {seeds[0]}: {first}")
        raise SystemExit(0)
    try:
        res = batch.run_study_batched(study, n_seeds=args.n_seeds, n_workers=args.jobs, out_dir=study_dir)
    except KeyboardInterrupt:
        print("dualarm-study: interrupted; the same command resumes (complete blocks are skipped)", file=sys.stderr)
        raise SystemExit(130) from None
    except (ConfigError, KinematicsError) as exc:
        _fail(describe(exc), prog)
    ok = int((res.metrics["status"] == "ok").sum()) if not res.metrics.empty else 0
    print(
        f"{res.n_runs} runs in {res.wall_time:.1f} s ({res.runs_per_second:.1f} runs/s): {len(res.done)} blocks done, "
        f"{len(res.skipped)} skipped, {len(res.failed)} failed; {len(res.metrics)} runs in the folder "
        f"({ok} ok, {len(res.metrics) - ok} failed)",
        flush=True,
    )
    for block, why in res.failed.items():
        print(f"  failed block: {block}: {why}", flush=True)
    print(f"results: {study_dir}", flush=True)
    if not args.no_report:
        _build_report(study_dir)
    raise SystemExit(1 if res.failed else 0)


def _build_report(study_dir: Path) -> None:
    """Build the study's report with :func:`dualarm.report.build_report`, if that module provides it."""
    try:
        from dualarm.report import build_report  # type: ignore[attr-defined]
    except ImportError:
        return
    try:
        out = build_report(study_dir)
        print(f"report: {out}", flush=True)
    except Exception as exc:  # the runs are written; a report problem must not hide that
        print(f"dualarm-study: warning: the report was not built: {describe(exc)}", file=sys.stderr)


def report_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-report RESULTS_DIR``: build the report of a results folder (see :mod:`dualarm.report`)."""
    try:
        from dualarm.report import main as report  # type: ignore[attr-defined]
    except ImportError:
        _fail("the report module (dualarm.report) is not available in this installation", prog="dualarm-report")
    raise SystemExit(report(argv))


if __name__ == "__main__":
    main()
