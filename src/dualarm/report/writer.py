"""A figure's PDF and SVG written by a forked child process while the report goes on.

Each format is a full drawing of the figure (matplotlib lays out every text again), so a
figure's three files cost three drawings. The page needs only the PNG (it is embedded in
``report.html``); the PDF and SVG beside it are written by a child forked from this process,
which holds the finished figure, on another core, while this process draws the next figure and
builds the rest of the report. :func:`finish` waits for the children before the report is
flushed and switched in. At most :data:`CHILDREN` children run at once (one fewer than the
cores); where ``os.fork`` is missing (not POSIX) or there is one core, the files are written
here, one after the other.

A child that fails (its exit status is not 0) has its files written again here, by
:func:`finish`, so that an error is raised where the report can report it.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Sequence
from pathlib import Path

#: Children writing at once: one fewer than the cores (this process keeps one).
CHILDREN = max(0, (os.cpu_count() or 1) - 1)

_children: list[tuple[int, Callable[[Path], None], list[Path]]] = []


def can_fork() -> bool:
    """Whether the files can be written by a forked child (POSIX, more than one core)."""
    return CHILDREN > 0 and hasattr(os, "fork") and os.name == "posix"


def write(save: Callable[[Path], None], targets: Sequence[Path]) -> None:
    """``save(target)`` for every target: in a forked child (see the module docstring), or here.

    Parameters
    ----------
    save : callable
        Writes one file (``fig.savefig(target, ...)``); it is called in the child, or here.
    targets : sequence of pathlib.Path
        The files, written in order.
    """
    targets = list(targets)
    if not targets:
        return
    if not can_fork():
        for target in targets:
            save(target)
        return
    while len(_children) >= CHILDREN:
        _reap(_children.pop(0))
    pid = os.fork()
    if pid == 0:  # the child: write, then end without the parent's teardown (no atexit, no flushed buffers)
        code = 1
        try:
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # a Ctrl-C ends it at once; the parent cleans up
            for target in targets:
                save(target)
            code = 0
        finally:
            os._exit(code)
    _children.append((pid, save, targets))


def _reap(child: tuple[int, Callable[[Path], None], list[Path]]) -> None:
    pid, save, targets = child
    _, status = os.waitpid(pid, 0)
    if status != 0:  # it failed or was killed: written here, raising what it raises
        for target in targets:
            save(target)


def finish() -> None:
    """Wait for every child; write here the files of one that failed."""
    while _children:
        _reap(_children.pop(0))


def abandon() -> None:
    """Stop every child now and wait for it (the report is being given up: its folder is removed)."""
    while _children:
        pid, _, _ = _children.pop(0)
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass
