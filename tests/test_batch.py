"""Tests of the batched path: common random numbers, the dataset, completion, merging, a killed worker."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.dataset as pads
import pytest

from dualarm import Config, ConfigError, KinematicsError, batch, io, simulate
from dualarm.cli import CONF_DIR

# Short runs keep the tests fast; 0.3 s covers 300 control steps with noise.
BASE = Config().replace(sim=dict(duration=0.3))
ENCODER = {"name": "encoder", "sigma": 1e-4, "velocity": "filtered_difference"}
CONTROLLERS = {"smc": {"controller": {"kind": "smc"}}, "pd": {"controller": {"kind": "pd"}}}
SCENARIOS = {
    "noise": {"noise": ENCODER},
    "payload_step": {"noise": ENCODER, "disturbance": {"name": "payload_step", "payload_step_weight": 1.0}},
}
STUDY_FILE = Path(__file__).resolve().parents[1] / "experiments" / "monte_carlo.yaml"


def _study(n_seeds: int, block_size: int) -> batch.Study:
    return batch.Study.from_overrides(
        "t", BASE, CONTROLLERS, {"noise": SCENARIOS["noise"]}, seeds=range(n_seeds), block_size=block_size
    )


def test_common_random_numbers_smc_and_pd_see_the_same_noise():
    cfg = BASE.replace(noise=ENCODER, sim=dict(seed=5))
    smc = simulate(cfg)
    pd_ = simulate(cfg.replace(controller=dict(kind="pd", name="pd")))
    other = simulate(cfg.replace(sim=dict(seed=6)))
    for ij in ("11", "22", "23"):
        n_smc = smc[f"q{ij}_meas"] - smc[f"q{ij}"]
        n_pd = pd_[f"q{ij}_meas"] - pd_[f"q{ij}"]
        # The measurement is q + noise: the same seed must give the same noise under either
        # controller. Tolerance: round-off of (q + n) - q for |q| < 4 rad is below 1e-15 rad.
        np.testing.assert_allclose(n_smc, n_pd, rtol=0, atol=1e-15)
        assert np.std(n_smc) == pytest.approx(1e-4, rel=0.15)  # 301 samples: std known to ~4 %
        assert not np.allclose(n_smc, other[f"q{ij}_meas"] - other[f"q{ij}"], rtol=0, atol=1e-6)


def test_run_block_writes_one_partitioned_dataset(tmp_path):
    seeds = [0, 1, 2]
    df = batch.run_block(BASE, seeds, CONTROLLERS, SCENARIOS, tmp_path, traces=True, study="t")
    assert len(df) == 3 * 2 * 2
    files = sorted((tmp_path / batch.METRICS_DIR).rglob("*.parquet"))
    assert len(files) == 4  # one per (controller, scenario)
    assert {f.parent.relative_to(tmp_path / batch.METRICS_DIR).as_posix() for f in files} == {
        "controller=smc/disturbance=none/noise=encoder",
        "controller=pd/disturbance=none/noise=encoder",
        "controller=smc/disturbance=payload_step/noise=encoder",
        "controller=pd/disturbance=payload_step/noise=encoder",
    }
    # pyarrow's own dataset reader sees the same runs, partition columns included.
    table = pads.dataset(tmp_path / batch.METRICS_DIR, format="parquet", partitioning="hive").to_table()
    assert table.num_rows == 12 and {"controller", "disturbance", "noise"} <= set(table.column_names)
    back, problems = batch.read_batched(tmp_path)
    assert problems == [] and len(back) == 12
    # Each row is the run simulate() gives for that resolved configuration.
    row = back[(back.controller == "pd") & (back.scenario == "payload_step") & (back.seed == 2)].iloc[0]
    cfg = Config.from_dict(__import__("json").loads(row["config"]))
    assert cfg.controller.kind == "pd" and cfg.disturbance.payload_step_weight == 1.0 and cfg.sim.seed == 2
    assert row["config_hash"] == io.config_hash(cfg)
    assert row["ise12"] == simulate(cfg).metrics["ise12"]  # deterministic: bit-identical
    # Traces: the time series of every run, keyed by run_id; SMC and PD share the noise.
    traces = pads.dataset(tmp_path / batch.TRACES_DIR, format="parquet", partitioning="hive").to_table().to_pandas()
    assert traces["run_id"].nunique() == 12
    noisy = traces[(traces.scenario == "noise") & (traces.seed == 1)]
    n_smc = (noisy.q11_meas - noisy.q11)[noisy.controller == "smc"].to_numpy()
    n_pd = (noisy.q11_meas - noisy.q11)[noisy.controller == "pd"].to_numpy()
    np.testing.assert_allclose(n_smc, n_pd, rtol=0, atol=1e-15)  # round-off of (q + n) - q


def test_complete_units_are_not_simulated_again(tmp_path, monkeypatch):
    seeds = [3, 4]
    first = batch.run_block(BASE, seeds, CONTROLLERS, {"noise": SCENARIOS["noise"]}, tmp_path)

    def boom(*a, **k):
        raise AssertionError("a complete unit was simulated again")

    monkeypatch.setattr(batch, "simulate", boom)
    again = batch.run_block(BASE, seeds, CONTROLLERS, {"noise": SCENARIOS["noise"]}, tmp_path)
    pd.testing.assert_series_equal(
        first.sort_values("run_id")["ise11"].reset_index(drop=True),
        again.sort_values("run_id")["ise11"].reset_index(drop=True),
    )
    # Another configuration under the same file name (a stale file) is not "complete".
    other = BASE.replace(sim=dict(duration=0.2))
    with pytest.raises(AssertionError, match="simulated again"):
        batch.run_block(other, seeds, CONTROLLERS, {"noise": SCENARIOS["noise"]}, tmp_path)


def test_half_written_files_never_count_as_complete(tmp_path):
    study = _study(n_seeds=4, block_size=2)
    res = batch.run_study_batched(study, n_workers=1, out_dir=tmp_path, progress=None)
    assert len(res.done) == 4 and not res.failed
    files = sorted((tmp_path / batch.METRICS_DIR).rglob("*.parquet"))
    victim = files[0]
    # A torn write at the final name (what a non-atomic writer killed mid-write leaves) ...
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    # ... and a leftover temporary file of a killed atomic write.
    (victim.parent / f".{victim.name}.abc.tmp").write_bytes(b"PAR1 half")
    metrics, problems = batch.read_batched(tmp_path)
    assert len(metrics) == 6  # 8 runs minus the torn unit's 2
    assert any("not a readable" in p for p in problems) and any("temporary" in p for p in problems)
    rerun = batch.run_study_batched(study, n_workers=1, out_dir=tmp_path, progress=None)
    assert rerun.done == [victim.stem] and len(rerun.skipped) == 3 and rerun.n_runs == 2
    assert len(rerun.metrics) == 8 and rerun.metrics["config_hash"].is_unique


def test_merge_counts_each_run_once(tmp_path):
    a, b = tmp_path / "machine_a", tmp_path / "machine_b"
    batch.run_block(BASE, [0, 1, 2, 3], CONTROLLERS, {"noise": SCENARIOS["noise"]}, a)
    batch.run_block(BASE, [2, 3, 4, 5], CONTROLLERS, {"noise": SCENARIOS["noise"]}, b)
    # One more copy of a run, written per-run by dualarm.io as a Hydra job would. The
    # configuration the `dualarm` command composes for it has the same hash, so a run made
    # through Hydra and the same run made batched are recognised as one.
    cfg = batch.make_config(BASE, CONTROLLERS["pd"], SCENARIOS["noise"], 5, "pd")
    composed = batch._compose(CONF_DIR, ["controller=pd", "noise=encoder", "sim.duration=0.3", "sim.seed=5"])
    assert io.config_hash(composed) == io.config_hash(cfg)
    io.write_run(b / "single" / "job0", simulate(cfg), run_id="job0", timeseries=False)
    merged = batch.merge_results([a, b])
    assert len(merged) == 2 * 6  # seeds 0..5 under both controllers
    assert merged.attrs["duplicates"] == 2 * 2 + 1  # seeds 2, 3 twice, and the per-run copy
    assert merged["config_hash"].is_unique
    assert sorted(merged[merged.controller == "smc"].seed) == [0, 1, 2, 3, 4, 5]


def _kill_mid_block(out_dir: Path, min_complete: int, killed: dict) -> None:
    """Test helper thread: SIGKILL a worker in the middle of a block.

    Waits until ``min_complete`` unit files exist, then picks a block that has just
    started (its claim file holds its start time) and kills its worker ``KILL_AGE``
    seconds into it: after its first run (``PAUSE`` + one short run), well before its
    last (a block takes at least 3 x ``PAUSE``).
    """
    running, metrics = out_dir / batch.RUNNING_DIR, out_dir / batch.METRICS_DIR
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.005)
        done = list(metrics.rglob("*.parquet")) if metrics.exists() else []
        if len(done) < min_complete or not running.exists():
            continue
        for claim in sorted(running.iterdir()):
            try:
                age = time.time() - float(claim.read_text())
            except (OSError, ValueError):
                continue  # just removed, or being written
            if age > 0.05:
                continue  # started too long ago: it might end before the kill
            time.sleep(KILL_AGE - age)
            if not claim.exists():
                continue
            pid = int(claim.name.rpartition(".")[2])
            os.kill(pid, signal.SIGKILL)
            killed["block"] = _block_of(claim.name)
            killed["pid"] = pid
            return


def _block_of(claim_name: str) -> str:
    """``noise.smc.s000000-000002.<host>.<pid>`` -> ``noise.smc.s000000-000002``."""
    return ".".join(claim_name.split(".")[:3])


PAUSE = 0.15  # [s] sleep after each run, so that a block of 3 runs lasts >= 0.45 s
KILL_AGE = 0.25  # [s] into a block: after its first run, >= 0.2 s before its end


def _run_killing_one_worker(study, out_dir: Path, min_complete: int, retries: int) -> tuple:
    """Run ``study`` on 2 workers while one worker is SIGKILLed mid-block (see :func:`_kill_mid_block`).

    Returns the run's result and ``killed`` (``block`` and ``pid``; empty if no kill happened).
    """
    killed: dict = {}
    killer = threading.Thread(target=_kill_mid_block, args=(out_dir, min_complete, killed), daemon=True)
    killer.start()
    res = batch.run_study_batched(study, n_workers=2, out_dir=out_dir, retries=retries, pause=PAUSE, progress=None)
    killer.join(timeout=5)
    return res, killed


@pytest.mark.slow
def test_killed_worker_is_reported_and_rerun_completes_only_the_rest(tmp_path):
    # 3 chunks x 2 controllers = 6 blocks of 3 runs, each run followed by a pause so that a
    # block lasts long enough to be killed in the middle.
    study = _study(n_seeds=9, block_size=3)
    first, killed = _run_killing_one_worker(study, tmp_path, min_complete=2, retries=0)
    assert "block" in killed, "the test did not manage to kill a worker"
    assert killed["block"] in first.failed
    assert "died mid-block" in first.failed[killed["block"]]
    assert killed["block"] not in first.done
    # Nothing of the killed block is recorded; every visible file is a complete unit.
    metrics, _ = batch.read_batched(tmp_path)
    assert killed["block"] not in set(metrics["block_id"])
    assert metrics.groupby("block_id").size().eq(3).all()
    assert len(metrics) == 3 * len(first.done) and len(first.done) + len(first.failed) == 6
    # Rerun: only the missing blocks are simulated.
    second = batch.run_study_batched(study, n_workers=2, out_dir=tmp_path, progress=None)
    assert sorted(second.skipped) == sorted(first.done)
    assert sorted(second.done) == sorted(first.failed)
    assert second.n_runs == 3 * len(first.failed) and not second.failed
    assert len(second.metrics) == 18 and second.metrics["config_hash"].is_unique


@pytest.mark.slow
def test_killed_worker_is_retried(tmp_path):
    study = _study(n_seeds=6, block_size=3)
    res, killed = _run_killing_one_worker(study, tmp_path, min_complete=0, retries=1)
    assert "block" in killed
    assert not res.failed and killed["block"] in res.done
    assert len(res.metrics) == 12 and res.metrics["config_hash"].is_unique


def test_monte_carlo_study_file():
    study = batch.load_study(STUDY_FILE)
    assert study.name == "monte_carlo" and study.seeds == tuple(range(100))
    assert study.controllers == ["smc", "pd"] and study.scenarios == ["noise", "payload_step"]
    for c in ("smc", "pd"):
        noisy = study.config(c, "noise", 7)
        step = study.config(c, "payload_step", 7)
        assert noisy.controller.kind == c and noisy.path.kind == "circle" and noisy.sim.seed == 7
        assert noisy.noise.sigma == 1e-4 and noisy.noise.velocity == "filtered_difference"
        assert noisy.disturbance.start_time is None
        assert step.disturbance.payload_step_weight == 1.0 and step.disturbance.payload_step_time == 2.3
        assert step.noise == noisy.noise
    assert study.config("smc", "noise", 0).controller.switching == "sign"  # conf/controller/smc.yaml: the paper's
    blocks = batch.plan_blocks(study, n_seeds=10, block_size=4)
    assert len(blocks) == 3 * 2 * 2 and sum(len(b.seeds) for b in blocks) == 10 * 4


def test_study_errors_name_the_sweep_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sweeps:\n  a: controller=smc,pd payload=light,heavy sim.seed=range(0,3)\n")
    with pytest.raises(batch.ConfigError, match=r"sweeps\.a: payload=light,heavy: the batched path sweeps only"):
        batch.load_study(bad)
    bad.write_text("sweeps:\n  a: controller=smc sim.seed=range(0,3)\n  b: controller=pd sim.seed=range(0,4)\n")
    with pytest.raises(batch.ConfigError, match=r"sweeps\.b: every sweep must use the same seeds"):
        batch.load_study(bad)
    bad.write_text("sweeps:\n  a: controller=smc\nbatch: {blocksize: 3}\n")
    with pytest.raises(batch.ConfigError, match=r"batch\.blocksize: unknown key"):
        batch.load_study(bad)


def test_unreachable_path_fails_before_any_worker_starts(tmp_path):
    far = BASE.replace(path=dict(center=(0.0, 2.0, 0.3)))  # 2 m away: the arms reach 0.9 m
    study = batch.Study.from_overrides("far", far, CONTROLLERS, {"noise": SCENARIOS["noise"]}, seeds=range(2))
    with pytest.raises(KinematicsError, match=r"study far, \(smc, noise\): arm 1: target .* out of reach"):
        batch.run_study_batched(study, n_workers=2, out_dir=tmp_path, progress=None)
    assert not (tmp_path / batch.METRICS_DIR).exists()


def test_load_study_applies_overrides_to_every_sweep():
    """``dualarm-study NAME --batched sim.duration=...`` passes its overrides to every sweep line."""
    plain = batch.load_study("monte_carlo")
    short = batch.load_study("monte_carlo", overrides=["sim.duration=0.5"])
    assert set(short.templates) == set(plain.templates)
    for key, cfg in short.templates.items():
        assert cfg.sim.duration == 0.5
        assert cfg.replace(sim=dict(duration=plain.templates[key].sim.duration)) == plain.templates[key]
    with pytest.raises(ConfigError, match="sweeps only controller and sim.seed"):
        batch.load_study("monte_carlo", overrides=["sim.duration=0.5,1.0"])
