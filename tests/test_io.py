"""Parquet results (:mod:`dualarm.io`): schema and metadata round-trip, atomic writes, robust reading."""

from __future__ import annotations

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import dualarm
from dualarm import io
from dualarm.config import Config
from dualarm.simulation import COLUMNS, simulate

SHORT = dict(duration=0.05)  # 51 control steps: enough rows to check the scheme, fast


@pytest.fixture(scope="module")
def result():
    return simulate(Config().replace(sim=SHORT, path=dict(name="square", kind="square")))


@pytest.fixture
def run_dir(tmp_path, result):
    d = tmp_path / "study" / "run_a"
    io.write_run(d, result, "rid-1", extra_meta={"command": "dualarm path=square"})
    return d


def test_timeseries_schema_and_metadata_round_trip(run_dir, result):
    df, meta = io.read_timeseries(run_dir)
    assert list(df.columns) == list(COLUMNS)
    # One row per control step, t = 0 .. duration inclusive.
    assert len(df) == round(SHORT["duration"] / result.config.sim.dt) + 1
    assert df["t"].iloc[-1] == pytest.approx(SHORT["duration"], abs=1e-12)  # float sum of 50 steps of 1e-3
    schema = pq.read_schema(run_dir / io.TIMESERIES)
    assert all(schema.field(c).type == pa.float64() for c in COLUMNS)
    assert meta["config"] == result.config.to_dict()
    assert Config.from_dict(meta["config"]) == result.config  # the embedded config rebuilds the run's
    assert meta["version"] == dualarm.__version__
    assert meta["run_id"] == "rid-1"
    assert meta["command"] == "dualarm path=square"


def test_metrics_row_has_choices_and_the_same_metadata(run_dir, result):
    meta = io.read_meta(run_dir / io.METRICS)
    assert meta["config"] == result.config.to_dict()
    df = pq.read_table(run_dir / io.METRICS).to_pandas()
    assert len(df) == 1
    row = df.iloc[0]
    for key in ("path", "controller", "disturbance", "noise", "payload", "uncertainty", "object"):
        assert row[key] == result.config.choices[key]
    assert row["path"] == "square"
    assert row["seed"] == 0 and row["status"] == "ok" and row["run_id"] == "rid-1"
    assert row["config_hash"] == io.config_hash(result.config)


def test_failed_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "t.parquet"
    good = pd.DataFrame({"a": [1.0, 2.0]})
    io.write_table_atomic(good, target, {b"dualarm.config": b"{}"})

    def write_half_then_fail(table, where, **kwargs):
        with open(where, "wb") as f:
            f.write(b"PAR1 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(io.pq, "write_table", write_half_then_fail)
    with pytest.raises(OSError, match="disk full"):
        io.write_table_atomic(pd.DataFrame({"a": [9.0]}), target, {b"dualarm.config": b"{}"})
    with pytest.raises(OSError):
        io.write_table_atomic(good, tmp_path / "new.parquet", {})
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.parquet"]  # no temp file, no new.parquet
    assert pq.read_table(target).to_pandas()["a"].tolist() == [1.0, 2.0]  # the old file is intact


def test_interrupted_run_is_not_complete(tmp_path, result, monkeypatch):
    """The metrics file, written last, is what marks a run complete."""
    d = tmp_path / "run"
    real = io.write_table_atomic

    def fail_on_metrics(df, path, metadata, **kwargs):
        if path.name == io.METRICS:
            raise KeyboardInterrupt
        real(df, path, metadata, **kwargs)

    monkeypatch.setattr(io, "write_table_atomic", fail_on_metrics)
    with pytest.raises(KeyboardInterrupt):
        io.write_run(d, result, "rid")
    assert (d / io.TIMESERIES).exists() and not (d / io.METRICS).exists()
    assert not io.is_complete(d, io.config_hash(result.config))
    _, problems = io.read_metrics(tmp_path)
    assert any("incomplete run" in p and "run" in p for p in problems)


def test_read_metrics_skips_corrupt_and_foreign_files(tmp_path, run_dir):
    root = run_dir.parent
    (root / "corrupt").mkdir()
    (root / "corrupt" / io.METRICS).write_bytes(b"PAR1 this is not parquet")
    (root / "foreign").mkdir()
    pd.DataFrame({"x": [1, 2]}).to_parquet(root / "foreign" / io.METRICS)  # no dualarm metadata
    df, problems = io.read_metrics(root)
    assert df["run_dir"].tolist() == ["run_a"]
    assert len(problems) == 2
    assert any("corrupt" in p for p in problems) and any("foreign" in p and "not a dualarm file" in p for p in problems)


def test_is_complete_needs_the_same_config(run_dir, result):
    assert io.is_complete(run_dir, io.config_hash(result.config))
    other = result.config.replace(payload=dict(mass=2.0))
    assert not io.is_complete(run_dir, io.config_hash(other))
    (run_dir / io.METRICS).write_bytes(b"garbage")
    assert not io.is_complete(run_dir, io.config_hash(result.config))
