"""A Hydra callback that builds the report when a multirun (a study or a sweep) ends.

Hydra stays at the edge: the report itself imports no Hydra. Enable it in a config::

    hydra:
      callbacks:
        report:
          _target_: dualarm.cli.callbacks.ReportCallback

The report is built in the study's results folder, ``<out_root>/<study>`` of the job
config (the engine writes the runs there; ``hydra.sweep.dir`` holds only Hydra's logs).
A config without ``out_root``/``study`` falls back to ``hydra.sweep.dir``. A report
that cannot be built (e.g. every run was interrupted) is logged as a warning: it never
turns a finished sweep into an error.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback

from dualarm.report import ReportError, build_report

log = logging.getLogger(__name__)


class ReportCallback(Callback):
    """Build ``report.md`` and ``report.html`` in ``<out_root>/<study>`` at the end of a multirun."""

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        out_root, study = config.get("out_root"), config.get("study")
        if out_root is not None and study is not None:
            study_dir = Path(str(out_root)) / str(study)
        else:
            study_dir = Path(str(config.hydra.sweep.dir))
        try:
            path = build_report(study_dir)
        except ReportError as exc:
            log.warning("report not built: %s", exc)
            return
        log.info("report written: %s", path)
