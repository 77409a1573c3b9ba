"""The Hydra app: ``@hydra.main`` and the task function every Hydra launcher calls.

With the default launcher (``hydra/launcher=dualarm``, :mod:`hydra_plugins.dualarm_launcher`)
a sweep never calls the task function: the launcher runs the whole plan through the engine.
The task function runs a single run (``dualarm`` without ``-m``), and every job of a sweep
under Hydra's other launchers (basic, joblib, Ray, submitit): it builds the job's
:class:`~dualarm.engine.Job` from the composed config, exactly as the planner does, runs
it through the engine in its own process, and reports its outcome to the sweep's ledger.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

import hydra
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from dualarm.cli.compose import cached_plan, make_job
from dualarm.cli.errors import describe, fail
from dualarm.cli.schema import to_app_config
from dualarm.config import ConfigError, KinematicsError
from dualarm.engine.ledger import Ledger
from dualarm.engine.progress import Outcome
from dualarm.locations import CONF_DIR, CONFIG_NAME

#: The outcome of the single run this process made (read by :func:`dualarm.cli.main`).
last_outcome: list[Outcome] = []
#: File of a ledger folder that maps run ids to their planned folder names.
NAMES = "names.json"


def _job_of(cfg: DictConfig, task: Sequence[str], hydra_ovs: Sequence[str]):
    """The job Hydra composed: from this process's plan, else built from ``cfg`` as the planner does."""
    plan = cached_plan(hydra_ovs, [list(task)])
    if plan is not None:
        return plan.jobs[0]
    hc = HydraConfig.get()
    app = to_app_config(cfg)
    from dualarm.cli.compose import override_key

    values = sorted(
        o.lstrip("+") for o in task if "." in override_key(o) and override_key(o).split(".")[0] in _groups()
    )
    runtime = {k: str(v) for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    job = make_job(app, values, runtime, task)
    ledger = Ledger.from_env()
    if ledger is not None:  # the sweep's plan: the folder (a collision adds the hash), block, expectation
        try:
            planned = json.loads((ledger.path / NAMES).read_text()).get(job.run_id)
        except (OSError, ValueError):
            planned = None
        if planned:
            from dataclasses import replace

            job = replace(job, name=planned["name"], scenario=planned["scenario"], expect_failure=planned["expect"])
    return job


def _groups() -> tuple[str, ...]:
    from dualarm.cli.schema import GROUPS

    return GROUPS


@hydra.main(config_path=str(CONF_DIR), config_name=CONFIG_NAME, version_base="1.3")
def app(cfg: DictConfig) -> Outcome:
    """One job: build it, run it (or skip it) through the engine, report it. Never raises in a sweep."""
    from dualarm.engine.execution import finish_study
    from dualarm.engine.progress import failure_line
    from dualarm.engine.worker import run_unit

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    task = list(hc.overrides.task)
    hydra_ovs = list(hc.overrides.hydra)
    try:
        job = _job_of(cfg, task, hydra_ovs)
        from dualarm.engine.execution import complete_index, is_complete

        if not job.force and is_complete(job, complete_index(job.study_dir).get(job.run_id)):
            outcome = Outcome(
                job.name, str(job.run_dir), "skipped", "complete", 0.0, job.expect_failure, str(job.study_dir)
            )
        else:
            (outcome,) = run_unit([job])
        if not multirun:
            finish_study(job.study_dir)
    except (ConfigError, KinematicsError) as exc:
        if not multirun:
            fail(describe(exc))
        outcome = Outcome(" ".join(task), "", "invalid", describe(exc))
    if multirun:  # the sweeper adds the outcome to the sweep's ledger, from the JobReturn
        line = failure_line(outcome) if outcome.status in ("failed", "error", "invalid") else None
        print(line or f"{outcome.name}: {outcome.status} {outcome.seconds:.1f} s", flush=True)
    elif outcome.status in ("failed", "error", "invalid"):
        print(failure_line(outcome), flush=True)
    if not multirun:
        last_outcome[:] = [outcome]
    return outcome


def launch(argv: Sequence[str]) -> None:
    """Run the Hydra app on ``argv`` in this process (Hydra reads ``sys.argv``)."""
    saved = sys.argv
    sys.argv = [saved[0] if saved else "dualarm", *argv]
    try:
        GlobalHydra.instance().clear()
        app()
    except ValueError as exc:  # Hydra's check of its own flags (e.g. -m with --cfg)
        if not str(exc).startswith("Only one of"):
            raise
        fail(str(exc))
    finally:
        sys.argv = saved
        GlobalHydra.instance().clear()


def write_names(ledger: Ledger, plan) -> None:
    """Give the jobs of other launchers what the plan says of them: folder, block, expected failure."""
    planned = {j.run_id: {"name": j.name, "scenario": j.scenario, "expect": j.expect_failure} for j in plan.jobs}
    (ledger.path / NAMES).write_text(json.dumps(planned))
