"""Claims: a run being simulated by a live process is not simulated again by another.

Before a worker simulates a run it creates ``<study>/.claims/<run_id>`` exclusively
(``O_CREAT | O_EXCL``), holding its host and pid; it removes the claim once the run's
row is written. Another process that finds the claim skips the run while the owner
lives, and waits for it at the end of its sweep (:func:`wait`). A claim whose owner
is gone (a process of this host that was killed) is taken over: it is renamed away
first, which only one process can do, so two processes never both take it.
Claims of other hosts cannot be checked and are honoured.
"""

from __future__ import annotations

import os
import secrets
import time
from dataclasses import dataclass
from pathlib import Path

from dualarm.io import HOST, pid_alive
from dualarm.locations import CLAIMS_DIR


@dataclass(frozen=True)
class Owner:
    """Who holds a claim."""

    host: str
    pid: int

    @property
    def alive(self) -> bool:
        """True unless the owner is a process of this host that no longer exists."""
        return self.host != HOST or pid_alive(self.pid)

    def __str__(self) -> str:
        return f"pid {self.pid}" + ("" if self.host == HOST else f" on {self.host}")


def _path(study_dir: Path, run_id: str) -> Path:
    return Path(study_dir) / CLAIMS_DIR / run_id


def owner(path: Path) -> Owner | None:
    """The owner named in a claim file, or None if it is gone or unreadable."""
    try:
        host, pid = path.read_text().split()[:2]
        return Owner(host, int(pid))
    except (OSError, ValueError):
        return None


def acquire(study_dir: Path, run_id: str) -> tuple[Path | None, Owner | None]:
    """Claim a run. Returns ``(claim, None)``, or ``(None, owner)`` if a live process holds it."""
    path = _path(study_dir, run_id)
    path.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(3):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            who = owner(path)
            if who is None:  # being written or removed right now
                time.sleep(0.01)
                continue
            if who.alive:
                return None, who
            try:  # a dead owner's claim: rename it away (only one taker succeeds), then retry
                os.rename(path, path.with_name(f".{run_id}.dead.{secrets.token_hex(3)}"))
            except FileNotFoundError:
                pass
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{HOST} {os.getpid()} {time.time():.3f}\n")
        return path, None
    who = owner(path)
    return None, who or Owner(HOST, -1)


def release(path: Path | None) -> None:
    """Remove a claim this process holds."""
    if path is not None:
        path.unlink(missing_ok=True)


def live(study_dir: Path, run_id: str) -> Owner | None:
    """The live owner of a run's claim, or None."""
    path = _path(study_dir, run_id)
    who = owner(path) if path.exists() else None
    return who if who is not None and who.alive else None


def dead(study_dir: Path) -> list[Path]:
    """Claims of this host whose process is gone, and taken-over claims."""
    folder = Path(study_dir) / CLAIMS_DIR
    if not folder.is_dir():
        return []
    out = []
    for path in folder.iterdir():
        if path.name.startswith("."):
            out.append(path)
            continue
        who = owner(path)
        if who is not None and who.host == HOST and not pid_alive(who.pid):
            out.append(path)
    return out


def wait(study_dir: Path, run_ids: list[str], poll: float = 0.25, on_wait=None) -> None:
    """Block until no live process holds a claim on any of ``run_ids``."""
    pending = list(run_ids)
    while pending:
        pending = [r for r in pending if live(study_dir, r) is not None]
        if pending:
            if on_wait is not None:
                on_wait(len(pending))
            time.sleep(poll)
