"""The ``dualarm-study`` command: a named study (:mod:`dualarm.studies.spec`) through the engine, then its report.

Every block is expanded like ``dualarm -m`` expands its overrides, the command line's
overrides appended to each; the jobs of all blocks form one plan, which runs through the
engine on every core (:func:`dualarm.engine.execution`), then the report is built. A run
of a block listed in ``expect_failure`` that fails (the paper's noise drops the object)
is reported as an expected failure: it does not make the exit status non-zero. With
``hydra/launcher=<other>`` the blocks run as Hydra multiruns through that launcher.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from dualarm.cli.compose import Planner, needs_hydra, override_key, split_hydra
from dualarm.cli.dualarm import check_hydra_settings, prepare_kernel, recordings_rule, run_plan, run_through_hydra
from dualarm.cli.errors import EXIT_INTERRUPTED, BadInput, describe, fail
from dualarm.cli.outputs import check_writable
from dualarm.engine.plan import Plan, check_cpu
from dualarm.engine.processes import RESUMES, drop_prestarted
from dualarm.locations import EXPERIMENTS_DIR
from dualarm.params import ConfigError
from dualarm.store.files import atomic_file
from dualarm.studies.spec import Study, StudyError, load_study

PROG = "dualarm-study"


def _first_seed(planner, override: str) -> int:
    """The first seed of a ``sim.seed=...`` override (a value, a range or a list)."""
    o = planner.parse(override)
    if o.is_sweep_override():
        return int(next(iter(o.sweep_iterator())))
    return int(o.get_value_element_as_str())


def check_seeds(extra: Sequence[str], n_seeds: int | None) -> None:
    """``--n-seeds`` and ``sim.seed`` on the command line both set the seeds: refused (neither would win silently)."""
    given = [o for o in extra if override_key(o) == "sim.seed"]
    if n_seeds is not None and given:
        raise BadInput(f"--n-seeds {n_seeds} and {given[0]} both set the seeds of every block; give one of them")


def with_seeds(planner, overrides: Sequence[str], n_seeds: int) -> list[str]:
    """A block's overrides with its ``sim.seed`` sweep replaced by ``n_seeds`` consecutive seeds."""
    seeds = [o for o in overrides if override_key(o) == "sim.seed"]
    try:
        first = _first_seed(planner, seeds[0]) if seeds else 0
    except Exception as exc:
        raise BadInput(f"{seeds[0]}: {describe(exc)}") from None
    rest = [o for o in overrides if override_key(o) != "sim.seed"]
    return [*rest, f"sim.seed=range({first},{first + n_seeds})"]


def study_overrides(study: Study, extra: Sequence[str], out: str, force: bool) -> tuple[list[str], list[str]]:
    """The overrides every job of a study gets: (Hydra's own, the task's), from the command line's."""
    return split_hydra([f"study={study.name}", f"out_root={out}", *(["force=true"] if force else []), *extra])


def plan_study(
    study: Study, extra: Sequence[str], out: str, force: bool, n_seeds: int | None, pl: Planner,
    workers: int | None = None, prestart: bool = False,
):  # fmt: skip
    """The plan of every block of a study.

    With ``prestart``, a study large enough for the engine's workers starts them as soon as its
    jobs are counted, so that they load the kernel while this process composes and validates the
    jobs, and they check the paths (this process then never loads numba); the plan is confirmed
    (:meth:`Plan.confirm`) before the first run.

    Returns
    -------
    plan : Plan
    hydra_overrides : list of str
    blocks : dict
        ``block -> (the overrides of its sweep, the task overrides of each of its jobs)``.
    """
    from dualarm.cli.dualarm import maybe_prestart
    from dualarm.engine.processes import check_paths, prestarted
    from dualarm.model import cache

    check_seeds(extra, n_seeds)
    hydra_ovs, common_task = study_overrides(study, extra, out, force)
    jobs, scenarios, expected, per_block = [], [], [], {}
    for block, ovs in study.blocks.items():
        ovs = with_seeds(pl, ovs, n_seeds) if n_seeds is not None else list(ovs)
        block_jobs = pl.expand([*ovs, *common_task], multirun=True)
        per_block[block] = ([*ovs, *common_task], block_jobs)
        jobs += block_jobs
        scenarios += [block] * len(block_jobs)
        expected += [block in study.expect_failure] * len(block_jobs)
    block_ovs = [o for ovs in study.blocks.values() for o in ovs]
    if prestart and not needs_hydra(hydra_ovs):
        maybe_prestart(len(jobs), [*block_ovs, *common_task], hydra_ovs, workers)
    # with no compiled kernel cached yet the workers would first compile for ~20 s: then checked here
    defer = prestarted() and cache.index_current()
    planned = pl.plan(jobs, hydra_ovs, scenarios=scenarios, expected=expected,
                      reach=check_paths if defer else None, defer=defer)  # fmt: skip
    plan = recordings_rule(planned, [*block_ovs, *common_task], PROG)
    app, _, _ = pl.resolve(jobs[0], hydra_ovs)
    check_writable(plan.study_dirs)
    plan.check(app.limits)
    if needs_hydra(hydra_ovs):
        check_hydra_settings(pl, jobs[0], hydra_ovs, multirun=True)
    return plan, hydra_ovs, per_block


