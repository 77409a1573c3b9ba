"""Cost of saving a Rerun recording: ``rerun=save`` against ``rerun=off`` on the default 5 s run.

Run from the repository root::

    python benchmarks/bench_rerun.py                 # everything (about 2 minutes)
    python benchmarks/bench_rerun.py --repeats 5     # quicker in-process figures
    python benchmarks/bench_rerun.py --no-cli        # in-process figures only

Every figure is a median over repeats in which the ``off`` and ``save`` measurements
are interleaved, so that the load of a shared machine hits both alike (warm-ups are
dropped). Four measurements:

1. **The run** (the issue's figure): :func:`dualarm.runner.run_one` of ``Config()`` into
   a temporary folder, i.e. what one ``dualarm`` run does once Python, Hydra and the
   compiled kernel are loaded: reachability check, sink, ``simulate``, ``sink.close``,
   Parquet time series and metrics. With ``save`` this also writes ``recording.rrd``
   (time series at every control step, 3D scene every 20 ms, blueprint) as the run goes.
2. **The simulation alone**: ``make_sink`` + ``simulate`` + ``sink.close``, no Parquet:
   Rerun's fixed cost per recording (file, blueprint, footer) and per batch, in ms.
3. **The whole command as a user runs it**: ``dualarm rerun=off`` and ``dualarm
   rerun=save`` (``out_root=<tmp> force=true``) as subprocesses, wall clock; this
   includes Python start-up, Hydra, loading the compiled kernel and, for ``save``,
   ``import rerun`` (about 0.25-0.3 s here).
4. **One job of a sweep**: ``dualarm -m sim.seed=0,...,N-1 rerun=off|save`` (Hydra's
   basic launcher, one process) against the same with one job; the per-job time is
   ``(T(N jobs) - T(1 job)) / (N - 1)``, so start-up and ``import rerun`` cancel out.

For (1) and (2) it prints the CPU time of the whole process per run too (all threads:
Rerun encodes, compresses and writes in a background thread). The target (issue 4) is
a wall-clock ratio below 1.25 for (1).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dualarm import Config, simulate
from dualarm.runner import run_one
from dualarm.sinks import RerunConfig, make_sink

TARGET = 1.25  # issue 4: save costs less than 25 % over off on the default 5 s run
DUALARM = Path(sys.executable).with_name("dualarm")  # the console script of this environment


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


def _command(args: list[str]) -> float:
    """Wall time [s] of one ``dualarm`` command (which must succeed)."""
    t = time.perf_counter()
    proc = subprocess.run(
        [str(DUALARM), *args], capture_output=True, text=True, env={**os.environ, "HYDRA_FULL_ERROR": "1"}
    )
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"{DUALARM} {' '.join(args)} failed ({proc.returncode}): {proc.stderr.strip()[-500:]}")
    return wall


def measure_cli(repeats: int, root: Path) -> dict[str, np.ndarray]:
    """Wall time [s] of ``dualarm rerun=<mode>`` per mode, ``repeats`` interleaved runs after one warm-up each."""
    out: dict[str, list[float]] = {"off": [], "save": []}
    for k in range(repeats + 1):
        for mode in out:
            wall = _command([f"rerun={mode}", f"out_root={root / 'cli'}", "force=true"])
            if k > 0:
                out[mode].append(wall)
    return {m: np.array(v) for m, v in out.items()}


def measure_sweep(jobs: int, repeats: int, root: Path) -> dict[str, np.ndarray]:
    """Per-job wall time [s] in a Hydra multirun of ``jobs`` jobs, per mode: (T(jobs) - T(1)) / (jobs - 1)."""
    out: dict[str, list[float]] = {"off": [], "save": []}
    for k in range(repeats):
        for mode in out:
            walls = []
            for n in (jobs, 1):
                seeds = ",".join(str(i) for i in range(n))
                walls.append(
                    _command(["-m", f"sim.seed={seeds}", f"rerun={mode}", f"out_root={root / f'sweep{k}{mode}{n}'}"])
                )
            out[mode].append((walls[0] - walls[1]) / (jobs - 1))
    return {m: np.array(v) for m, v in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="in-process repeats of (1) and (2)")
    parser.add_argument("--cli-repeats", type=int, default=7, help="repeats of the whole command (3)")
    parser.add_argument("--sweep-jobs", type=int, default=20, help="jobs of the multirun (4)")
    parser.add_argument("--sweep-repeats", type=int, default=3, help="repeats of the multirun pair (4)")
    parser.add_argument("--no-cli", action="store_true", help="skip (3) and (4), which start subprocesses")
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
        if args.no_cli:
            return
        cli = measure_cli(args.cli_repeats, root)
        off, save = (1e3 * np.median(cli[m]) for m in ("off", "save"))
        print(
            f"{'dualarm (whole command)':25s} off {off:7.0f} ms  save {save:7.0f} ms  ratio {save / off:.2f} "
            f"(overhead {save - off:+.0f} ms; {args.cli_repeats} interleaved, "
            "`dualarm rerun=<mode> out_root=<tmp> force=true`)"
        )
        sweep = measure_sweep(args.sweep_jobs, args.sweep_repeats, root)
        off, save = (1e3 * np.median(sweep[m]) for m in ("off", "save"))
        print(
            f"{'one job of a sweep':25s} off {off:7.0f} ms  save {save:7.0f} ms  ratio {save / off:.2f} "
            f"(overhead {save - off:+.0f} ms; `dualarm -m sim.seed=0,...,{args.sweep_jobs - 1} rerun=<mode>` minus a "
            f"1-job sweep, / {args.sweep_jobs - 1}; {args.sweep_repeats} repeats)"
        )
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
