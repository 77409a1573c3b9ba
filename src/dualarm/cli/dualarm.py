"""The ``dualarm`` command: one run, or a sweep with ``-m``.

Every job of the command line is planned and validated first (:mod:`dualarm.cli.compose`):
types, keys, ranges, a reachable path, a writable results folder, and what the sweep will
need in memory, disk and time. A bad input exits with status 2 and one line naming the key,
and nothing is written. Then:

- a command line that sets no Hydra configuration of its own (the dualarm launcher's
  ``hydra.launcher.n_jobs``, ``backend`` and ``ray_address`` aside) runs its plan through the
  engine directly, as ``dualarm-study`` does, and writes no Hydra logs;
- one that does (another launcher, ``hydra.sweep.dir``, callbacks, ``hydra.job.chdir`` ...)
  runs through Hydra's own main with the plan in its task function (:mod:`dualarm.cli.app`),
  its sweeper and launcher (``hydra_plugins.dualarm_launcher``), and Hydra's logs in
  ``<out_root>/<study>/.hydra-logs/``.

Either way a sweep ends with one summary line. Exit status: 0 every run ok (or failed as its
study expects); 1 a run raised an error (a bug, a full disk) or did not report; 2 bad input;
3 some runs failed (a dropped object, a diverged state) that the study did not expect to
(:data:`~dualarm.engine.EXIT_FAILED_RUNS`); 130 interrupted.
"""

from __future__ import annotations

import dataclasses
import os
import shlex
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dualarm.cli import args as cli_args
from dualarm.cli.errors import EXIT_BAD_INPUT, BadInput, fail
from dualarm.cli.outputs import check_writable
from dualarm.cli.overrides import override_key, split_hydra
from dualarm.engine import processes
from dualarm.engine.processes import EXIT_INTERRUPTED
from dualarm.locations import LOGS_DIR
from dualarm.params import ConfigError


def prepare_kernel(say: Any = print) -> None:
    """Load the compiled kernel; compile it first (saying so) if no cache of it exists."""
    from dualarm import sim

    if not sim.kernel_cached():
        say("dualarm: compiling the simulation kernel; this happens once and takes about 15 s ...")
        t0 = time.perf_counter()
        sim.warm_up()
        say(f"dualarm: kernel compiled in {time.perf_counter() - t0:.0f} s (cached for later runs)")


def _uses_writer(overrides: Sequence[str]) -> bool:
    """Whether runs with these overrides stream through the Rerun writer process.

    Decided from the command line alone (the schema defaults are ``rerun=save`` and
    ``rerun.writer=process``), so that the writer can start before the run is planned;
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
    if "dualarm.sinks.recording" not in sys.modules:
        return
    from dualarm.sinks.recording import served_urls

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


def engine_settings(hydra_ovs: Sequence[str]) -> dict[str, Any]:
    """The dualarm launcher's settings given on the command line: ``n_jobs``, ``backend``, ``ray_address``."""
    from dualarm.cli import loader

    out: dict[str, Any] = {}
    for o in hydra_ovs:
        key = override_key(o)
        if key.startswith("hydra.launcher."):
            out[key.rsplit(".", 1)[1]] = loader.parse(o).value()
    return out


def _launcher(hydra_ovs: Sequence[str]) -> str:
    """The launcher the overrides choose (``dualarm`` by default)."""
    for o in hydra_ovs:
        if o.lstrip("+").startswith("hydra/launcher="):
            return o.split("=", 1)[1]
    return "dualarm"


def _workers(hydra_ovs: Sequence[str]) -> int | None:
    """``hydra.launcher.n_jobs`` of the command line, if given as a number (-1: one per core)."""
    for o in hydra_ovs:
        if o.startswith("hydra.launcher.n_jobs="):
            value = o.split("=", 1)[1]
            return int(value) if value.lstrip("-").isdigit() and int(value) > 0 else None
    return None


