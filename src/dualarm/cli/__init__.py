"""The command line: ``dualarm``, ``dualarm-study`` and ``dualarm-report``. Hydra lives here.

``dualarm`` is a Hydra app (:mod:`dualarm.cli.app`). Before Hydra starts, every job of a
run or a sweep is planned and validated once (:mod:`dualarm.cli.compose`): types, keys,
ranges, a reachable path, a writable results folder, and what the sweep will need in
memory, disk and time. A bad input exits with status 2 and one line naming the key, and
nothing is written. A sweep (``-m``) then runs through Hydra's multirun with the
project's sweeper and launcher (``hydra_plugins.dualarm_launcher``), which reuse that
plan and run it through the engine; it ends with one summary line.

Exit status: 0 every run ok (or failed as its study expects); 1 a run raised an error
(a bug, a full disk) or did not report; 2 bad input; 3 some runs failed (a dropped object,
a diverged state) that the study did not expect to (:data:`~dualarm.engine.EXIT_FAILED_RUNS`);
130 interrupted.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dualarm.cli.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, BadInput, describe, fail
from dualarm.config import ConfigError
from dualarm.locations import CONF_DIR, EXPERIMENTS_DIR, LOGS_DIR

__all__ = ["CONF_DIR", "EXIT_BAD_INPUT", "EXPERIMENTS_DIR", "main", "report_main", "study_main"]


def check_writable(folders: Sequence[Path]) -> None:
    """Refuse a results folder that cannot be written, before the first run (leaving no trace).

    Raises
    ------
    BadInput
        Naming ``out_root`` and why (not a folder, no permission, read-only, ...).
    """
    import errno
    import secrets

    for folder in folders:
        made: list[Path] = []
        probe = folder / f".write-test-{secrets.token_hex(3)}"
        try:
            for parent in [*reversed(folder.parents), folder]:
                if not parent.exists():
                    parent.mkdir()
                    made.append(parent)
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            why = exc.strerror or str(exc)
            if exc.errno in (errno.ENOTDIR, errno.EEXIST):
                why = "a file is in the way (not a folder)"
            raise BadInput(f"out_root: cannot write to {folder} ({why})") from None
        finally:
            for path in reversed(made):  # the engine makes them when it writes
                try:
                    path.rmdir()
                except OSError:
                    pass


def prepare_kernel(say=print) -> None:
    """Load the compiled kernel; compile it first (saying so) if no cache of it exists."""
    from dualarm import simulation

    if not simulation.kernel_cached():
        say("dualarm: compiling the simulation kernel; this happens once and takes about 15 s ...")
        t0 = time.perf_counter()
        simulation.warm_up()
        say(f"dualarm: kernel compiled in {time.perf_counter() - t0:.0f} s (cached for later runs)")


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
    if "dualarm.sinks" not in sys.modules:
        return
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


def _stop_now(signum: int, frame: Any) -> None:
    """Ctrl-C before a sweep's first run (importing, planning): stop at once, exit status 130.

    Nothing has run or been written, so the handler ends the process itself rather than raise:
    an exception raised wherever the main thread happened to be came out of Hydra's or
    OmegaConf's half-built configs as another error (a traceback, or ``dualarm: error: ...``
    with status 2), and one raised inside an import's clean-up was swallowed, so the sweep ran
    on. It terminates the prestarted workers (which ignore Ctrl-C), says one line, and releases
    multiprocessing's named semaphores as a normal exit does first (:func:`_release_semaphores`).
    :func:`_run_hydra_sweep` restores Python's handler before the sweep.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # one stop is enough
    kill = getattr(sys.modules.get("dualarm.engine.execution"), "kill_prestarted", None)
    if kill is not None:  # (a module still being imported has started no worker)
        kill()
    try:
        sys.stdout.flush()
    except Exception:  # a reader gone, or the main thread in the middle of a write
        pass
    try:
        os.write(2, b"dualarm: interrupted\n")
    except OSError:  # no standard error to say it on
        pass
    _release_semaphores()
    os._exit(EXIT_INTERRUPTED)


