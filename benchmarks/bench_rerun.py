"""Cost of saving a Rerun recording: ``rerun=save`` against ``rerun=off`` on the default 5 s run.

Run from the repository root::

    python benchmarks/bench_rerun.py              # 15 interleaved repeats of each
    python benchmarks/bench_rerun.py --repeats 5  # quicker

Two measurements, each the median over ``--repeats`` repeats, in the same session, the
``off`` and ``save`` repeats interleaved so that the load of a shared machine hits both
alike (the first run of each is a warm-up and is dropped):

1. **The run** (the issue's figure): :func:`dualarm.runner.run_one` of ``Config()`` into
   a temporary folder, i.e. what one ``dualarm`` run does: reachability check, sink,
   ``simulate``, ``sink.close``, Parquet time series and metrics. With ``save`` this
   also writes ``recording.rrd`` (time series at every control step, 3D scene every
   10 ms, blueprint) as the run goes.
2. **The simulation alone**: ``make_sink`` + ``simulate`` + ``sink.close``, no Parquet.
   The kernel takes ~7 ms of the ~25 ms of a ``simulate`` call, so this ratio shows
   Rerun's fixed cost per recording (file, blueprint, footer) and per batch.

For each, prints the wall-clock median of off and save [ms], their ratio, and the CPU
time of the whole process (all threads: Rerun encodes and writes in background threads)
per run. The target (issue 4) is a wall-clock ratio below 1.25 for the run.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dualarm import Config, simulate
from dualarm.runner import run_one
from dualarm.sinks import RerunConfig, make_sink

TARGET = 1.25  # issue 4: save costs less than 25 % over off on the default 5 s run


def _timed(fn: Callable[[], object]) -> tuple[float, float]:
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def measure(repeats: int, root: Path) -> dict[str, dict[str, np.ndarray]]:
    cfg = Config()
    modes = {"off": RerunConfig(mode="off"), "save": RerunConfig(mode="save")}
    out: dict[str, dict[str, list]] = {"run": {m: [] for m in modes}, "simulate": {m: [] for m in modes}}

    def whole(mode: str, k: int) -> None:
        run_one(cfg, root / "run", name=f"{mode}{k}", rerun=modes[mode], force=True)

    def sim_only(mode: str, k: int) -> None:
        sink = make_sink(modes[mode], root / "sim" / f"{mode}{k}", f"{mode}{k}", "circle/smc/none/seed=0", cfg)
        sink.close(simulate(cfg, on_chunk=sink.on_chunk, chunk_steps=sink.chunk_steps))

    for k in range(repeats + 1):  # k = 0: warm-up (numba cache load, Rerun start-up)
        for what, fn in (("run", whole), ("simulate", sim_only)):
            for mode in modes:
                t = _timed(lambda: fn(mode, k))  # noqa: B023 - called at once
                if k > 0:
                    out[what][mode].append(t)
    return {what: {m: np.array(v) for m, v in d.items()} for what, d in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench-rerun-"))
    try:
        res = measure(args.repeats, root)
        rrd = next((root / "run").glob("save*/recording.rrd"))
        print(f"default 5 s run (Config()), {args.repeats} interleaved repeats, medians")
        for what, label in (("run", "run_one (sim + Parquet)"), ("simulate", "simulate + sink only")):
            off, save = (np.median(res[what][m], axis=0) * 1e3 for m in ("off", "save"))
            ratio = save[0] / off[0]
            print(
                f"{label:25s} off {off[0]:7.1f} ms  save {save[0]:7.1f} ms  ratio {ratio:.2f} "
                f"(overhead {100 * (ratio - 1):+.0f} %)   CPU off {off[1]:.1f} ms, save {save[1]:.1f} ms"
            )
        ratio = np.median(res["run"]["save"][:, 0]) / np.median(res["run"]["off"][:, 0])
        print(f"recording.rrd: {rrd.stat().st_size / 1e6:.2f} MB")
        print(f"target: run ratio < {TARGET}: {'met' if ratio < TARGET else 'NOT met'}")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
