"""Tests of dualarm.stats on synthetic data with known answers, and against scipy."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from dualarm import stats


def _runs(values_a: np.ndarray, values_b: np.ndarray, metric: str = "ise11", scenario: str = "noise") -> pd.DataFrame:
    """A metrics table: controllers smc (a) and pd (b), one row per seed."""
    rows = []
    for ctrl, values in (("smc", values_a), ("pd", values_b)):
        for seed, v in enumerate(values):
            rows.append({"controller": ctrl, "scenario": scenario, "seed": seed, "status": "ok", metric: float(v)})
    return pd.DataFrame(rows)


def test_mean_ci_matches_scipy_t_interval():
    x = np.random.default_rng(1).normal(2.0, 0.5, size=17)
    mean, std, lo, hi = stats.mean_ci(x, 0.95)
    ref_lo, ref_hi = sps.t.interval(0.95, df=x.size - 1, loc=x.mean(), scale=sps.sem(x))
    # Same formula evaluated two ways in double precision: agreement to round-off.
    assert mean == pytest.approx(x.mean(), rel=1e-12)
    assert std == pytest.approx(np.std(x, ddof=1), rel=1e-12)
    assert (lo, hi) == pytest.approx((ref_lo, ref_hi), rel=1e-12)


def test_ci_covers_known_mean_at_nominal_rate():
    # 4000 samples of size 8 from N(3, 2^2): a correct 95 % t-interval covers 3 in 95 % of
    # them. The binomial standard error of the coverage is sqrt(.95 * .05 / 4000) = 0.0034;
    # +-0.012 is 3.5 of those. A normal (z) interval would cover only ~92 % at n = 8,
    # and would fail this test.
    rng = np.random.default_rng(7)
    reps, n, mu = 4000, 8, 3.0
    df = pd.DataFrame(
        {"rep": np.repeat(np.arange(reps), n), "x": rng.normal(mu, 2.0, reps * n), "status": "ok"},
    )
    table = stats.summarize(df, metrics=["x"], by=("rep",))
    assert len(table) == reps
    covered = ((table["ci_low"] <= mu) & (mu <= table["ci_high"])).mean()
    assert abs(covered - 0.95) < 0.012


def test_summarize_counts_failed_runs_and_excludes_them():
    df = pd.DataFrame(
        {
            "controller": ["smc"] * 4,
            "scenario": ["sensor"] * 4,
            "seed": [0, 1, 2, 3],
            "status": ["ok", "ok", "ok", "failed"],
            "squeeze_rms_N": [1.0, 2.0, 3.0, 1e6],
        }
    )
    row = stats.summarize(df, metrics=["squeeze_rms_N"]).iloc[0]
    assert row["n"] == 3 and row["n_failed"] == 1
    assert row["mean"] == pytest.approx(2.0, rel=1e-15)  # (1 + 2 + 3) / 3; the failed 1e6 is left out
    assert row["std"] == pytest.approx(1.0, rel=1e-15)  # sample std of 1, 2, 3


def test_degenerate_samples():
    mean, std, lo, hi = stats.mean_ci([4.0])
    assert mean == 4.0 and np.isnan(std) and np.isnan(lo) and np.isnan(hi)
    mean, std, lo, hi = stats.mean_ci([2.5, 2.5, 2.5])
    assert (mean, std, lo, hi) == (2.5, 0.0, 2.5, 2.5)  # no spread: the interval is the point
    with pytest.raises(ValueError, match="confidence"):
        stats.mean_ci([1.0, 2.0], confidence=95)


def test_paired_identical_arrays_give_zero_difference():
    x = np.random.default_rng(3).lognormal(size=20)
    row = stats.paired(_runs(x, x), metrics=["ise11"]).iloc[0]
    assert row["n_pairs"] == 20
    assert (row["mean_diff"], row["ci_low"], row["ci_high"]) == (0.0, 0.0, 0.0)
    assert row["win_frac"] == 0.0 and row["tie_frac"] == 1.0


def test_paired_matches_scipy_ttest_rel_and_counts_wins():
    rng = np.random.default_rng(11)
    b = rng.normal(10.0, 1.0, size=30)
    shift = np.where(np.arange(30) < 21, -0.5, 0.5)  # a beats b on exactly 21 of 30 seeds
    a = b + shift + rng.normal(0.0, 0.1, size=30).clip(-0.4, 0.4)
    row = stats.paired(_runs(a, b), metrics=["ise11"]).iloc[0]
    assert row["win_frac"] == pytest.approx(21 / 30, abs=1e-15)
    ref = sps.ttest_rel(a, b).confidence_interval(0.95)
    # scipy computes the same t-interval of the mean difference: agreement to round-off.
    assert row["mean_diff"] == pytest.approx(np.mean(a - b), rel=1e-12)
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((ref.low, ref.high), rel=1e-10)


def test_paired_uses_only_common_ok_seeds_and_sums_ise():
    joints = stats.ISE
    rows = []
    for ctrl, scale in (("smc", 1.0), ("pd", 3.0)):
        for seed in range(5):
            status = "failed" if (ctrl == "pd" and seed == 4) else "ok"
            rows.append(
                {"controller": ctrl, "scenario": "payload_step", "seed": seed, "status": status}
                | {j: scale * (k + 1) for k, j in enumerate(joints)}
            )
    rows.append({"controller": "smc", "scenario": "payload_step", "seed": 9, "status": "ok"} | dict.fromkeys(joints, 0))
    table = stats.paired(pd.DataFrame(rows), metrics=["ise11", "ise_sum"]).set_index("metric")
    # Seeds 0-3 are common and ok (pd's seed 4 failed, smc's seed 9 has no partner).
    assert table.loc["ise_sum", "n_pairs"] == 4
    # ise_sum = 21 for smc (1 + ... + 6) and 63 for pd, so the difference is exactly -42.
    assert table.loc["ise_sum", "mean_diff"] == -42.0
    assert table.loc["ise_sum", "win_frac"] == 1.0
    assert table.loc["ise11", "ratio"] == pytest.approx(1 / 3, rel=1e-15)


def test_paired_refuses_double_counted_runs():
    df = _runs(np.ones(3), np.ones(3))
    df = pd.concat([df, df.iloc[[0]]], ignore_index=True)
    with pytest.raises(ValueError, match="merge_results"):
        stats.paired(df, metrics=["ise11"])


def test_unknown_metric_is_named():
    with pytest.raises(KeyError, match="ise99"):
        stats.summarize(_runs(np.ones(2), np.ones(2)), metrics=["ise99"])


@pytest.mark.parametrize("n", [6, 10, 13, 14, 30, 50, 51, 250])
@pytest.mark.parametrize("kind", ["continuous", "ties", "zeros", "integers"])
def test_signed_rank_p_is_scipys(n, kind):
    """The signed-rank test computed without scipy.stats equals scipy.stats.wilcoxon on either side of its
    switches (exact up to 50 differences without ties or zeros, the normal approximation otherwise, the
    permutation test handed to scipy at 13 or fewer with ties). 1e-12: the same formulas, summed in
    another order."""
    from dualarm.stats import wilcoxon_p

    rng = np.random.default_rng(n)
    for _ in range(5):
        d = rng.normal(0.3, 1.0, n)
        if kind == "ties":
            d = np.round(d, 1)
        elif kind == "zeros":
            d[:2] = 0.0
        elif kind == "integers":
            d = rng.integers(-3, 5, n).astype(float)
        if np.all(d == 0):
            continue
        assert wilcoxon_p(d) == pytest.approx(sps.wilcoxon(d).pvalue, rel=1e-12)


def test_ttest_p_is_scipys():
    """One-sample t-test p-values as scipy.stats.ttest_1samp gives them (1e-12: the same formula)."""
    from dualarm.stats import ttest_p

    rng = np.random.default_rng(3)
    for n in (6, 30, 250):
        x = rng.normal(1.0, 2.0, n)
        for bound in (0.0, 1.0, 1.5):
            assert ttest_p(x, bound) == pytest.approx(sps.ttest_1samp(x, bound).pvalue, rel=1e-12)


def test_the_statistics_do_not_import_scipy_stats():
    """A report's intervals and tests load scipy.special (a tenth of a second), not scipy.stats (most of one)."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; from dualarm import stats; stats.mean_ci([1.0, 2.0, 4.0]);"
            "stats.wilcoxon_p(np.arange(1.0, 60.0)); stats.ttest_p([1.0, 2.0, 4.0], 0.0); stats.wilson(3, 10);"
            "stats.binom_p(3, 10, 0.05);"
            "print('scipy.stats' in sys.modules)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_wilson_is_scipys():
    """The Wilson interval without scipy.stats: scipy.stats.binomtest's (1e-12: the same formulas), the ends
    at 0 and 1 when none or all of the runs count."""
    from dualarm.stats import wilson

    for n in (1, 2, 7, 30, 101):
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            ci = sps.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
            assert (lo, hi) == (pytest.approx(ci.low, rel=1e-12, abs=1e-15), pytest.approx(ci.high, rel=1e-12))
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == 1.0


def test_binom_p_is_scipys():
    """The exact binomial test without scipy.stats: scipy.stats.binomtest's p-value, 1e-9 relative (a sum of
    the same probabilities, computed from log-gamma; below 1e-250 both are 0 to any use, and differ)."""
    from dualarm.stats import binom_p

    for n in (1, 2, 5, 30, 101, 250):
        for k in range(n + 1):
            for p in (0.05, 0.3, 0.5):
                want = sps.binomtest(k, n, p).pvalue
                got = binom_p(k, n, p)
                assert got == pytest.approx(want, rel=1e-9) if want > 1e-250 else got < 1e-250
