"""Where a run streams while it goes: the sink interface.

A sink is built per run by :func:`make_sink` from the ``rerun`` config group and is
driven by the runner::

    sink = make_sink(rerun_cfg, run_dir=..., run_id=..., name="circle/smc/none/seed=0", config=cfg)
    result = simulate(cfg, on_chunk=sink.on_chunk, chunk_steps=sink.chunk_steps)
    sink.close(result)

``on_chunk`` receives the new rows (shape (rows, len(dualarm.COLUMNS))) after every
chunk. A sink must never make the run fail: connection problems are one warning line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dualarm.config import ConfigError


@dataclass(frozen=True)
class RerunConfig:
    """The ``rerun`` group: how a run reaches the Rerun viewer.

    ``mode``: ``off``; ``save`` (a ``.rrd`` in the run folder, written as the run goes);
    ``spawn`` (a local viewer); ``connect`` (stream to ``url``); ``serve`` (serve gRPC on
    127.0.0.1). ``chunk_steps`` control steps are sent per batch.
    """

    mode: str = "off"
    url: str = "rerun+http://127.0.0.1:9876/proxy"
    chunk_steps: int = 250  # control steps per batch sent to the viewer (0.25 s at 1 ms)

    def __post_init__(self) -> None:
        modes = ("off", "save", "spawn", "connect", "serve")
        if self.mode not in modes:
            raise ConfigError("rerun.mode", f"must be one of {', '.join(modes)}; got {self.mode!r}")
        if self.chunk_steps < 1:
            raise ConfigError("rerun.chunk_steps", f"must be >= 1, got {self.chunk_steps}")


class NullSink:
    """The ``off`` sink: nothing is streamed and the run is not chunked."""

    chunk_steps: int | None = None

    def on_chunk(self, rows: np.ndarray) -> None:
        """Ignore the rows."""

    def close(self, result: Any) -> None:
        """Nothing to close."""


def make_sink(cfg: RerunConfig, run_dir: Path, run_id: str, name: str, config: Any) -> Any:
    """Build the sink for one run (the ``off`` mode gives a :class:`NullSink`)."""
    if cfg.mode == "off":
        return NullSink()
    raise NotImplementedError(f"rerun.mode={cfg.mode} is not implemented yet")