def maybe_prestart(n_jobs: int, task: Sequence[str], hydra_ovs: Sequence[str], workers: int | None = None) -> None:
    """Start the engine's workers now if the sweep will use them (they load the kernel meanwhile).

    Decided from the number of jobs and the run length of the command line (the engine
    runs a sweep of less than :data:`~dualarm.engine.execution.IN_PROCESS_SECONDS` of work
    in its own process); only for the engine's own local workers.
    """
    from dualarm.engine.execution import IN_PROCESS_SECONDS
    from dualarm.engine.plan import SECONDS_PER_RUN, SECONDS_PER_STEP
    from dualarm.params import SimSettings

    if _launcher(hydra_ovs) != "dualarm" or any(o == "hydra.launcher.backend=ray" for o in hydra_ovs):
        return
    workers = workers or _workers(hydra_ovs) or os.cpu_count() or 1
    sim = {override_key(o): o.split("=", 1)[1] for o in task if override_key(o) in ("sim.duration", "sim.dt")}
    try:
        steps = float(sim.get("sim.duration", SimSettings.duration)) / float(sim.get("sim.dt", SimSettings.dt))
    except (ValueError, ZeroDivisionError):
        return  # a sweep over the run length, or sim.dt=0: the planner will say what it is
    if workers > 1 and n_jobs * (SECONDS_PER_RUN + steps * SECONDS_PER_STEP) >= IN_PROCESS_SECONDS:
        processes.prestart(workers)


def _early_prestart(overrides: Sequence[str]) -> None:
    """Count a sweep's jobs from its overrides alone, and start the workers now if it is large.

    Before the planner is loaded, so that the workers load the kernel while this process
    plans (the planner starts them later anyway, when this count cannot be made).
    """
    from dualarm.cli import loader
    from dualarm.cli.overrides import max_runs
    from dualarm.engine.plan import Limits

    hydra_ovs, task = split_hydra(overrides)
    try:
        cap = max_runs(task, Limits().max_runs)
        n = 1
        for o in task:
            n *= loader.count(loader.parse(o), cap)
            if n > cap:
                return  # over the run limit: the planner refuses it, no workers needed
    except Exception:  # e.g. a glob over a group's options, or a limit that is no number: the planner says
        return
    maybe_prestart(n, task, hydra_ovs)


def recordings_rule(plan: Any, overrides: Sequence[str], prog: str = "dualarm") -> Any:
    """Above :data:`~dualarm.engine.plan.RERUN_SAVE_LIMIT` runs, save recordings only when asked for.

    A sweep of more runs whose recordings come from the default (``rerun=save``) gets
    ``rerun=off``, with one line saying so; ``rerun=save`` on the command line (or in the
    study) keeps them.
    """
    from dataclasses import replace

    from dualarm.engine.plan import RERUN_SAVE_LIMIT, Plan

    explicit = any(override_key(o) in ("rerun", "rerun.mode") for o in overrides)
    saving = [j for j in plan.jobs if j.rerun.mode == "save"]
    if explicit or len(plan) <= RERUN_SAVE_LIMIT or not saving:
        return plan
    print(
        f"{prog}: {len(plan)} runs: no Rerun recordings (more than {RERUN_SAVE_LIMIT} runs; pass rerun=save to "
        "write one per run)",
        flush=True,
    )
    jobs = [replace(j, rerun=replace(j.rerun, mode="off")) if j.rerun.mode == "save" else j for j in plan.jobs]
    return Plan(jobs, notes=[*plan.notes, "rerun=off"], pending=plan.pending)


def check_serve(plan: Any) -> None:
    """``rerun=serve`` on a port that is already in use: refused in one line, before any run."""
    from dualarm.sinks.live import parse_url, port_in_use

    for url in dict.fromkeys(j.rerun.url for j in plan.jobs if j.rerun.mode == "serve"):
        port = parse_url(url)[1]
        busy = port_in_use(port)
        if busy is not None:
            raise BadInput(
                f"rerun.url: cannot serve on 127.0.0.1:{port} ({busy}); serve on another port, e.g. "
                f"rerun.url=rerun+http://127.0.0.1:{port + 1}/proxy"
            )