def _release_semaphores() -> None:
    """Unlink the named semaphores of this process's multiprocessing queues, as an exit would.

    :func:`os._exit` skips multiprocessing's exit function, whose first step is this (the
    finalizers of priority 0 and above: a queue's close and a semaphore's unlink, neither of
    which waits). Skipped, the resource tracker unlinks them itself after the command has
    ended and warns "There appear to be 8 leaked semaphore objects". An unlink tells the
    tracker through its lock: if this thread was interrupted holding it (creating a queue),
    the unlinks are left to the tracker, warning and all, rather than wait for ever.
    """
    util = sys.modules.get("multiprocessing.util")
    if util is None:
        return
    tracker = getattr(sys.modules.get("multiprocessing.resource_tracker"), "_resource_tracker", None)
    lock = getattr(tracker, "_lock", None)
    if lock is not None:
        if not lock.acquire(blocking=False):
            return
        lock.release()
    util._run_finalizers(0)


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
    from dualarm.cli.overrides import override_key
    from dualarm.config import SimSettings
    from dualarm.engine.execution import IN_PROCESS_SECONDS, prestart
    from dualarm.engine.plan import SECONDS_PER_RUN, SECONDS_PER_STEP

    if _launcher(hydra_ovs) != "dualarm" or any(o == "hydra.launcher.backend=ray" for o in hydra_ovs):
        return
    workers = workers or _workers(hydra_ovs) or os.cpu_count() or 1
    sim = {override_key(o): o.split("=", 1)[1] for o in task if override_key(o) in ("sim.duration", "sim.dt")}
    try:
        steps = float(sim.get("sim.duration", SimSettings.duration)) / float(sim.get("sim.dt", SimSettings.dt))
    except (ValueError, ZeroDivisionError):
        return  # a sweep over the run length, or sim.dt=0: the planner will say what it is
    if workers > 1 and n_jobs * (SECONDS_PER_RUN + steps * SECONDS_PER_STEP) >= IN_PROCESS_SECONDS:
        prestart(workers)


def _early_prestart(overrides: Sequence[str]) -> None:
    """Count a sweep's jobs from its overrides alone, and start the workers now if it is large.

    Before Hydra and the planner are loaded, so that the workers load the kernel while this
    process plans (the planner starts them later anyway, when this count cannot be made).
    """
    from itertools import islice

    from hydra.core.override_parser.overrides_parser import OverridesParser

    from dualarm.cli.overrides import max_runs, split_hydra
    from dualarm.engine.plan import Limits

    hydra_ovs, task = split_hydra(overrides)
    try:
        cap = max_runs(task, Limits().max_runs)
        n = 1
        for o in OverridesParser.create().parse_overrides(list(task)):
            if o.is_sweep_override():
                n *= sum(1 for _ in islice(o.sweep_string_iterator(), cap + 1))
            if n > cap:
                return  # over the run limit: the planner refuses it, no workers needed
    except Exception:  # e.g. a glob over a group's options, or a limit that is no number: the planner says
        return
    maybe_prestart(n, task, hydra_ovs)


def recordings_rule(plan, overrides: Sequence[str], prog: str = "dualarm"):
    """Above :data:`~dualarm.engine.plan.RERUN_SAVE_LIMIT` runs, save recordings only when asked for.

    A sweep of more runs whose recordings come from the default (``rerun=save``) gets
    ``rerun=off``, with one line saying so; ``rerun=save`` on the command line (or in the
    study) keeps them.
    """
    from dataclasses import replace

    from dualarm.cli.compose import override_key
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


def check_serve(plan) -> None:
    """``rerun=serve`` on a port that is already in use: refused in one line, before any run."""
    from dualarm.sinks import parse_url, port_in_use

    for url in dict.fromkeys(j.rerun.url for j in plan.jobs if j.rerun.mode == "serve"):
        port = parse_url(url)[1]
        busy = port_in_use(port)
        if busy is not None:
            raise BadInput(
                f"rerun.url: cannot serve on 127.0.0.1:{port} ({busy}); serve on another port, e.g. "
                f"rerun.url=rerun+http://127.0.0.1:{port + 1}/proxy"
            )


def plan_command(overrides: Sequence[str], multirun: bool, prog: str = "dualarm", workers: int | None = None):
    """Expand, compose and validate every job of a command line; returns (plan, hydra overrides, estimate).

    A sweep large enough for the engine's workers starts them first, so that they load
    the kernel while this process plans.
    """
    from dualarm.cli.compose import planner, remember_plan, split_hydra

    hydra_ovs, task = split_hydra(overrides)
    pl = planner()
    jobs = pl.expand(task, multirun)
    if multirun:
        maybe_prestart(len(jobs), task, hydra_ovs, workers)
    from dualarm.engine.execution import check_paths, prestarted
    from dualarm.model import cache

    # A large sweep's paths are checked on the engine's (prestarted) workers while Hydra sets
    # up: the sweeper confirms the plan (:meth:`Plan.confirm`) before the first run.
    # With no compiled kernel cached yet the workers first compile for ~20 s: check here.
    defer = multirun and prestarted() and cache.index_current()
    plan = pl.plan(jobs, hydra_ovs, reach=check_paths if defer else None, defer=defer)
    plan = recordings_rule(plan, task, prog)
    app, _, _ = pl.resolve(jobs[0], hydra_ovs)
    check_writable(plan.study_dirs)
    check_serve(plan)
    est = plan.check(app.limits)
    remember_plan(hydra_ovs, jobs, plan)
    return plan, hydra_ovs, est


