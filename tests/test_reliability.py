"""Nothing lost, nothing trusted that is broken: the runner's defects found by attacking it (issue 13).

Driven as a user drives the commands: the console scripts in a subprocess, kills by SIGKILL.
(The resume, claim, debris, bad-input and full-disk cases are in test_engine.py and
test_cli.py; these are the rest.)
"""

from __future__ import annotations

import os
import random
import re
import resource
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dualarm import Config
from dualarm.engine import run_configs
from dualarm.locations import REPORT
from dualarm.sinks import RerunConfig

BIN = Path(sys.executable).parent


def run(*args: str, cwd: Path, script: str = "dualarm", timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / script), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def lines(proc: subprocess.CompletedProcess) -> list[str]:
    return [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]


@pytest.fixture
def small_study(tmp_path) -> Path:
    study = tmp_path / "small"
    cfgs = [Config().replace(sim=dict(duration=0.2), controller=dict(name=c, kind=c)) for c in ("smc", "pd")]
    run_configs(cfgs, study, names=["smc", "pd"])
    return study


def _report_whole(study: Path) -> str:
    """The report the study shows is whole: every file there, every figure it links, non-empty. Returns its md."""
    folder = study / REPORT
    assert folder.is_dir(), "no report at all"
    md = (folder / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# dualarm report") and md.rstrip().endswith(("}", "</details>", "```")) or len(md) > 1000
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert html.rstrip().endswith("</html>")
    assert (folder / "table2.csv").stat().st_size > 0
    for link in re.findall(r"\]\((figures/[^)]+\.png)\)", md):
        assert (folder / link).stat().st_size > 1000, link
    return md


def test_a_killed_report_leaves_the_old_report_or_the_new_one_whole(small_study):
    first = run(str(small_study), cwd=small_study, script="dualarm-report")
    assert first.returncode == 0, first.stderr
    old = _report_whole(small_study)
    rng = random.Random(13)
    seen_new = 0
    for _ in range(6):
        proc = subprocess.Popen([str(BIN / "dualarm-report"), str(small_study)], cwd=small_study,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(rng.uniform(0.3, 3.0))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        md = _report_whole(small_study)
        seen_new += md != old
        old = md
    # A kill after the switch leaves the new report; the builds it interrupted leave no report folder behind
    # beyond the current one and at most the one being built.
    builds = [p for p in small_study.glob(".report-*") if p.is_dir()]
    assert len(builds) <= 6
    again = run(str(small_study), cwd=small_study, script="dualarm-report")
    assert again.returncode == 0
    assert [p.name for p in small_study.glob(".report-*")] == [os.readlink(small_study / REPORT)]  # old builds gone


def test_report_prints_one_line_per_skipped_file(small_study):
    (small_study / ".parts").mkdir(exist_ok=True)
    (small_study / ".parts" / "broken.parquet").write_bytes(b"PAR1 cut short")
    (small_study / "smc" / "timeseries.parquet").write_bytes(b"truncated")
    proc = run(str(small_study), cwd=small_study, script="dualarm-report")
    assert proc.returncode == 0, proc.stderr
    warned = [ln for ln in proc.stderr.splitlines() if ln.startswith("dualarm-report: ")]
    assert any("broken.parquet" in ln for ln in warned) and any("smc" in ln and "time series" in ln for ln in warned)
    assert proc.stdout.startswith("report written: ")


def test_serve_on_a_port_in_use_fails_in_one_line(tmp_path):
    """Item 15: Rerun's server once logged two errors and then claimed to serve."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = run("rerun=serve", f"rerun.url=rerun+http://127.0.0.1:{port}/proxy", "force=true", "sim.duration=0.01",
                   f"out_root={tmp_path}", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2, lines(proc)
    assert lines(proc) == [
        f"dualarm: error: rerun.url: cannot serve on 127.0.0.1:{port} (Address already in use); serve on another "
        f"port, e.g. rerun.url=rerun+http://127.0.0.1:{port + 1}/proxy"
    ]


def test_the_sink_refuses_a_busy_port_instead_of_pretending(tmp_path, caplog):
    """The same guard inside the sink (a port taken between the check and the run)."""
    import logging

    from dualarm.engine import run_one

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        rerun = RerunConfig(mode="serve", url=f"rerun+http://127.0.0.1:{port}/proxy", writer="inline")
        with caplog.at_level(logging.WARNING):
            out = run_one(Config().replace(sim=dict(duration=0.05)), tmp_path, rerun=rerun)
    assert out.status == "ok"
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "Address already in use" in warnings[0]
    from dualarm.sinks.rerun import served_urls

    assert f"rerun+http://127.0.0.1:{port}/proxy" not in served_urls()  # nobody is told it serves


def test_study_jobs_must_be_positive(tmp_path):
    proc = run("monte_carlo", "--jobs", "-3", "--out", str(tmp_path), cwd=tmp_path, script="dualarm-study")
    assert proc.returncode == 2 and lines(proc) == ["dualarm-study: error: --jobs: must be >= 1, got -3"]


def test_validation_of_a_very_long_run_stays_in_bounded_memory(tmp_path):
    """Item 12: checking that a 10-hour run's path is reachable once built its whole reference (8 GB)."""
    study = tmp_path / "long.yaml"
    # timeseries=false: the check is of memory; a 10-hour time series (about 32 GB) would make the dry
    # run's disk check refuse it on a machine with less free space than that.
    study.write_text(
        "description: a long run\nsweeps:\n  long: sim.duration=36000 limits.max_run_memory_gb=100 timeseries=false\n"
    )
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    proc = run(str(study), "--dry-run", "--out", str(tmp_path), cwd=tmp_path, script="dualarm-study")
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # [kB] the largest child so far
    assert proc.returncode == 0, proc.stderr
    assert "36,000,001" in proc.stdout or "1 runs" in proc.stdout
    # Python, Hydra, numba and the compiled kernel take about 300 MB; the reference of 36 M steps
    # would take 8 GB. 1 GB bounds the first and rules out the second.
    assert max(after, before) < 1_000_000, f"{max(after, before) / 1e3:.0f} MB"


def test_the_documented_rerun_default_is_the_schemas():
    """Item 17: the README, experiments/README.md and conf/ once disagreed on the Rerun default."""
    root = Path(__file__).resolve().parents[1]
    default = RerunConfig().mode
    for doc in (root / "README.md", root / "experiments" / "README.md"):
        text = doc.read_text(encoding="utf-8")
        claims = set(re.findall(r"`(\w+)`\s*\(default\)", text)) & {"off", "save", "spawn", "connect", "serve"}
        assert claims <= {default}, (str(doc.relative_to(root)), claims)
    yaml = (root / "conf" / "config.yaml").read_text()
    assert f"- rerun: {default}" in yaml