def plan_command(
    overrides: Sequence[str], multirun: bool, prog: str = "dualarm", workers: int | None = None, planner: Any = None
) -> tuple[Any, list[str], list[list[str]]]:
    """Expand, compose and validate every job of a command line; returns (plan, Hydra overrides, jobs).

    A sweep large enough for the engine's workers starts them first, so that they load the
    kernel while this process plans.
    """
    from dualarm.cli.compose import Planner
    from dualarm.engine.processes import check_paths, prestarted
    from dualarm.model import cache

    hydra_ovs, task = split_hydra(overrides)
    pl = planner or Planner()
    jobs = pl.expand(task, multirun)
    if multirun:
        maybe_prestart(len(jobs), task, hydra_ovs, workers)
    # A large sweep's paths are checked on the engine's (prestarted) workers while this process
    # goes on; the plan is confirmed (Plan.confirm) before the first run. With no compiled kernel
    # cached yet the workers would first compile for ~20 s: then they are checked here.
    defer = multirun and prestarted() and cache.index_current()
    plan = pl.plan(jobs, hydra_ovs, reach=check_paths if defer else None, defer=defer)
    plan = recordings_rule(plan, task, prog)
    app, _, _ = pl.resolve(jobs[0], hydra_ovs)
    check_writable(plan.study_dirs)
    check_serve(plan)
    plan.check(app.limits)
    from dualarm.cli.compose import needs_hydra

    if needs_hydra(hydra_ovs):
        check_hydra_settings(pl, jobs[0], hydra_ovs, multirun)
    return plan, hydra_ovs, jobs


def check_hydra_settings(planner: Any, job: Sequence[str], hydra_ovs: Sequence[str], multirun: bool) -> None:
    """Hydra's own settings that dualarm does not follow, and the folders Hydra makes when it starts.

    Refused in one line before anything runs: a key Hydra does not have (``+hydra.foo=1``, which
    Hydra would add and ignore), ``hydra.job.chdir=true`` (the runs go to ``out_root``, whatever
    Hydra's working folder), a ``hydra.job.name`` that is no plain name (it names Hydra's log
    file), and a run or sweep folder or ``hydra.output_subdir`` that cannot be written.

    Raises
    ------
    BadInput
        Naming the key and why.
    """
    from omegaconf import OmegaConf, open_dict

    from dualarm.cli.overrides import override_key

    if not any(override_key(o).startswith("hydra.") for o in hydra_ovs):
        return  # only options of Hydra's groups (hydra/launcher=...): conf/'s folders, below the checked study
    added = [o for o in hydra_ovs if o.startswith("+") and override_key(o).startswith("hydra.")]
    if added:
        base = planner.dictconfig(job, [o for o in hydra_ovs if o not in added])
        for o in added:
            key = override_key(o)
            parent_key = key.rsplit(".", 1)[0]
            parent = OmegaConf.select(base, parent_key, default=None)
            typed = parent is not None and dataclasses.is_dataclass(OmegaConf.get_type(parent))
            if typed and OmegaConf.select(base, key, default="__missing__") == "__missing__":  # a mapping takes any key
                known = ", ".join(sorted(parent))
                raise BadInput(f"{key}: Hydra has no such setting (it would add it and ignore it); known settings "
                               f"of {parent_key}: {known}")  # fmt: skip
    cfg = planner.hydra_node(job, hydra_ovs).copy()  # the planner's composition: no other is made
    hydra = cfg.hydra
    if hydra.job.chdir:
        raise BadInput("hydra.job.chdir: dualarm writes every run to <out_root>/<study>, not to Hydra's run folder, "
                       "and prints that path; leave hydra.job.chdir false")  # fmt: skip
    name = str(hydra.job.name)
    if not name or "/" in name or name.startswith(".") or "\x00" in name:
        raise BadInput(f"hydra.job.name: must be one plain name (it names Hydra's log file), got {name!r}")
    with open_dict(cfg):
        hydra.job.num = 0  # a sweep's first job, for its subfolder
    key = "hydra.sweep.dir" if multirun else "hydra.run.dir"
    try:
        base = Path(str(OmegaConf.select(cfg, key)))
        first = base / str(OmegaConf.select(cfg, "hydra.sweep.subdir")) if multirun else base
    except Exception as exc:  # an interpolation that does not resolve
        raise BadInput(f"{key}: {describe_hydra(exc)}") from None
    check_writable([base], key)
    if hydra.output_subdir is not None:
        check_writable([first / str(hydra.output_subdir)], "hydra.output_subdir")