def study_runs(study: Study, pl: Planner) -> int:
    """The runs a study plans: its blocks' jobs; for a margins study, every value of its coarse grid and of its
    first refinement with their seeds, for every controller and parameter (runs the grids share are planned once
    each and skipped the second time; a second refinement, only where the first found the crossing at one of its
    ends, comes on top)."""
    if study.margins is not None:
        from dualarm.studies.margins import Spec

        spec = Spec.from_mapping(study.margins)
        per = spec.points * spec.seeds + spec.refine_points * spec.refine_seeds
        return len(spec.controllers) * len(spec.parameters) * per
    return sum(len(pl.expand(list(ovs), multirun=True)) for ovs in study.blocks.values())


def main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-study NAME [OVERRIDES] [--jobs N] [--n-seeds N] [--force] [--dry-run] [--list]``."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run a named study (experiments/NAME.yaml) through the engine into OUT/NAME/, then build its "
        "report (OUT/NAME/report/report.html).",
        epilog="Extra overrides apply to every block, e.g. sim.duration=8 or rerun=save. Exit status: 0 ok (expected "
        "failures included), 1 a run raised an error, 2 bad input, 3 unexpected failed runs.",
    )
    parser.add_argument("name", nargs="?", help="study name (experiments/NAME.yaml) or a study file")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides added to every block")
    parser.add_argument("--out", default="results", help="results root (default: results)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per core)")
    parser.add_argument("--force", action="store_true", help="re-run runs that are already complete")
    parser.add_argument("--experiments", default=None, help=f"folder of study files (default: {EXPERIMENTS_DIR})")
    parser.add_argument("--no-report", action="store_true", help="do not build the report at the end")
    parser.add_argument("--dry-run", action="store_true", help="plan and validate every run, print the plan, exit")
    parser.add_argument("--list", action="store_true", help="list the known studies and exit")
    parser.add_argument("--batched", action="store_true", help=argparse.SUPPRESS)  # every study is, now
    parser.add_argument(
        "--n-seeds", type=int, default=None, metavar="N",
        help="run N consecutive seeds from each block's first one instead of its sim.seed sweep",
    )  # fmt: skip
    args = parser.parse_intermixed_args(argv)
    folder = Path(args.experiments) if args.experiments else EXPERIMENTS_DIR
    if args.name is not None and not args.name.strip():
        fail("the study name is empty; give a study (dualarm-study --list) or a study file", prog=PROG)
    if args.list or not args.name:
        pl = Planner()
        for path in sorted(folder.glob("*.yaml")):
            try:
                study = load_study(str(path))
                print(f"{path.stem} ({study_runs(study, pl):,} runs): {study.summary}")
            except (StudyError, BadInput, ConfigError) as exc:
                print(f"{path.stem}: (unreadable: {exc})")
        return
    if args.batched:
        print(f"{PROG}: --batched is no longer needed: every study runs in batches on the engine", file=sys.stderr)
    if args.n_seeds is not None and args.n_seeds < 1:
        fail(f"--n-seeds: must be >= 1, got {args.n_seeds}", prog=PROG)
    if args.jobs is not None and args.jobs < 1:
        fail(f"--jobs: must be >= 1, got {args.jobs}", prog=PROG)
    try:
        study = load_study(args.name, folder)
        if study.margins is not None:
            if args.n_seeds is not None:
                fail("--n-seeds: a margins study sets its seeds in its file (margins.seeds, refine_seeds)", prog=PROG)
            raise SystemExit(_margins(study, args))
        plan, hydra_ovs, per_block = plan_study(
            study, args.overrides, args.out, args.force, args.n_seeds, Planner(), args.jobs, prestart=not args.dry_run
        )
    except (BadInput, ConfigError, StudyError) as exc:
        drop_prestarted()  # workers started for a plan that was refused
        fail(str(exc), prog=PROG)
    study_dir = plan.study_dirs[0]
    est = plan.estimate()
    print(
        f"study {study.name}: {len(plan)} runs in {len(per_block)} blocks -> {study_dir} "
        f"(about {est.seconds:.0f} s of simulation on one core)",
        flush=True,
    )
    if args.dry_run:  # each block as the command that plans exactly its jobs
        for block, (ovs, jobs) in per_block.items():
            tag = " (expected to fail)" if block in study.expect_failure else ""
            print(f"  {block}: {len(jobs)} runs{tag}: {block_command(ovs, hydra_ovs)}")
        return
    if plan.pending is None:  # a plan still being checked on the workers: they have the kernel, cached
        prepare_kernel()
    if needs_hydra(hydra_ovs):
        code = _through_hydra(per_block, plan, hydra_ovs)
    else:
        code = run_plan(plan, hydra_ovs, PROG, args.jobs, report_next=args.no_report)
    if not args.no_report and code in (0, 3):
        build_report(study_dir)
    global quick_exit
    serving = any(j.rerun.mode == "serve" for j in plan.jobs)  # a Rerun server holds the process open
    quick_exit = code != EXIT_INTERRUPTED and not needs_hydra(hydra_ovs) and not serving
    raise SystemExit(code)


