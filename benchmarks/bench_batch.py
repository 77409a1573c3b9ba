"""Sweep throughput: the batched path against one process (or one Hydra job) per run.

    python benchmarks/bench_batch.py [--runs 1000] [--workers 2] [--sample 20] [--hydra-jobs 10]

1. Batched: the ``monte_carlo`` study (SMC and PD x noise and payload step, 5 s runs)
   with ``runs / 4`` seeds, through :func:`dualarm.batch.run_study_batched` on every
   core, metrics only. The wall time includes starting the worker pool.
2. Per job, measured in the same session on a small sample:
   - if the ``dualarm`` Hydra command is usable (``dualarm.cli`` importable and its
     console script next to this Python), Hydra multiruns of ``--hydra-jobs`` and of four
     times as many 5 s runs with the joblib launcher on the same cores; their difference
     gives the cost per job, their intercept the fixed start-up;
   - otherwise (or in addition), ``--sample`` separate ``python -c`` processes, each
     importing dualarm and running one ``simulate()`` of the same 5 s run: the floor of
     what a per-run job costs (process start, imports, one run), without Hydra.
   The per-job figure is extrapolated to ``--runs`` runs on the same cores.

Prints every figure; the target is the batched 1,000-run study in under 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "experiments" / "monte_carlo.yaml"
TARGET_S = 60.0  # issue 6: the 1,000-run study in under 60 s on this 2-core machine

ONE_RUN = (
    "from dualarm import Config, simulate; "
    "simulate(Config().replace(noise=dict(name='encoder', sigma=1e-4, velocity='filtered_difference'), "
    "sim=dict(seed={seed})))"
)


def batched(runs: int, workers: int, out: Path) -> tuple[float, int]:
    from dualarm.batch import load_study, run_study_batched

    study = load_study(STUDY)
    combos = len(study.controllers) * len(study.scenarios)
    n_seeds = max(1, runs // combos)
    res = run_study_batched(study, n_seeds=n_seeds, n_workers=workers, out_dir=out, progress=None)
    if res.failed:
        raise SystemExit(f"batched study had failed blocks: {res.failed}")
    return res.wall_time, res.n_runs


def per_process(sample: int, workers: int) -> float:
    """Wall time of ``sample`` one-run processes, ``workers`` at a time."""

    def one(seed: int) -> None:
        subprocess.run([sys.executable, "-c", ONE_RUN.format(seed=seed)], check=True, cwd=tempfile.gettempdir())

    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(one, range(sample)))
    return time.perf_counter() - t0


def hydra_usable() -> Path | None:
    script = Path(sys.executable).parent / "dualarm"
    if not script.exists() or importlib.util.find_spec("dualarm.cli") is None:
        return None
    return script


def hydra_multirun(script: Path, jobs: int, workers: int, out: Path) -> float:
    args = [
        str(script),
        "-m",
        "noise=encoder",
        f"sim.seed=range(0,{jobs})",
        "timeseries=false",
        f"out_root={out}",
        "study=bench",
        "hydra/launcher=joblib",
        f"hydra.launcher.n_jobs={workers}",
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, cwd=tempfile.gettempdir())
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"Hydra multirun failed ({' '.join(args)}):\n{proc.stderr[-2000:]}")
    from dualarm.io import read_metrics

    metrics, _ = read_metrics(out / "bench")
    if len(metrics) != jobs or not (metrics["status"] == "ok").all():
        raise RuntimeError(f"Hydra multirun wrote {len(metrics)} results for {jobs} jobs")
    return dt


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--sample", type=int, default=20, help="one-run processes to time")
    p.add_argument("--hydra-jobs", type=int, default=10, help="jobs of the Hydra multirun (if usable)")
    args = p.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="dualarm-bench-"))
    try:
        print(f"machine: {os.cpu_count()} cores; workers: {args.workers}; python {sys.version.split()[0]}")
        t_batch, n = batched(args.runs, args.workers, tmp / "batched")
        rate_b = n / t_batch
        verdict = "meets" if t_batch < TARGET_S else "MISSES"
        print(
            f"batched:     {n} runs of 5 s in {t_batch:.1f} s = {rate_b:.1f} runs/s"
            f" ({verdict} the {TARGET_S:.0f} s target)"
        )

        t_proc = per_process(args.sample, args.workers)
        rate_p = args.sample / t_proc
        print(
            f"per process: {args.sample} one-run `python -c` processes ({args.workers} at a time) in {t_proc:.1f} s"
            f" = {rate_p:.2f} runs/s -> {n} runs would take ~{n / rate_p:.0f} s (extrapolated, no Hydra)"
        )
        script = hydra_usable()
        if script is None:
            print("hydra:       the `dualarm` command is not usable here (dualarm.cli missing): not measured")
        else:
            # Two multiruns: the difference gives the cost of one more job once Hydra and the
            # joblib workers are up (the fixed start-up cost is printed separately).
            small, big = args.hydra_jobs, 4 * args.hydra_jobs
            t_small = hydra_multirun(script, small, args.workers, tmp / "hydra_small")
            t_big = hydra_multirun(script, big, args.workers, tmp / "hydra_big")
            per_job = (t_big - t_small) / (big - small)
            fixed = t_small - small * per_job
            rate_h = 1.0 / per_job
            print(
                f"hydra:       multiruns of {small} and {big} jobs (joblib, {args.workers} workers) in {t_small:.1f} s"
                f" and {t_big:.1f} s: {per_job:.3f} s per job ({rate_h:.2f} runs/s) + {fixed:.1f} s start-up"
                f" -> {n} runs would take ~{fixed + n * per_job:.0f} s (extrapolated)"
            )
            print(f"speed-up of batching over Hydra jobs: {(fixed + n * per_job) / t_batch:.0f}x")
        print(f"speed-up of batching over one process per run: {rate_b / rate_p:.0f}x")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
