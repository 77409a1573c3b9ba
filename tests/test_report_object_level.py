"""The object-level comparison's table: each metric reduced over the runs that held the object."""

import math

import numpy as np
import pandas as pd

from dualarm.report import object_level
from dualarm.schema import JOINTS


def _row(scenario: str, controller: str, status: str, v: float) -> dict:
    row = {"scenario": scenario, "controller": controller, "status": status}
    row.update({metric: v for _, metric, _ in object_level.COLUMNS if metric != "ise"})
    row.update({f"ise{ij}": v / 6 for ij in JOINTS})
    return row


def test_summary_reduces_over_the_held_runs_and_counts_the_lost() -> None:
    runs = pd.DataFrame(
        [_row("circle", "a", "ok", 1.0), _row("circle", "a", "ok", 3.0), _row("circle", "a", "failed", 100.0),
         _row("circle", "b", "failed", 5.0)]
    )  # fmt: skip
    t = object_level.summary(runs)
    a = t.loc[("circle", "a")]
    assert (a["runs"], a["lost"]) == (3, 1)
    assert a["squeeze RMS error [N]"] == 2.0  # mean of 1 and 3: the lost run's 100 left out
    assert a["worst end-effector error [mm]"] == 3.0  # max
    assert a["least friction margin [N]"] == 1.0  # min
    assert math.isclose(a["total ISE [rad^2 s]"], 2.0)  # the six joints' ISE summed, then the mean
    b = t.loc[("circle", "b")]
    assert b["lost"] == 1 and math.isnan(b["squeeze RMS error [N]"])
    assert "| a | 3 | 1 | 2 |" in object_level.markdown(t)


def test_the_report_section_appears_only_where_an_object_level_controller_ran() -> None:
    from types import SimpleNamespace

    from dualarm.report.render import Heading, TableBlock

    rows = [_row("circle", "ctc", "ok", 1.0), _row("circle", "object_impedance", "ok", 2.0)]
    runs = pd.DataFrame(rows).assign(**{"controller.kind": ["ctc", "object_impedance"]})
    blocks, table = object_level.section(SimpleNamespace(runs=runs))
    assert isinstance(blocks[0], Heading) and sum(isinstance(b, TableBlock) for b in blocks) == 1
    assert set(table["controller"]) == {"ctc", "object_impedance"}
    blocks, table = object_level.section(SimpleNamespace(runs=runs.iloc[:1]))
    assert blocks == [] and table.empty


# The squeeze figure: the adaptive squeeze and the fixed one under a payload step too heavy for 5 N.
STEP_TIME = 0.25  # [s] the step early in a short run
STEP_WEIGHT = 10.0  # [N] past the fixed squeeze's friction limit 2 mu F_n - m g = 5.2 N
DURATION = 0.75  # [s] the force loop's double pole at 20 rad/s settles to 0.1 % in 0.5 s


def _step_study(root, controllers) -> None:
    from dualarm import Config
    from dualarm.engine import run_configs

    step = dict(kind="payload_step", payload_step_weight=STEP_WEIGHT, payload_step_time=STEP_TIME)
    kinds = {"object_impedance_adaptive": dict(squeeze="adaptive"), "object_impedance": {}}
    configs = [
        Config().replace(
            controller=dict(kind="object_impedance", name=name, **kinds[name]),
            disturbance=step,
            sim=dict(duration=DURATION, seed=0),
        )
        for name in controllers
    ]
    run_configs(configs, root, names=list(controllers), scenarios=["squeeze_with_load"] * len(configs))


def _squeeze_section(root, fig_dir):
    from dualarm.report.figures import capture, style
    from dualarm.report.load import load

    res = load(root)
    with style(), capture() as figs:
        blocks, _ = object_level.section(res, fig_dir)
    return res, blocks, figs


def test_the_squeeze_figure_draws_the_internal_force_rising_with_the_load(tmp_path) -> None:
    from dualarm.report.render import FigureBlock

    root = tmp_path / "step"
    _step_study(root, ["object_impedance_adaptive", "object_impedance"])
    res, blocks, figs = _squeeze_section(root, tmp_path / "figs")
    shown = [b for b in blocks if isinstance(b, FigureBlock)]
    assert len(shown) == 1 and len(figs) == 1 and shown[0].path.is_file()
    adaptive = next(d for d in res.runs["run_dir"] if "adaptive" in d)
    df = res.timeseries(adaptive)
    t = df["t"].to_numpy()
    f_int = 0.5 * (df["f1_n"] + df["f2_n"]).to_numpy()
    panel = figs[0].axes[1]  # (b) the squeeze
    line = next(ln for ln in panel.get_lines() if ln.get_color() == "tab:blue")
    x, y = (np.asarray(v, dtype=float) for v in line.get_data())
    k = np.searchsorted(t, x)
    assert np.array_equal(t[k], x) and np.array_equal(f_int[k], y)  # every drawn point is a recorded sample
    # The rise the cones ask for: each contact carries half of m g + the step (equal shares), and needs
    # F_n >= |f_t| / mu + margin; 10 % below it covers the object's acceleration on the circle (a few % of g)
    # and what the loop has left to settle.
    cfg = res.configs[adaptive]
    mu, margin = cfg["controller"]["mu"], cfg["controller"]["squeeze_margin"]
    fd = cfg["object"]["squeeze_force"]
    load = 0.5 * (cfg["payload"]["mass"] * 9.81 + STEP_WEIGHT)
    rise = load / mu + margin - fd
    assert rise > 2.0  # the step is one the fixed squeeze cannot hold
    assert y[x < STEP_TIME].max() < fd + 0.1 * rise
    assert y[-1] - fd > 0.9 * rise
    set_point = object_level.squeeze_set_point(df, mu, margin, fd, cfg["controller"]["squeeze_max"])
    assert abs(set_point[-1] - f_int[-1]) < 0.05 * rise  # the loop has caught its set point by the end


def test_no_squeeze_figure_without_an_adaptive_run_or_its_time_series(tmp_path) -> None:
    from dualarm.report.render import FigureBlock

    root = tmp_path / "fixed"
    _step_study(root, ["object_impedance"])
    _, blocks, figs = _squeeze_section(root, tmp_path / "figs")
    assert blocks and not any(isinstance(b, FigureBlock) for b in blocks) and not figs
    root = tmp_path / "adaptive"
    _step_study(root, ["object_impedance_adaptive"])
    for ts in root.glob("*/timeseries.parquet"):
        ts.unlink()
    _, blocks, figs = _squeeze_section(root, tmp_path / "figs2")
    assert not any(isinstance(b, FigureBlock) for b in blocks) and not figs


def test_the_set_point_is_the_least_squeeze_that_keeps_both_cones_a_margin_inside() -> None:
    # contact 1 carries 9 N across the normal and presses 1 N harder than the mean: 9 / 1.5 - 1 + 1 = 6 N
    df = pd.DataFrame({"f1_n": [5.0, 6.0, 5.0], "f2_n": [5.0, 4.0, 5.0], "f1_ty": [0.0, 0.0, 30.0],
                       "f1_tz": [3.0, 9.0, 0.0], "f2_ty": [0.0, 0.0, 0.0], "f2_tz": [3.0, 3.0, 3.0]})  # fmt: skip
    got = object_level.squeeze_set_point(df, 1.5, 1.0, 5.0, 15.0)
    assert np.array_equal(got, [5.0, 6.0, 15.0])  # the fixed squeeze below, the demand, the bound
