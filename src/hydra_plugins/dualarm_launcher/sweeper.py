"""The sweeper: Hydra's basic sweeper, with a batch check that plans the sweep once.

Hydra's :class:`BasicSweeper` checks a batch by composing every job
(``validate_batch_is_legal``), and its basic launcher then composes every job again. Here
the check is dualarm's planner (:mod:`dualarm.cli.compose`): each combination of choices
is composed once, and the plan is kept for the launcher. When the ``dualarm`` command
already planned the same sweep before starting Hydra, nothing is composed again.

Whatever the launcher (dualarm's, basic, joblib, Ray, submitit), the jobs' outcomes come
back here as Hydra ``JobReturn`` values, in the process that launched the sweep; the
sweeper adds them to the sweep's ledger (:class:`dualarm.engine.Ledger`) for its summary
and exit status, so no job has to reach the ledger from another machine.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

from hydra_plugins.dualarm_launcher import config as _stored  # noqa: F401  (stores the configs)


class DualarmSweeper(BasicSweeper):
    """:class:`BasicSweeper` whose batch check is dualarm's plan (see the module docstring)."""

    def sweep(self, arguments: list[str]) -> Any:
        from dualarm.engine import Interrupted, Ledger, Outcome

        ledger = Ledger.from_env()
        try:
            returns = super().sweep(arguments)
        except Interrupted as exc:  # Ctrl-C: what ran before it, for the summary
            if ledger is not None:
                ledger.record(exc.result.outcomes)
            raise
        if ledger is not None:
            outcomes = [r.return_value for batch in returns for r in batch]
            ledger.record([o for o in outcomes if isinstance(o, Outcome)])
        return returns

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        from dualarm.cli.compose import cached_plan, planner, remember_plan
        from dualarm.cli.errors import BadInput
        from dualarm.config import ConfigError

        hydra_ovs = list(self.config.hydra.overrides.hydra)
        try:
            plan = cached_plan(hydra_ovs, batch)
            if plan is None:
                plan = planner(self.hydra_context.config_loader).plan(batch, hydra_ovs)
                remember_plan(hydra_ovs, batch, plan)
            plan.confirm()  # e.g. the paths, checked on the engine's workers while Hydra set up
        except (BadInput, ConfigError) as exc:
            bad_input(exc)


def bad_input(exc: BaseException) -> None:
    """Bad input found inside Hydra: one line, the prestarted workers stopped, exit status 2."""
    from dualarm.engine import drop_prestarted

    drop_prestarted()
    print(f"dualarm: error: {exc}", file=sys.stderr)
    raise SystemExit(2) from None