def _run_hydra_sweep(argv: Sequence[str], plan, hydra_ovs: Sequence[str], prog: str) -> int:
    """A Hydra multirun of ``argv``, summarised from the sweep's ledger; returns the exit status."""
    from dualarm.cli.app import launch, write_names
    from dualarm.engine import Ledger, drop_prestarted, exit_code, finish_study, summary

    study_dir = plan.study_dirs[0]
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
        if launcher != "dualarm":
            plan.confirm()  # the sweeper and the engine confirm a plan for dualarm's launcher
        launch(argv)
    except KeyboardInterrupt:
        interrupted = True
        drop_prestarted()  # workers not yet taken by the sweep (they ignore Ctrl-C)
    except (BadInput, ConfigError):
        bad = True
        raise
    except SystemExit as exc:  # bad input found inside Hydra (the plan's checks): said there, nothing ran
        bad = exc.code == EXIT_BAD_INPUT
        raise
    finally:
        outcomes = ledger.outcomes()
        ledger.remove()
        if interrupted and launcher == "dualarm":  # the engine reported what ran: the rest did not run
            from dualarm.engine import Outcome

            seen = {o.name for o in outcomes}
            outcomes += [Outcome(j.name, "", "not run", "interrupted (Ctrl-C)", 0.0, j.expect_failure)
                         for j in plan.jobs if j.name not in seen]  # fmt: skip
        if bad:  # nothing ran: leave no trace (Hydra's log folder of this sweep, the folders made for it)
            _remove_new(logs, before, missing)  # and the study as it was: no merge, no clean-up
        else:
            for d in plan.study_dirs:
                finish_study(d)
            emit(summary(outcomes, time.perf_counter() - t0, len(plan)))
            emit(f"results: {study_dir}")
    if interrupted:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the exit itself is not interrupted (status 130, not -2)
        print(f"{prog}: interrupted; the same command resumes (complete runs are skipped)", file=sys.stderr)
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


def _hide_schema_groups() -> None:
    """Leave the schema groups (``schema/controller``: what the controller options build on) out of ``--help``.

    Hydra lists every config group but its own; these are not choices.
    """
    from hydra._internal.hydra import Hydra

    original = Hydra.format_config_groups

    def format_config_groups(self: Any, predicate: Any, compact: bool = True) -> str:
        return original(self, lambda g: predicate(g) and not g.startswith("schema"), compact)

    Hydra.format_config_groups = format_config_groups  # type: ignore[method-assign]


def main(argv: Sequence[str] | None = None) -> None:
    """``dualarm``: one run, or a sweep with ``-m``; Hydra's flags (``--help``, ``--cfg``, ``--info``) work."""
    try:
        _main(argv)
    finally:
        if signal.getsignal(signal.SIGINT) is _stop_now:  # e.g. bad input before the sweep
            signal.signal(signal.SIGINT, signal.default_int_handler)
        execution = sys.modules.get("dualarm.engine.execution")
        if execution is not None:  # workers left unused (bad input, an error before the sweep): stopped
            execution.drop_prestarted()  # and their pool closed before the exit


