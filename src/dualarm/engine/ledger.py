"""The ledger of a sweep: the outcomes of its jobs, shared through the file system.

Jobs that run outside the sweep's own process (Hydra's joblib, Ray or submitit
launchers) report their :class:`~dualarm.engine.progress.Outcome` by writing a small JSON
file into the sweep's ledger folder, named by :data:`LEDGER_ENV`; the process that
launched the sweep reads it for the summary and the exit status. The engine's own
launcher writes one file per unit of jobs.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from collections.abc import Sequence
from pathlib import Path

from dualarm.engine.progress import Outcome
from dualarm.io import HOST, pid_alive
from dualarm.locations import LOGS_DIR

#: Environment variable naming the ledger folder of the current sweep.
LEDGER_ENV = "DUALARM_LEDGER"
PREFIX = "ledger-"


class Ledger:
    """The outcomes of one sweep, in a folder shared by its workers.

    Parameters
    ----------
    path : path
        The ledger folder. A file ``total`` holds the number of jobs planned.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @classmethod
    def create(cls, total: int | None = None, root: str | Path | None = None) -> Ledger:
        """A new ledger folder in ``root`` (named after this host and process), exported in :data:`LEDGER_ENV`.

        Local and loky workers inherit the environment, and so do SLURM jobs when
        ``root`` is on a shared file system (the results folder, say).
        """
        if root is not None:
            Path(root).mkdir(parents=True, exist_ok=True)
        ledger = cls(tempfile.mkdtemp(prefix=f"{PREFIX}{HOST}-{os.getpid()}-", dir=root))
        if total is not None:
            (ledger.path / "total").write_text(str(total))
        os.environ[LEDGER_ENV] = str(ledger.path)
        return ledger

    @classmethod
    def from_env(cls) -> Ledger | None:
        """The ledger of the sweep this process works for, if any."""
        path = os.environ.get(LEDGER_ENV)
        return cls(path) if path and Path(path).is_dir() else None

    @property
    def total(self) -> int | None:
        """Number of jobs planned, if known."""
        try:
            return int((self.path / "total").read_text())
        except (OSError, ValueError):
            return None

    def record(self, outcomes: Sequence[Outcome]) -> None:
        """Add outcomes (one file, written atomically; their metrics stay in the study's table).

        A ledger that cannot be written (a full disk) loses only the sweep's summary of
        these outcomes, never a run: one warning line, and the sweep goes on.
        """
        final = self.path / f"{time.time_ns()}-{os.getpid()}-{uuid.uuid4().hex[:6]}.json"
        tmp = final.with_suffix(".part")
        try:
            tmp.write_text(json.dumps([o.brief() for o in outcomes]))
            os.replace(tmp, final)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            why = exc.strerror or exc
            print(f"dualarm: warning: the sweep's summary could not record {len(outcomes)} run(s) ({why})",
                  file=sys.stderr)  # fmt: skip

    def outcomes(self) -> list[Outcome]:
        """Every outcome recorded, in the order they were recorded."""
        out = []
        for path in sorted(self.path.glob("*.json")):
            try:
                out += [Outcome(**o) for o in json.loads(path.read_text())]
            except (OSError, ValueError, TypeError):
                continue
        return out

    def remove(self) -> None:
        """Delete the ledger folder and unset :data:`LEDGER_ENV`."""
        shutil.rmtree(self.path, ignore_errors=True)
        if os.environ.get(LEDGER_ENV) == str(self.path):
            del os.environ[LEDGER_ENV]


def remove_dead(study_dir: str | Path) -> None:
    """Remove the ledgers of sweeps of this host whose process is gone."""
    folder = Path(study_dir) / LOGS_DIR
    if not folder.is_dir():
        return
    for path in folder.glob(f"{PREFIX}{HOST}-*"):
        pid = path.name[len(PREFIX) + len(HOST) + 1 :].split("-", 1)[0]
        if pid.isdigit() and not pid_alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)
