"""A real local Ray cluster: a sweep through Hydra's Ray launcher, and batched blocks as Ray tasks.

Needs the Ray environment (hydra-ray-launcher cannot share one with the joblib
launcher: their cloudpickle pins conflict). Without ``ray`` the module is skipped.
Run it with (see the README)::

    /work/venv-ray/bin/python -m pytest -m ray tests/test_ray.py

The head node is started by this test on 127.0.0.1 with 2 CPUs and stopped at the end;
the Hydra sweep is a separate driver (the ``dualarm`` command) that connects to it by
address, as a sweep on a real cluster would.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

# Keep the whole cluster on the loopback interface. Ray otherwise replaces 127.0.0.1 by the
# machine's routable address and listens on every interface (it does so even for
# --node-ip-address=127.0.0.1); this switch (read when ray is imported, and inherited by the
# Hydra driver started below) makes it use and bind 127.0.0.1 only.
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
ray = pytest.importorskip("ray")
pytest.importorskip("hydra_plugins.hydra_ray_launcher")

from dualarm import batch, io, simulate  # noqa: E402

pytestmark = pytest.mark.ray

# 0.3 s runs (300 control steps) keep the sweep to seconds; the physics is tested elsewhere.
DURATION = 0.3
ENCODER = {"name": "encoder", "sigma": 1e-4, "velocity": "filtered_difference"}
CONTROLLERS = {"smc": {"controller": {"kind": "smc"}}, "pd": {"controller": {"kind": "pd"}}}


@pytest.fixture(scope="module")
def cluster():
    """A local Ray head on 127.0.0.1, shut down after the module's tests."""
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths must stay < 108 chars
    ray.init(
        address="local",
        num_cpus=2,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        _temp_dir=temp,
        object_store_memory=78_643_200,  # 75 MiB, the launcher's own CI setting; the runs return tiny results
        log_to_driver=False,
    )
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()
        shutil.rmtree(temp, ignore_errors=True)


def test_hydra_ray_launcher_sweep(cluster, tmp_path):
    script = Path(sys.executable).parent / "dualarm"
    if not script.exists():
        pytest.skip(f"no dualarm console script beside {sys.executable}")
    seeds = (0, 1)
    args = [
        str(script),
        "-m",
        "controller=smc,pd",
        "noise=encoder",
        f"sim.seed={','.join(map(str, seeds))}",
        f"sim.duration={DURATION}",
        "timeseries=false",
        f"out_root={tmp_path}",
        "study=ray",
        "hydra/launcher=ray",
        f"hydra.launcher.ray.init.address={cluster}",
        # The launcher adds object_store_memory to ray.init; Ray refuses it when joining an
        # existing cluster, so it is set to null here.
        "+hydra.launcher.ray.init.object_store_memory=null",
        "+hydra.launcher.ray.remote.num_cpus=1",
    ]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=240, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "Ray Launcher is launching 4 jobs" in proc.stdout + proc.stderr
    metrics, problems = io.read_metrics(tmp_path / "ray")
    assert problems == []
    assert len(metrics) == 4 and (metrics["status"] == "ok").all()
    # Every result is the run simulate() gives in this process for the same configuration:
    # same hash (so merge_results dedups Hydra and batched results), same numbers.
    base = batch.Config().replace(sim=dict(duration=DURATION))
    for c in CONTROLLERS:
        for seed in seeds:
            cfg = batch.make_config(base, CONTROLLERS[c], {"noise": ENCODER}, seed, c)
            row = metrics[metrics["config_hash"] == io.config_hash(cfg)]
            assert len(row) == 1, f"no result for {c} seed {seed}"
            expected = simulate(cfg).metrics
            for key in ("ise11", "ise12", "ise23", "squeeze_rms_N"):
                # Same compiled code on the same machine: only summation order could differ.
                assert row[key].iloc[0] == pytest.approx(expected[key], rel=1e-12)


def test_batched_blocks_as_ray_tasks(cluster, tmp_path):
    study = batch.Study.from_overrides(
        "ray_batched",
        batch.Config().replace(sim=dict(duration=DURATION)),
        CONTROLLERS,
        {"noise": {"noise": ENCODER}},
        seeds=range(6),
        block_size=3,
    )
    blocks = batch.plan_blocks(study)

    @ray.remote(num_cpus=1)
    def run(block: batch.Block) -> int:
        template = study.config(block.controller, block.scenario, block.seeds[0])
        return len(batch.run_unit(template, block.scenario, block.seeds, str(tmp_path), study=study.name))

    counts = ray.get([run.remote(b) for b in blocks], timeout=180)
    assert counts == [3] * len(blocks)
    metrics, problems = batch.read_batched(tmp_path)
    assert problems == [] and len(metrics) == 12 and (metrics["status"] == "ok").all()
    assert metrics["config_hash"].is_unique
    # The same study run locally afterwards finds every block complete: nothing is redone.
    again = batch.run_study_batched(study, n_workers=1, out_dir=tmp_path, progress=None)
    assert again.n_runs == 0 and sorted(again.skipped) == sorted(b.block_id for b in blocks)


def test_cluster_is_on_loopback_only(cluster):
    host = cluster.rsplit(":", 1)[0]
    assert host == "127.0.0.1"
    assert ray.cluster_resources().get("CPU") == 2
    for node in ray.nodes():
        assert node["NodeManagerAddress"] == "127.0.0.1"
