"""Study-scale overheads: the report of a large study, and a study command's own start and end.

    python benchmarks/bench_study.py [--repeats 3] [--peer /work/main/src] [--skip-study]

Measured, each as the wall time of a fresh process (as a user runs the command), this checkout's
code and a peer's (another checkout's ``src``, e.g. main before a change, through ``PYTHONPATH``)
interleaved repeat by repeat, so that the load of a shared machine falls on both alike:

1. **Report, 1,000 runs**: ``dualarm-report`` on ``dualarm-study monte_carlo --n-seeds 250``
   (metrics only). Target: <= 1 s.
2. **Report, the paper study**: ``dualarm-report`` on ``dualarm-study paper_table2`` (210 runs, 30
   of them with time series: the paper's figures). Target: <= 1.5 s.
3. **The study command's start and end**: ``dualarm-study monte_carlo --n-seeds 250 --no-report``.
   Start: from the command to the first run's kernel (the earliest ``finished - wall_time`` of the
   metrics rows, Unix time); end: from the last run's row (the latest ``finished``) to the exit.
   Target: each <= 0.5 s.
4. **The study with its report**: ``dualarm-study monte_carlo --n-seeds 250``, end to end. Target:
   <= 5 s.

Both report cases read one pair of study folders, written once by this checkout's code before
the repeats (the peer reads the same rows); each report goes to a fresh ``--out``. The study
cases write fresh folders. Each figure is the median over the repeats, with the ratio of the
medians (this / peer). On a shared machine the wall times swing with the load; the CPU time of each
command (user + system, its own and its children's, from ``getrusage``: the forked figure writers and
the engine's workers included) is printed beside them, and moves far less.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1] / "src"
STUDY = "from dualarm.cli import study_main; study_main()"
REPORT = "from dualarm.cli import report_main; report_main()"
TARGETS = {"report_mc": 1.0, "report_paper": 1.5, "start": 0.5, "end": 0.5, "study": 5.0}
LABELS = {
    "report_mc": "dualarm-report, 1,000-run study",
    "report_paper": "dualarm-report, paper study",
    "start": "study: command to first run",
    "end": "study: last run to exit",
    "runs": "study: first run to last run",
    "study_nr": "study --no-report, end to end",
    "study": "study with its report, end to end",
}


CPU: dict[str, dict[str, list[float]]] = {}  # who -> case -> CPU seconds of each repeat


def _cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def run(src: Path, code: str, *args: str, cpu: tuple[str, str] | None = None) -> float:
    """Wall time [s] of ``python -c code args`` with ``src`` first on the path; its CPU time goes to
    ``CPU[who][case]`` for ``cpu = (who, case)``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    c0, t0 = _cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{args} failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    if cpu is not None:
        CPU.setdefault(cpu[0], {}).setdefault(cpu[1], []).append(_cpu() - c0)
    return wall


def study(src: Path, out: Path, *extra: str, cpu: tuple[str, str] | None = None) -> dict[str, float]:
    """One ``dualarm-study monte_carlo --n-seeds 250`` into a fresh ``out``: its phases [s]."""
    import pyarrow.parquet as pq

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.time()
    wall = run(src, STUDY, "monte_carlo", "--n-seeds", "250", "--out", str(out), *extra, cpu=cpu)
    t1 = t0 + wall
    rows = pq.read_table(out / "monte_carlo" / "metrics.parquet", columns=["finished", "wall_time"]).to_pandas()
    first = float((rows["finished"] - rows["wall_time"]).min())
    last = float(rows["finished"].max())
    return {"start": first - t0, "runs": last - first, "end": t1 - last, "total": wall}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3, help="repeats of each case (default 3)")
    p.add_argument("--peer", type=Path, default=Path("/work/main/src"), help="the peer's src folder")
    p.add_argument("--skip-study", action="store_true", help="only the two reports")
    args = p.parse_args(argv)
    codes = {"this": HERE, "peer": args.peer.resolve()}
    tmp = Path(tempfile.mkdtemp(prefix="bench-study-", dir=os.environ.get("BENCH_DIR")))
    print(f"this: {HERE}\npeer: {codes['peer']}\n{os.cpu_count()} logical CPUs, scratch {tmp} (removed at the end)")
    times: dict[str, dict[str, list[float]]] = {who: {k: [] for k in LABELS} for who in codes}
    try:
        data = tmp / "data"
        for name, extra in (("monte_carlo", ["--n-seeds", "250"]), ("paper_table2", [])):
            run(HERE, STUDY, name, *extra, "--out", str(data), "--no-report")
        for r in range(args.repeats):
            for who, src in codes.items():
                for case, name in (("report_mc", "monte_carlo"), ("report_paper", "paper_table2")):
                    out = tmp / f"report-{who}"
                    shutil.rmtree(out, ignore_errors=True)
                    times[who][case].append(run(src, REPORT, str(data / name), "--out", str(out), cpu=(who, case)))
                if not args.skip_study:
                    phases = study(src, tmp / f"study-{who}", "--no-report", cpu=(who, "study_nr"))
                    for k in ("start", "runs", "end"):
                        times[who][k].append(phases[k])
                    times[who]["study_nr"].append(phases["total"])
                    times[who]["study"].append(study(src, tmp / f"study-{who}", cpu=(who, "study"))["total"])
                line = "  ".join(f"{k} {v[-1]:.2f}" for k, v in times[who].items() if v)
                print(f"  repeat {r + 1} {who}: {line}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\nmedians of {args.repeats} repeats [s]  wall: this     peer  this/peer |  CPU: this    peer  this/peer"
          "   target (wall)")  # fmt: skip
    for key, label in LABELS.items():
        if not times["this"][key]:
            continue
        a, b = statistics.median(times["this"][key]), statistics.median(times["peer"][key])
        target = f"<= {TARGETS[key]:g} s {'MET' if a <= TARGETS[key] else 'NOT MET'}" if key in TARGETS else ""
        cpu = ""
        if key in CPU.get("this", {}):
            ca, cb = statistics.median(CPU["this"][key]), statistics.median(CPU["peer"][key])
            cpu = f"{ca:7.2f} {cb:7.2f}  {ca / cb:8.2f}"
        print(f"  {label:34s} {a:7.2f}  {b:7.2f}  {a / b:8.2f} | {cpu:28s}   {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
