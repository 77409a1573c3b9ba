"""Keeping numba's on-disk cache honest across files.

numba keys a cached compiled function on its own source file only. A function that
inlines code from other files (the step loop and the control laws inline the arm
functions of :mod:`dualarm.model.arm`; the metrics read the column indices of
:mod:`dualarm.kernel`) would keep running the old code after those files changed. A module
with such functions calls :func:`drop_if_stale` at its top, before they are compiled: when
the files it depends on changed since its cache was written, its cache files are removed,
and numba compiles them again.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any


def cache_dir(probe: Callable[..., Any]) -> Path | None:
    """The folder numba caches the functions of ``probe``'s module in (numba's own locator), or None."""
    try:
        from numba.core.caching import _CacheImpl  # numba's locator; private, hence the fallback

        return Path(_CacheImpl(probe)._locator.get_cache_path())
    except Exception:
        return None


def drop_if_stale(probe: Callable[..., Any], depends_on: Sequence[str | Path]) -> None:
    """Remove the cached compiled functions of ``probe``'s module if a file they inline changed.

    Parameters
    ----------
    probe : function
        Any plain function defined in the calling module (it locates the module's cache).
    depends_on : sequence of path
        The other source files the module's compiled functions inline.
    """
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return
    folder = cache_dir(probe)
    if folder is None or not folder.is_dir():
        return
    digest = hashlib.sha256(b"".join(Path(p).read_bytes() for p in depends_on)).hexdigest()
    stem = Path(probe.__code__.co_filename).stem
    stamp = folder / f"{stem}.depends.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    for path in folder.glob(f"{stem}.*.nb[ic]"):
        path.unlink(missing_ok=True)
    try:
        stamp.write_text(digest)
    except OSError:
        pass