#: Set by :func:`main` after a study that ran through the engine and left nothing running in this process:
#: the console command (:func:`dualarm.cli.study_main`) may then skip the interpreter's teardown.
quick_exit = False


def block_command(overrides: Sequence[str], hydra_ovs: Sequence[str]) -> str:
    """The ``dualarm -m`` command line of one block (its overrides with the study's own and the command line's)."""
    return "dualarm -m " + " ".join(shlex.quote(o) for o in [*overrides, *hydra_ovs])


def _margins(study: Study, args: argparse.Namespace) -> int:
    """Run a margins study (:mod:`dualarm.studies.margins`): the coarse grid, then the refinement, then the report."""
    from dualarm.engine import Progress, execute, exit_code, summary
    from dualarm.report.load import load
    from dualarm.studies import margins

    spec = margins.Spec.from_mapping(study.margins)
    pl = Planner()
    hydra_ovs, common_task = study_overrides(study, args.overrides, args.out, args.force)
    first = margins.coarse(spec)
    plan = pl.plan([[*o, *common_task] for _, o in first.jobs], hydra_ovs)
    study_dir = plan.study_dirs[0]
    check_writable(plan.study_dirs)
    app, _, _ = pl.resolve(first.jobs[0][1], hydra_ovs)
    plan.check(app.limits)
    n_par, n_ctl = len(spec.parameters), len(spec.controllers)
    refine = margins.REFINE_ROUNDS * n_par * n_ctl * spec.refine_points * spec.refine_seeds
    per_run = plan.estimate().seconds / len(plan)  # the refinement's runs are the coarse grid's kind
    check_cpu(per_run * (len(plan) + refine), app.limits, plan.jobs,
              what=f"the margins search ({len(plan):,} coarse runs and up to {refine:,} more)")  # fmt: skip
    print(
        f"study {study.name}: robustness margins of {n_ctl} controllers in {n_par} parameters -> {study_dir}\n"
        f"  coarse grid: {len(plan)} runs ({spec.points} values x {spec.seeds} seeds each); then up to "
        f"{refine:,} more where P(drop) crosses {spec.level:g}",
        flush=True,
    )
    if args.dry_run:
        for p in spec.parameters:
            print(f"  {p.name}: {p.set} over {p.range[0]:g}..{p.range[1]:g} ({p.scale}) with {' '.join(p.overrides)}")
        return 0
    try:
        with atomic_file(study_dir / margins.SPEC_FILE) as tmp:  # a kill leaves the old spec or the new one
            tmp.write_text(spec.to_json())
    except OSError as exc:
        fail(f"--out: cannot write {study_dir / margins.SPEC_FILE} ({exc.strerror or exc})", prog=PROG)
    prepare_kernel()
    outcomes = []
    t0 = time.perf_counter()

    def run_stage(label: str, stage: margins.Stage) -> None:
        jobs = [[*o, *common_task] for _, o in stage.jobs]
        # past its margin a run is meant to drop the object: an expected failure, counted, not listed
        plan = pl.plan(jobs, hydra_ovs, scenarios=[s for s, _ in stage.jobs], expected=[True] * len(jobs))
        print(f"{PROG}: {label}: {len(plan)} runs", flush=True)
        result = execute(plan, args.jobs, progress=Progress(len(plan), show_expected=False))
        outcomes.extend(result.outcomes)

    def read_runs():
        return load(study_dir).runs

    try:
        table = margins.search(spec, run_stage, read_runs)
    except KeyboardInterrupt:
        print(f"{PROG}: {RESUMES}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(summary(outcomes, time.perf_counter() - t0), flush=True)
    for _, r in table.iterrows():
        print(f"  {r['parameter']:>22} {r['controller']:>8}: critical {r['text']} ({r['runs']} runs)")
    print(f"results: {study_dir}", flush=True)
    if not args.no_report:
        build_report(study_dir)
    return exit_code(outcomes)


def _through_hydra(per_block: dict, plan: Plan, hydra_ovs: Sequence[str]) -> int:
    """The blocks as Hydra multiruns through another launcher (joblib, Ray, submitit)."""
    code = 0
    for block, (ovs, jobs) in per_block.items():
        sub = Plan([j for j in plan.jobs if j.scenario == block])
        code = max(code, run_through_hydra(["-m", *ovs, *hydra_ovs], sub, hydra_ovs, jobs, PROG))
    return code


def build_report(study_dir: Path) -> None:
    """Build the study's report; a report problem is one warning line (the runs are written)."""
    from dualarm.report import build_report as build

    try:
        out = build(study_dir)
        print(f"report: {out} (and {out.with_suffix('.html').name})", flush=True)
    except Exception as exc:
        print(f"{PROG}: warning: the report was not built: {describe(exc)}", file=sys.stderr)