def _main(argv: Sequence[str] | None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "-m" in argv or "--multirun" in argv:  # a sweep, probably: stop at once until it starts
        signal.signal(signal.SIGINT, _stop_now)
    from hydra._internal.utils import get_args_parser

    args = get_args_parser().parse_args(argv)
    informative = args.help or args.hydra_help or args.info or args.shell_completion
    custom = args.config_path or args.config_dir or args.config_name or args.experimental_rerun
    if args.multirun and not (informative or custom or args.cfg):
        signal.signal(signal.SIGINT, _stop_now)
        _early_prestart(args.overrides)
    elif signal.getsignal(signal.SIGINT) is _stop_now:  # no sweep after all (--help, --cfg, ...)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    from dualarm.cli.app import last_outcome, launch

    if informative or custom or args.cfg:
        if args.cfg and not informative and not custom:
            try:
                from dualarm.cli.compose import planner, split_hydra

                hydra_ovs, task = split_hydra(args.overrides)
                pl = planner()
                jobs = pl.expand(task, args.multirun)  # a sweep without -m: one line saying so
                pl.resolve(jobs[0], hydra_ovs)  # composition errors as one line; values are not run
            except (BadInput, ConfigError) as exc:
                fail(str(exc))
            if args.multirun:  # Hydra's --cfg composes one job: show the sweep's first
                print(f"dualarm: --cfg with -m shows the first of the sweep's {len(jobs)} jobs", file=sys.stderr)
                overrides = set(args.overrides)
                argv = [a for a in argv if a not in ("-m", "--multirun") and a not in overrides]
                argv += [*hydra_ovs, *jobs[0]]
        if args.help:
            _hide_schema_groups()
        launch(argv)
        return
    if not args.multirun:
        _prestart_writer([args.overrides])  # it imports rerun while this process validates and starts the run
    try:
        plan, hydra_ovs, est = plan_command(args.overrides, args.multirun)
    except (BadInput, ConfigError) as exc:
        fail(str(exc))  # main() stops the prestarted workers
    if plan.pending is None:  # a plan still being checked on the workers: they have the kernel, cached
        prepare_kernel()
    if not args.multirun:
        launch(argv)
        _hold_servers()
        outcome = last_outcome[0] if last_outcome else None
        if outcome is not None and outcome.status not in ("skipped",):
            emit(f"{outcome.name}: {outcome.status}" + (f" ({outcome.reason})" if outcome.reason else ""))
        if outcome is not None and outcome.run_dir:
            emit(f"results: {outcome.run_dir}")
        from dualarm.engine import exit_code

        raise SystemExit(exit_code([outcome] if outcome else [], 1))
    try:
        code = _run_hydra_sweep(argv, plan, hydra_ovs, "dualarm")
    except (BadInput, ConfigError) as exc:
        fail(str(exc))  # main() stops the prestarted workers
    _hold_servers()
    global _quick_exit
    _quick_exit = _launcher(hydra_ovs) == "dualarm" and not any(j.rerun.mode == "serve" for j in plan.jobs)
    _quick_exit = _quick_exit and code != EXIT_INTERRUPTED  # after Ctrl-C: multiprocessing's own clean-up at exit
    raise SystemExit(code)


#: Set by :func:`main` after a sweep that left nothing running in this process (the
#: engine's workers are gone, no Rerun server): :func:`console_main` may then skip the
#: interpreter's teardown.
_quick_exit = False


def console_main() -> None:
    """The ``dualarm`` command: :func:`main`; after a sweep, the process ends without its teardown.

    Tearing down an interpreter that planned a 1,008-run sweep (Hydra's configs, the
    plan, the outcomes) took 0.5 s, after the summary was printed. Once a sweep through
    the engine is over, every file is written and closed and the workers have exited, so
    the command flushes its output and logging and ends with :func:`os._exit`. Any other
    command (one run, ``--help``, another launcher) exits normally.
    """
    try:
        _interruptible("dualarm", main, "interrupted")  # a Ctrl-C before the sweep: nothing ran
        code: Any = 0
    except SystemExit as exc:
        if not _quick_exit:
            raise
        code = exc.code
    if not _quick_exit:
        return
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a reader that went away (``dualarm -m ... | head``), a closed stream
            pass
    os._exit(code if isinstance(code, int) else (0 if code is None else 1))


def _one_blas_thread() -> None:
    """Keep numpy's OpenBLAS to this thread in a command's process (set before numpy loads).

    The command plans and writes; its workers compute. While it spawns them it ignores
    SIGINT with the signal blocked in this thread (:mod:`dualarm.engine.execution`), and the
    kernel hands a Ctrl-C to any thread that does not block it: OpenBLAS's idle threads would
    take it, and it would be lost. (pyarrow's jemalloc thread blocks every signal.)
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _interruptible(
    prog: str, run: Any, say: str = "interrupted; the same command resumes (complete runs are kept)"
) -> None:
    """Run a command's main; a Ctrl-C that its own handling does not catch (while it plans, or
    builds a report) ends it with one line ``prog: say`` and exit status 130, not a traceback."""
    _one_blas_thread()
    try:
        run()
    except KeyboardInterrupt:
        from dualarm.engine.execution import drop_prestarted

        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the exit itself is not interrupted
        drop_prestarted()
        print(f"{prog}: {say}", file=sys.stderr)
        raise SystemExit(EXIT_INTERRUPTED) from None


def study_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-study NAME``: run every block of a named study through the engine, then report it."""
    from dualarm.cli.study import main as study

    _interruptible("dualarm-study", lambda: study(argv))


def tune_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-tune PRESET --trials N``: tune a controller's gains with Optuna (see :mod:`dualarm.tune`)."""
    from dualarm.tune import main as tune

    _interruptible("dualarm-tune", lambda: tune(argv))


def compare_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-compare RUN RUN ... -o compare.rrd``: runs overlaid in one Rerun recording."""
    from dualarm.sinks.compare import main as compare

    _interruptible("dualarm-compare", lambda: compare(argv))


def report_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-report RESULTS_DIR``: build the report of a results folder (see :mod:`dualarm.report`)."""
    from dualarm.report.cli import main as report

    _interruptible("dualarm-report", lambda: sys.exit(report(argv)))


__all__ += ["BadInput", "check_writable", "describe", "plan_command", "prepare_kernel"]