def describe_hydra(exc: BaseException) -> str:
    """One line of an OmegaConf error."""
    from dualarm.cli.errors import describe

    return describe(exc)


def run_plan(
    plan: Any, hydra_ovs: Sequence[str], prog: str, workers: int | None = None, single: bool = False,
    report_next: bool = True,
) -> int:  # fmt: skip
    """Run a checked plan through the engine in this command; print its start, progress and summary.

    ``workers``: worker processes (default: the command line's ``hydra.launcher.n_jobs``, else
    one per core); ``hydra.launcher.backend=ray`` runs the units as Ray tasks. ``single``: one
    run, in this process, reported in a line of its own. A sweep ends with its counts, a
    summary per controller, its folder and (``report_next``) the command of its report.
    Returns the exit status.
    """
    from dualarm.engine import Interrupted, Progress, RayPool, execute, exit_code, summary
    from dualarm.engine.progress import duration, failure_line

    if single:
        outcome = execute(plan, 1, progress=False).outcomes[0]
        if outcome.status in ("failed", "error", "invalid"):
            print(failure_line(outcome), flush=True)
        _hold_servers()
        emit(outcome_line(outcome))
        if outcome.run_dir:
            emit(f"results: {outcome.run_dir}")
        return exit_code([outcome], 1)
    settings = engine_settings(hydra_ovs)
    if workers is None and settings.get("n_jobs") not in (None, -1):
        workers = int(settings["n_jobs"])
    pool = RayPool(settings.get("ray_address"), workers) if settings.get("backend") == "ray" else None
    where = ", ".join(str(d) for d in plan.study_dirs)

    def start(todo: int, done: int, n_workers: int) -> None:
        left = plan.estimate().seconds * todo / max(1, len(plan)) / max(1, n_workers)
        skip = f" ({done} already complete)" if done else ""
        on = f"{n_workers} worker{'s' if n_workers > 1 else ''}" + (" (Ray)" if pool is not None else "")
        emit(f"{prog}: {todo} runs to do{skip} on {on}, about {duration(left)} -> {where}")

    t0 = time.perf_counter()
    signal.signal(signal.SIGINT, signal.default_int_handler)  # from here Ctrl-C stops the sweep cleanly
    try:
        result = execute(plan, workers, pool=pool, progress=Progress(len(plan)), on_start=start)
    except Interrupted as exc:  # what ran before Ctrl-C, then the rest: not run
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the exit itself is not interrupted (status 130, not -2)
        emit(summary(exc.result.outcomes, time.perf_counter() - t0, len(plan)))
        emit(f"results: {where}")
        print(f"{prog}: {processes.RESUMES}", file=sys.stderr)
        return EXIT_INTERRUPTED
    _hold_servers()
    emit(summary(result.outcomes, time.perf_counter() - t0, len(plan)))
    for line in controller_summary(plan):
        emit(line)
    emit(f"results: {where}")
    if report_next:
        emit(f"next: dualarm-report {' '.join(shlex.quote(str(d)) for d in plan.study_dirs)}")
    return exit_code(result.outcomes)


def outcome_line(outcome: Any) -> str:
    """How one run ended, in one line; a run skipped as complete says so, and whether it had failed."""
    if outcome.status == "skipped":
        return f"{outcome.name}: skipped, {outcome.reason} (force=true runs it again)"
    return f"{outcome.name}: {outcome.status}" + (f" ({outcome.reason})" if outcome.reason else "")


