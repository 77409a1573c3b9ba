"""What a newcomer reads: the guides in docs/, ``dualarm --help`` and ``dualarm-study --list`` say what is so.

- every guide exists and the README links it; every ``dualarm`` command line in a guide composes
  (``dualarm --cfg job``: checked, nothing run); the controller of the own-controller guide runs;
- ``dualarm --help`` names the six controllers and gives every value of the config its unit or
  meaning;
- ``dualarm-study --list`` gives each study's run count, counted here from its file, and a
  description that states a count states that one.
"""

from __future__ import annotations

import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
GUIDES = ["first-run.md", "sweep-and-report.md", "compare-in-viewer.md", "own-controller.md", "cluster.md"]


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", text, re.S)


def _commands(text: str) -> list[list[str]]:
    """The ``dualarm`` command lines of a document's bash blocks (continuations joined, comments cut)."""
    out = []
    for block in _blocks(text, "bash"):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("dualarm "):
                out.append(shlex.split(line)[1:])
    return out


def test_every_guide_exists_and_the_readme_links_it():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in GUIDES:
        assert (ROOT / "docs" / name).is_file(), name
        assert f"(docs/{name})" in readme, name


def _placeholder(args: list[str]) -> bool:
    """A command written for the reader to fill in (a host, a path of theirs) or for a launcher not installed."""
    text = " ".join(args)
    if "HEAD_HOST" in text or "/path/to" in text or "scalar_pd" in text:
        return True
    if "submitit" in text:
        try:
            import hydra_plugins.hydra_submitit_launcher  # noqa: F401
        except ImportError:
            return True
    return False


@pytest.mark.parametrize("guide", GUIDES)
def test_every_dualarm_command_of_a_guide_composes(guide, tmp_path):
    commands = [c for c in _commands((ROOT / "docs" / guide).read_text(encoding="utf-8")) if not _placeholder(c)]
    for args in commands:
        shown = [a for a in args if a not in ("-m", "--multirun")]
        proc = subprocess.run([str(BIN / "dualarm"), "--cfg", "job", *(["-m"] if len(shown) < len(args) else []),
                               *shown, f"out_root={tmp_path}"], capture_output=True, text=True, timeout=120,
                              cwd=tmp_path)  # fmt: skip
        assert proc.returncode == 0, (guide, args, proc.stderr[-1000:])
        assert "controller:" in proc.stdout


def test_the_own_controller_guide_runs(tmp_path):
    """Its module saved as my_controllers.py, then its Python example run against it: the run holds the object."""
    text = (ROOT / "docs" / "own-controller.md").read_text(encoding="utf-8")
    module, example = _blocks(text, "python")[:2]
    (tmp_path / "my_controllers.py").write_text(module, encoding="utf-8")
    shorter = example.replace("kp=400.0)))", "kp=400.0), sim=dict(duration=0.3)))")  # the guide's run, 0.3 s long
    assert shorter != example
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", shorter], capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    status, ise, chattering = proc.stdout.split()
    assert status == "ok" and float(ise) > 0 and math.isfinite(float(chattering))


def test_the_help_names_every_controller_and_gives_every_value_its_unit():
    proc = subprocess.run([str(BIN / "dualarm"), "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    head = proc.stdout.split("== Configuration groups ==")[0]
    assert "SMC or PD" not in head
    for name in ("SMC", "sign", "sat", "tanh", "PD", "computed torque", "super-twisting"):
        assert name in head, name
    config = proc.stdout.split("== Config ==", 1)[1].split("\n\n", 2)[1]
    leaves = [ln for ln in config.splitlines() if ln.strip() and not ln.rstrip().endswith(":")]
    bare = [ln for ln in leaves if "  # " not in ln]
    assert not bare, bare  # every value with its unit or meaning
    assert "  lam: [30.0, 30.0, 30.0]  # [1/s] sliding surface slope Lambda" in config
    assert "  sigma: 0.0  # [rad]" in config and "  dt: 0.001  # [s] control period" in config


def _count(overrides: list[str]) -> int:
    """Jobs of one multirun block, counted from its overrides: comma lists (of values, or of lists
    such as ``[0,1],[2,3]``: the commas outside brackets) and range(a,b) multiply."""
    n = 1
    for o in overrides:
        value = o.split("=", 1)[1]
        hit = re.fullmatch(r"range\((-?\d+),\s*(-?\d+)\)", value)
        if hit:
            n *= int(hit.group(2)) - int(hit.group(1))
            continue
        depth, items = 0, 1
        for ch in value:
            depth += (ch == "[") - (ch == "]")
            items += ch == "," and depth == 0
        n *= items
    return n


def test_the_study_list_gives_each_study_its_run_count():
    proc = subprocess.run([str(BIN / "dualarm-study"), "--list"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    listed = {}
    for line in proc.stdout.splitlines():
        hit = re.match(r"^(\w+) \(([\d,]+) runs\): (.*)$", line)
        assert hit, line
        listed[hit.group(1)] = (int(hit.group(2).replace(",", "")), hit.group(3))
    for path in sorted((ROOT / "experiments").glob("*.yaml")):
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if "margins" in data:  # every controller and parameter: the coarse grid and its refinement, with seeds
            m = data["margins"]
            want = (
                len(m["controllers"])
                * len(m["parameters"])
                * (m["points"] * m["seeds"] + m["refine_points"] * m["refine_seeds"])
            )
        else:
            want = sum(_count(block.split()) for block in data["sweeps"].values())
        runs, summary = listed[path.stem]
        assert runs == want, path.stem
        stated = re.findall(r"([\d,]+)(?:-[\d,]+)? runs", summary)
        assert all(int(s.replace(",", "")) == want for s in stated), (path.stem, stated, want)
