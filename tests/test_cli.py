"""The ``dualarm`` command (editable install), and the runner it drives.

Subprocess tests go through the installed console script, from a folder outside the
checkout, as a user would. Each launch costs ~1-3 s, so the sweeps are tiny.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from dualarm import io
from dualarm.cli import CONF_DIR
from dualarm.config import Config
from dualarm.runner import run_name, run_one
from dualarm.schema import to_app_config

BIN = Path(sys.executable).parent
TINY = "sim.duration=0.02"  # 21 control steps


def dualarm(*args: str, cwd: Path, script: str = "dualarm") -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([str(BIN / script), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def lines(proc: subprocess.CompletedProcess) -> list[str]:
    return [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]


def run_dirs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob(io.METRICS))


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    ("override", "must_name"),
    [
        ("path=triangle", "path=triangle"),
        ("payload.mas=2", "payload.mas"),
        ("sim.durration=1", "sim.durration"),
        ("payload.mass=-1", "payload.mass"),
        ("sim.dt=0", "sim.dt"),
        ("path.center=[0,2.0,0.3]", "out of reach"),
        ("object=paper_literal", "object.k_e"),  # MODEL §3: 5 N at 50 N/m crosses the end-effectors
    ],
)
def test_bad_input_exits_with_one_clear_line(tmp_path, override, must_name):
    proc = dualarm(override, f"out_root={tmp_path / 'results'}", cwd=tmp_path)
    out = lines(proc)
    assert proc.returncode != 0
    assert 1 <= len(out) <= 2, out
    assert must_name in out[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "results").exists()  # nothing written, not even Hydra's logs


def test_bad_value_in_a_sweep_fails_before_any_job_runs(tmp_path):
    proc = dualarm("-m", "payload.mass=1,-1", TINY, f"out_root={tmp_path / 'results'}", cwd=tmp_path)
    assert proc.returncode != 0 and "payload.mass" in lines(proc)[0] and len(lines(proc)) <= 2
    assert not (tmp_path / "results").exists()


# ------------------------------------------------------------------ runs and sweeps


def test_one_run_writes_a_folder_named_by_its_choices(tmp_path):
    proc = dualarm("path=square", "controller=pd", TINY, f"out_root={tmp_path / 'r'}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (run,) = run_dirs(tmp_path / "r")
    assert run.parent == tmp_path / "r" / "runs"
    assert run.name.startswith("path=square,controller=pd,disturbance=none,noise=none,payload=nominal,")
    assert "sim.duration=0.02" in run.name  # a value override shows in the name too
    row = pq.read_table(run / io.METRICS).to_pandas().iloc[0]
    assert (row["path"], row["controller"], row["status"]) == ("square", "pd", "ok")
    meta = io.read_meta(run / io.TIMESERIES)
    assert meta["command"] == f"dualarm path=square controller=pd {TINY} out_root={tmp_path / 'r'}"
    assert meta["config"]["sim"]["duration"] == 0.02 and meta["config"]["controller"]["kind"] == "pd"
    assert meta["run_id"] == row["run_id"] and meta["run_name"] == run.name
    assert json.loads(meta["overrides"]) == ["sim.duration=0.02"]
    assert len(pq.read_table(run / io.TIMESERIES)) == 21  # one row per control step


def test_sweep_runs_the_product_prints_progress_and_a_summary(tmp_path):
    proc = dualarm("-m", "path=circle,square", "controller=smc,pd", TINY, f"out_root={tmp_path}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = {p.name.split(",disturbance")[0] for p in run_dirs(tmp_path / "runs")}
    assert names == {f"path={p},controller={c}" for p in ("circle", "square") for c in ("smc", "pd")}
    progress = [m.group(0) for ln in proc.stdout.splitlines() if (m := re.match(r"\[\d+/\d+\]", ln))]
    assert sorted(progress) == ["[1/4]", "[2/4]", "[3/4]", "[4/4]"]
    assert "4 jobs in" in proc.stdout and "4 done (4 ok, 0 failed), 0 skipped" in proc.stdout


def test_joblib_launcher_runs_jobs_in_spawned_workers(tmp_path):
    args = ["-m", "controller=smc,pd", TINY, f"out_root={tmp_path}", "hydra/launcher=joblib"]
    proc = dualarm(*args, "hydra.launcher.n_jobs=2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "backend=loky" in proc.stdout + proc.stderr  # loky starts fresh worker processes
    assert len(run_dirs(tmp_path / "runs")) == 2
    assert "2 done (2 ok, 0 failed)" in proc.stdout


def test_cfg_job_help_and_info_behave_like_hydra(tmp_path):
    proc = dualarm("--cfg", "job", "path=square", "payload.mass=2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    cfg = yaml.safe_load(proc.stdout)
    assert cfg["path"]["kind"] == "square" and cfg["payload"]["mass"] == 2.0
    help_ = dualarm("--help", cwd=tmp_path)
    assert help_.returncode == 0 and "controller: pd, smc, smc_sat, smc_tanh" in help_.stdout
    info = subprocess.run([sys.executable, "-m", "dualarm", "--info"], cwd=tmp_path, capture_output=True, text=True)
    assert info.returncode == 0 and "JoblibLauncher" in info.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # informative flags write nothing


# ------------------------------------------------------------------ the runner, after compose()


@pytest.fixture(scope="module")
def compose_raw():
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        yield lambda *ov: compose("config", overrides=list(ov))
    GlobalHydra.instance().clear()


@pytest.fixture(scope="module")
def composed(compose_raw):
    return lambda *ov: to_app_config(compose_raw(*ov))


def test_run_one_after_compose_resumes_and_forces(tmp_path, composed):
    app = composed("controller=smc_sat", "sim.duration=0.03")
    first = run_one(app.config, tmp_path, name="a")
    assert first.status == "ok" and (tmp_path / "a" / io.METRICS).exists()
    mtime = (tmp_path / "a" / io.METRICS).stat().st_mtime_ns
    assert run_one(app.config, tmp_path, name="a").status == "skipped"
    assert (tmp_path / "a" / io.METRICS).stat().st_mtime_ns == mtime
    changed = app.config.replace(payload=dict(mass=1.5))  # same folder, another config: re-run
    assert run_one(changed, tmp_path, name="a").status == "ok"
    assert run_one(changed, tmp_path, name="a", force=True).status == "ok"


def test_run_one_takes_a_composed_dictconfig(tmp_path, compose_raw):
    out = run_one(compose_raw("path=square", "sim.duration=0.01"), tmp_path)
    assert out.status == "ok" and out.name.startswith("path=square,controller=smc,")
    assert io.read_meta(tmp_path / out.name / io.METRICS)["config"]["path"]["kind"] == "square"


def test_failed_run_keeps_partial_timeseries(tmp_path, composed):
    app = composed("noise=gaussian_paper", "controller=pd", "sim.duration=0.3")
    out = run_one(app.config, tmp_path, name="f")
    assert out.status == "failed" and "dropped" in out.reason
    df, _ = io.read_timeseries(tmp_path / "f")
    assert 0 < len(df) < 301  # stopped before the end of the 0.3 s run
    row = pq.read_table(tmp_path / "f" / io.METRICS).to_pandas().iloc[0]
    assert row["status"] == "failed" and row["reason"] == out.reason


def test_run_names_separate_value_overrides_and_ignore_settings():
    cfg = Config()
    base = run_name(cfg)
    assert base == (
        "path=circle,controller=smc,disturbance=none,noise=none,payload=nominal,uncertainty=none,object=default,seed=0"
    )
    a = run_name(cfg, ["controller=smc_sat", "controller.eps=0.01", "out_root=/x", "study=s", "force=true"])
    b = run_name(cfg, ["controller.eps=0.02", "hydra.launcher.n_jobs=2", "sim.seed=0", "rerun.mode=off"])
    assert a == base + ",controller.eps=0.01" and b == base + ",controller.eps=0.02"
    assert run_name(cfg, [], {"sim": "long", "arm": "default", "hydra/launcher": "joblib"}) == base + ",sim=long"