def controller_summary(plan: Any) -> list[str]:
    """Per controller, from the study table's rows of the plan's runs: runs, lost, mean total ISE and chattering.

    Read from the table, not from what ran now, so that a sweep run again (every run skipped
    as complete) ends with the same summary. The means are over the runs that held the object
    (a lost run's ISE covers a shorter time); none when the table cannot be read.
    """
    import math

    from dualarm.schema import JOINTS
    from dualarm.store import read_study

    wanted = {(j.study_dir, j.run_id) for j in plan.jobs}
    rows = []
    for study_dir in plan.study_dirs:
        try:
            table, _ = read_study(study_dir)
        except Exception:  # a damaged table: the counts above stand, the report says more
            continue
        cols = [c for c in ("run_id", "controller", "status", "chattering", *(f"ise{j}" for j in JOINTS))
                if c in table.column_names]  # fmt: skip
        rows += [r for r in table.select(cols).to_pylist() if (study_dir, r["run_id"]) in wanted]
    if len(rows) < 2:
        return []
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(str(r.get("controller")), []).append(r)

    def mean(values: list[float]) -> str:
        values = [v for v in values if v is not None and math.isfinite(v)]
        return f"{sum(values) / len(values):.3g}" if values else "-"

    width = max(len("controller"), *(len(c) for c in by))
    out = [f"{'controller':<{width}}  runs  lost  total ISE [rad^2 s]  chattering [N m/s]   (means over the runs held)"]
    for ctrl, rs in by.items():
        held = [r for r in rs if r.get("status") == "ok"]
        ise = mean([sum(r[f"ise{j}"] for j in JOINTS) for r in held])
        chat = mean([r.get("chattering") for r in held])
        out.append(f"{ctrl:<{width}}  {len(rs):>4}  {len(rs) - len(held):>4}  {ise:>19}  {chat:>18}")
    return out


