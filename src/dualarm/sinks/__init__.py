"""Where a run streams while it goes: the sink interface.

A sink is built per run by :func:`make_sink` from the ``rerun`` config group and is
driven by the runner::

    sink = make_sink(rerun_cfg, run_dir=..., run_id=..., name="circle/smc/none/seed=0", config=cfg)
    result = simulate(cfg, on_chunk=sink.on_chunk, chunk_steps=sink.chunk_steps)
    sink.close(result)

``on_chunk`` receives the new rows (shape (rows, len(dualarm.COLUMNS))) after every
chunk. A sink must never make the run fail: connection problems are one warning line.
The Rerun sink itself (entity paths, blueprint, modes) is :mod:`dualarm.sinks.rerun`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from dualarm.config import ConfigError

MODES = ("off", "save", "spawn", "connect", "serve")


@dataclass(frozen=True)
class RerunConfig:
    """The ``rerun`` group: how a run reaches the Rerun viewer.

    ``mode``: ``off``; ``save`` (``recording.rrd`` in the run folder, written as the run
    goes); ``spawn`` (a local viewer; without a display it saves instead, with one
    warning line); ``connect`` (stream to ``url``); ``serve`` (serve gRPC on 127.0.0.1 at
    the port of ``url``). ``chunk_steps`` control steps are sent per batch, and the 3D
    scene is drawn every ``scene_period`` seconds of simulated time.
    """

    mode: str = "off"
    url: str = "rerun+http://127.0.0.1:9876/proxy"
    chunk_steps: int = 1000  # control steps per batch sent to the viewer (1 s of simulated time at 1 ms)
    scene_period: float = 0.02  # [s] simulated time between two frames of the 3D scene (50 per second)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError("rerun.mode", f"must be one of {', '.join(MODES)}; got {self.mode!r}")
        if self.chunk_steps < 1:
            raise ConfigError("rerun.chunk_steps", f"must be >= 1, got {self.chunk_steps}")
        if not self.scene_period > 0:
            raise ConfigError("rerun.scene_period", f"must be > 0 s, got {self.scene_period}")
        if self.mode in ("connect", "serve"):
            parse_url(self.url)  # raises ConfigError on a malformed URL


def parse_url(url: str) -> tuple[str, int]:
    """Host and port of a Rerun gRPC URL such as ``rerun+http://127.0.0.1:9876/proxy``.

    Raises
    ------
    ConfigError
        If the scheme is not ``rerun://``, ``rerun+http://`` or ``rerun+https://``, or
        the URL has no host, or the path is not ``/proxy``.
    """
    parts = urlsplit(url)
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https") or not parts.hostname or parts.path != "/proxy":
        raise ConfigError(
            "rerun.url",
            f"must look like rerun+http://127.0.0.1:9876/proxy (rerun[+http[s]]://host:port/proxy); got {url!r}",
        )
    try:
        port = parts.port
    except ValueError:
        raise ConfigError("rerun.url", f"has an invalid port: {url!r}") from None
    if port is None:
        port = 443 if parts.scheme == "rerun+https" else 9876
    return parts.hostname, port


class NullSink:
    """The ``off`` sink: nothing is streamed and the run is not chunked."""

    chunk_steps: int | None = None

    def on_chunk(self, rows: np.ndarray) -> None:
        """Ignore the rows."""

    def close(self, result: Any) -> None:
        """Nothing to close."""


def make_sink(cfg: RerunConfig, run_dir: Path, run_id: str, name: str, config: Any) -> Any:
    """Build the sink for one run.

    Parameters
    ----------
    cfg : RerunConfig
        The ``rerun`` group.
    run_dir : path
        The run's folder (``save`` writes ``recording.rrd`` there).
    run_id : str
        The run's unique id; also the Rerun recording id.
    name : str
        The run's choices, e.g. ``"square/smc/payload_step/seed=0"``; the recording name.
    config : dualarm.Config
        The run's configuration (geometry, time step, squeeze force).

    Returns
    -------
    NullSink or dualarm.sinks.rerun.RerunSink
        A :class:`NullSink` for ``mode=off``. Never raises for an unreachable viewer:
        the sink then warns once and stops streaming.
    """
    if cfg.mode == "off":
        return NullSink()
    from dualarm.sinks.rerun import RerunSink

    return RerunSink(cfg, Path(run_dir), run_id, name, config)
