"""The command line: ``dualarm``, ``dualarm-study``, ``dualarm-tune``, ``dualarm-report``, ``dualarm-compare``.

Hydra lives here and in ``hydra_plugins/`` only, used through its public API
(:mod:`dualarm.cli.loader`). Each command is a module: :mod:`~dualarm.cli.dualarm`,
:mod:`~dualarm.cli.study`, :mod:`~dualarm.cli.tune`, :mod:`~dualarm.cli.report`,
:mod:`~dualarm.cli.compare`; this module holds their console entry points. Every command
refuses bad input in one line with exit status 2 (:mod:`~dualarm.cli.errors`), and ends a
Ctrl-C outside the engine's own handling in one line with status 130.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from dualarm.engine.processes import interruptible


def console_main() -> None:
    """``dualarm``: one run, or a sweep with ``-m`` (:mod:`dualarm.cli.dualarm`)."""
    from dualarm.cli.dualarm import console_main as dualarm

    dualarm()


def main(argv: Sequence[str] | None = None) -> None:
    """``dualarm ARGV`` in this process (:func:`dualarm.cli.dualarm.main`)."""
    from dualarm.cli.dualarm import main as dualarm

    dualarm(argv)


def study_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-study NAME``: run every block of a named study through the engine, then report it.

    As the console command (``argv`` None), a study that ran through the engine ends without the
    interpreter's teardown, as ``dualarm -m`` does (:func:`dualarm.cli.dualarm.console_main`).
    """
    from dualarm.cli import study

    if argv is not None:
        interruptible("dualarm-study", lambda: study.main(argv))
        return
    try:
        interruptible("dualarm-study", lambda: study.main(argv))
        code: object = 0
    except SystemExit as exc:
        if not study.quick_exit:
            raise
        code = exc.code
    if study.quick_exit:
        from dualarm.cli.dualarm import exit_now

        exit_now(code)


def tune_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-tune PRESET --trials N``: tune a controller's gains with Optuna (see :mod:`dualarm.studies.tune`)."""
    from dualarm.cli import tune

    interruptible("dualarm-tune", lambda: tune.main(argv), tune.RESUMES)


def compare_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-compare RUN RUN ... -o compare.rrd``: runs overlaid in one Rerun recording."""
    from dualarm.cli.compare import main as compare

    interruptible("dualarm-compare", lambda: compare(argv))


def report_main(argv: Sequence[str] | None = None) -> None:
    """``dualarm-report RESULTS_DIR``: build the report of a results folder (see :mod:`dualarm.report`)."""
    from dualarm.cli.report import main as report

    interruptible("dualarm-report", lambda: sys.exit(report(argv)))


__all__ = ["compare_main", "console_main", "main", "report_main", "study_main", "tune_main"]
