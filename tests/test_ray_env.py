"""Run the Ray cluster test (tests/test_ray.py) from the default test command.

hydra-ray-launcher cannot share an environment with hydra-joblib-launcher (their
cloudpickle pins conflict), so the Ray test lives in its own virtual environment,
``.venv-ray`` at the repository root (made by ``.ci/run``, or by hand with the commands
in the README), or the interpreter named by ``DUALARM_RAY_PYTHON``. This test runs it
there as a subprocess and requires that its tests really ran and passed.

Without such an environment the test is skipped locally, and fails under CI (``CI`` set),
so CI cannot pass without having run the Ray cluster test.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ray_python() -> Path | None:
    env = os.environ.get("DUALARM_RAY_PYTHON")
    if env:
        return Path(env)
    candidate = ROOT / ".venv-ray" / "bin" / "python"
    return candidate if candidate.exists() else None


@pytest.mark.ray
def test_ray_cluster_suite_passes_in_its_own_environment() -> None:
    try:
        import ray  # noqa: F401

        pytest.skip("ray is importable here: tests/test_ray.py runs directly in this environment")
    except ImportError:
        pass
    python = _ray_python()
    if python is None:
        message = "no Ray environment (.venv-ray or DUALARM_RAY_PYTHON); see the README, 'Past one machine'"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    proc = subprocess.run(
        [str(python), "-m", "pytest", "-q", "-m", "ray", "-p", "no:cacheprovider", str(ROOT / "tests" / "test_ray.py")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,  # the suite takes ~20 s; the bound only stops a hung cluster
    )
    tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-15:])
    assert proc.returncode == 0, f"Ray suite failed ({python}):\n{tail}"
    passed = re.search(r"(\d+) passed", proc.stdout)
    # test_ray.py holds 3 tests; a run that skipped them (ray missing there) must not count.
    assert passed and int(passed.group(1)) >= 3 and "skipped" not in proc.stdout.splitlines()[-1], tail
    assert sys.executable != str(python)