def run_through_hydra(argv: Sequence[str], plan: Any, hydra_ovs: Sequence[str], jobs: Sequence[Sequence[str]],
                      prog: str, multirun: bool = True) -> int:  # fmt: skip
    """Run a checked plan through Hydra's main (another launcher, Hydra's own settings); returns the exit status."""
    from dualarm.cli.app import App, launch, write_names
    from dualarm.engine import Ledger, Outcome, drop_prestarted, exit_code, finish_study, summary

    study_dir = plan.study_dirs[0]
    plan.confirm()  # the checks still running on the workers: nothing is written before they pass
    app = App(plan, hydra_ovs, jobs)
    if not multirun:
        _prestart_writer([[f"rerun.mode={plan.jobs[0].rerun.mode}"]])
        launch(argv, app)
        _hold_servers()
        outcome = app.outcomes[0] if app.outcomes else None
        if outcome is not None:
            emit(outcome_line(outcome))
        if outcome is not None and outcome.run_dir:
            emit(f"results: {outcome.run_dir}")
        return exit_code([outcome] if outcome else [], 1)
    logs = study_dir / LOGS_DIR
    missing = [d for d in (*reversed(logs.parents), logs) if not d.exists()]
    before = set(logs.iterdir()) if logs.is_dir() else set()
    ledger = Ledger.create(total=len(plan), root=logs)
    write_names(ledger, plan)
    launcher = _launcher(hydra_ovs)
    if launcher != "dualarm" and "rerun=off" in plan.notes:  # the jobs of other launchers compose their own
        argv = [*argv, "rerun=off"]
    if launcher != "dualarm":
        print(f"{prog}: {len(plan)} runs through hydra/launcher={launcher} -> {study_dir}", flush=True)
        if launcher == "basic":
            _prestart_writer([[f"rerun.mode={j.rerun.mode}"] for j in plan.jobs])
    t0 = time.perf_counter()
    interrupted = bad = False
    signal.signal(signal.SIGINT, signal.default_int_handler)  # from here Ctrl-C stops the sweep cleanly
    try:
        launch(argv, app)
    except KeyboardInterrupt as exc:
        interrupted = True
        drop_prestarted()  # workers not yet taken by the sweep (they ignore Ctrl-C)
        app.outcomes = list(getattr(getattr(exc, "result", None), "outcomes", app.outcomes))
    except (BadInput, ConfigError):
        bad = True
        raise
    except SystemExit as exc:  # bad input found inside Hydra: said there, nothing ran
        bad = exc.code == EXIT_BAD_INPUT
        raise
    finally:
        outcomes = list(app.outcomes)
        ledger.remove()
        if interrupted and launcher == "dualarm":  # the engine reported what ran: the rest did not run
            seen = {o.name for o in outcomes}
            outcomes += [Outcome(j.name, "", "not run", "interrupted (Ctrl-C)", 0.0, j.expect_failure)
                         for j in plan.jobs if j.name not in seen]  # fmt: skip
        if bad:  # nothing ran: leave no trace (Hydra's log folder of this sweep, the folders made for it)
            _remove_new(logs, before, missing)  # and the study as it was: no merge, no clean-up
        else:
            for d in plan.study_dirs:
                finish_study(d)
            emit(summary(outcomes, time.perf_counter() - t0, len(plan)))
            for line in controller_summary(plan):
                emit(line)
            emit(f"results: {study_dir}")
            if prog == "dualarm":
                emit(f"next: dualarm-report {shlex.quote(str(study_dir))}")
    if interrupted:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the exit itself is not interrupted (status 130, not -2)
        print(f"{prog}: {processes.RESUMES}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return exit_code(outcomes, len(plan))


def emit(line: str) -> None:
    """Print one line of the command's output now.

    A reader that went away (``dualarm -m ... | head -3``), or an output that cannot be
    written (``> /dev/full``), ends the output, not the command: stdout goes to /dev/null
    from then on (said once on stderr, unless the reader just went away), and the command
    finishes its work and exits with its own status.
    """
    try:
        print(line, flush=True)
    except OSError as exc:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        if not isinstance(exc, BrokenPipeError):
            print(f"dualarm: standard output cannot be written ({exc.strerror or exc}); the sweep goes on without it",
                  file=sys.stderr)  # fmt: skip


def _remove_new(folder: Path, before: set[Path], made: Sequence[Path]) -> None:
    """Remove what appeared in ``folder`` since ``before``, then the folders of ``made`` left empty."""
    import shutil

    for path in set(folder.iterdir()) - before if folder.is_dir() else ():
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    for path in reversed(made):
        try:
            path.rmdir()
        except OSError:
            break


def main(argv: Sequence[str] | None = None) -> None:
    """``dualarm``: one run, or a sweep with ``-m``; Hydra's flags (``--help``, ``--cfg``, ``--info``) work."""
    try:
        _main(argv)
    finally:
        if signal.getsignal(signal.SIGINT) is processes.stop_at_once:  # e.g. bad input before the sweep
            signal.signal(signal.SIGINT, signal.default_int_handler)
        processes.drop_prestarted()  # workers left unused (bad input, an error before the sweep): stopped


def _show(argv: Sequence[str], args: Any) -> None:
    """The commands that show something and run nothing: ``--help``, ``--version``, ``--cfg``, ``--info``, ..."""
    from dualarm.cli.app import launch

    if args.version:
        import hydra

        from dualarm.version import version

        print(f"dualarm {version()} (Hydra {hydra.__version__})")
        return
    if args.help and not cli_args.custom(args):
        from dualarm.cli import help as cli_help

        try:
            emit(cli_help.text(args.overrides).rstrip("\n"))
        except (BadInput, ConfigError) as exc:
            fail(str(exc))
        return
    if args.config_name or args.config_path or args.config_dir:
        _check_config_name(args)
    if args.cfg and not cli_args.informative(args) and not cli_args.custom(args):
        from dualarm.cli.compose import Planner

        try:
            hydra_ovs, task = split_hydra(args.overrides)
            pl = Planner()
            jobs = pl.expand(task, args.multirun)  # a sweep without -m: one line saying so
            pl.resolve(jobs[0], hydra_ovs)  # composition errors as one line; values are not run
        except (BadInput, ConfigError) as exc:
            fail(str(exc))
        if args.multirun:  # Hydra's --cfg composes one job: show the sweep's first
            print(f"dualarm: --cfg with -m shows the first of the sweep's {len(jobs)} jobs", file=sys.stderr)
            overrides = set(args.overrides)
            argv = [a for a in argv if a not in ("-m", "--multirun") and a not in overrides]
            argv += [*hydra_ovs, *jobs[0]]
    launch(argv)


def _check_config_name(args: Any) -> None:
    """``--config-name``, ``--config-path``, ``--config-dir`` that name nothing: one line, before Hydra starts."""
    from dualarm.locations import CONF_DIR, CONFIG_NAME

    for flag, folder in (("--config-path", args.config_path), ("--config-dir", args.config_dir)):
        if folder and not folder.startswith(("pkg://", "file://")) and not Path(folder).is_dir():
            fail(f"{flag}: {folder} is not a folder")
    name = args.config_name or CONFIG_NAME
    dirs = [Path(args.config_path)] if args.config_path and "://" not in args.config_path else [CONF_DIR]
    dirs += [Path(args.config_dir)] if args.config_dir and "://" not in args.config_dir else []
    if args.config_path and "://" in args.config_path:
        return  # a package's configs: Hydra looks them up
    stem = name.removesuffix(".yaml")
    if not any((d / f"{stem}.yaml").is_file() for d in dirs):
        from dualarm.cli import schema

        schema.register()
        from hydra.core.config_store import ConfigStore

        if f"{stem}.yaml" not in ConfigStore.instance().repo:
            where = ", ".join(str(d) for d in dirs)
            fail(f"--config-name: no config {stem!r} in {where}; dualarm's own is {CONFIG_NAME!r}")


def _main(argv: Sequence[str] | None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "-m" in argv or "--multirun" in argv:  # a sweep, probably: stop at once until it starts
        signal.signal(signal.SIGINT, processes.stop_at_once)
    args = cli_args.parse(argv)
    shows = args.help or args.version or args.cfg or cli_args.informative(args) or cli_args.custom(args)
    if args.multirun and not shows:
        signal.signal(signal.SIGINT, processes.stop_at_once)
        _early_prestart(args.overrides)
    elif signal.getsignal(signal.SIGINT) is processes.stop_at_once:  # no sweep after all (--help, --cfg, ...)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if shows:
        _show(argv, args)
        return
    if not args.multirun:
        _prestart_writer([args.overrides])  # it imports rerun while this process validates and starts the run
    from dualarm.cli.compose import needs_hydra

    try:
        plan, hydra_ovs, jobs = plan_command(args.overrides, args.multirun)
    except (BadInput, ConfigError) as exc:
        fail(str(exc))  # main() stops the prestarted workers
    if plan.pending is None:  # a plan still being checked on the workers: they have the kernel, cached
        prepare_kernel()
    try:
        if needs_hydra(hydra_ovs):
            code = run_through_hydra(argv, plan, hydra_ovs, jobs, "dualarm", args.multirun)
        else:
            code = run_plan(plan, hydra_ovs, "dualarm", single=not args.multirun)
    except (BadInput, ConfigError) as exc:
        fail(str(exc))  # main() stops the prestarted workers
    global _quick_exit
    serving = any(j.rerun.mode == "serve" for j in plan.jobs)
    _quick_exit = args.multirun and _launcher(hydra_ovs) == "dualarm" and not serving and code != EXIT_INTERRUPTED
    raise SystemExit(code)


#: Set by :func:`main` after a sweep that left nothing running in this process (the
#: engine's workers are gone, no Rerun server): :func:`console_main` may then skip the
#: interpreter's teardown.
_quick_exit = False


def console_main() -> None:
    """The ``dualarm`` command: :func:`main`; after a sweep, the process ends without its teardown.

    Tearing down an interpreter that planned a large sweep (Hydra's parser, the plan, the
    outcomes) takes a noticeable part of a second after the summary is printed. Once a sweep
    through the engine is over, every file is written and closed and the workers have exited,
    so the command flushes its output and logging and ends with :func:`os._exit`. Any other
    command (one run, ``--help``, another launcher) exits normally.
    """
    try:
        processes.interruptible("dualarm", main, "interrupted")  # a Ctrl-C before the sweep: nothing ran
        code: Any = 0
    except SystemExit as exc:
        if not _quick_exit:
            raise
        code = exc.code
    if not _quick_exit:
        return
    exit_now(code)


def exit_now(code: Any) -> None:
    """End the process with ``code`` (a SystemExit's) without the interpreter's teardown: output and logging
    flushed, then :func:`os._exit`. Only once every file is written and no worker or server is left."""
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a reader that went away (``dualarm -m ... | head``), a closed stream
            pass
    os._exit(code if isinstance(code, int) else (0 if code is None else 1))
