"""The controller-comparison section (:mod:`dualarm.report.comparison`): Holm's adjustment and the
paired verdicts, on synthetic runs whose answer is known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from dualarm.report.comparison import compare, headline
from dualarm.report.tables import ISE_COLS
from dualarm.stats import holm


def test_holm_matches_the_step_down_procedure_by_hand():
    # sorted: 0.005, 0.01, 0.03, 0.04 -> x4, x3, x2, x1 = 0.02, 0.03, 0.06, 0.04 -> running max 0.02, 0.03, 0.06, 0.06
    np.testing.assert_allclose(holm(np.array([0.01, 0.04, 0.03, 0.005])), [0.03, 0.06, 0.06, 0.02])
    assert holm(np.array([0.5, 0.9]))[1] == 1.0  # capped at 1
    out = holm(np.array([np.nan, 0.01]))
    assert np.isnan(out[0]) and out[1] == pytest.approx(0.01)  # NaN is not a comparison


def _runs(shift: float, n: int = 30, lost_b: int = 0) -> pd.DataFrame:
    """30 seeds of two controllers whose total ISE differs by ``shift`` (relative), same noise per seed."""
    rng = np.random.default_rng(0)
    rows = []
    for seed in range(n):
        base = 1e-5 * (1 + 0.1 * rng.standard_normal())
        for ctrl, factor in (("smc_tuned", 1.0 - shift), ("pd_tuned", 1.0)):
            ise = base * factor * (1 + 0.01 * rng.standard_normal())
            lost = ctrl == "pd_tuned" and seed < lost_b
            rows.append({"scenario": "circle", "controller": ctrl, "seed": seed, "status": "failed" if lost else "ok",
                         "chattering": 1000.0 + rng.standard_normal(), **{c: ise / 6 for c in ISE_COLS}})  # fmt: skip
    return pd.DataFrame(rows)


def test_a_clear_difference_is_found_and_an_absent_one_is_not():
    clear = compare(_runs(0.2))
    row = clear[clear["metric"] == "ise_sum"].iloc[0]
    assert row["a"] == "smc_tuned" and row["n_pairs"] == 30 and row["win_frac"] == 1.0
    assert row["p_holm"] < 1e-6 and row["ratio"] == pytest.approx(0.8, rel=0.02)
    assert "smc_tuned is better than pd_tuned in 1 of 1 scenarios" in headline(clear)[0]
    assert "beats pd_tuned in every scenario" in headline(clear)[0]
    none = compare(_runs(0.0))
    row = none[none["metric"] == "ise_sum"].iloc[0]
    assert row["p_holm"] > 0.05
    assert "in 0 of 1 scenarios and worse in 0" in headline(none)[0]


def test_lost_runs_leave_the_pairs_and_count_for_the_side_that_held():
    runs = _runs(0.0, lost_b=5)
    table = compare(runs)
    assert table[table["metric"] == "ise_sum"].iloc[0]["n_pairs"] == 25
    assert "held the object where pd_tuned lost it in 1 (circle)" in headline(table, runs)[0]
