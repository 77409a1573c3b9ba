"""Statistics of a Monte Carlo study: spreads, confidence intervals, paired comparisons.

Input is a metrics table with one row per run (as :func:`dualarm.store.read_metrics`
returns): the grouping columns (``controller``, ``scenario``), ``seed``, ``status`` and the
metric columns of :mod:`dualarm.sim.metrics`.

- :func:`summarize`: per group and metric, the number of runs, the mean, the sample
  standard deviation (``ddof = 1``) and the two-sided Student-t confidence interval of
  the mean, ``mean +- t_{1-alpha/2, n-1} s / sqrt(n)``.
- :func:`paired`: controller A against controller B over common seeds (common random
  numbers: both saw the same noise). Per metric, the fraction of seeds where A's value
  is lower (every default metric is an error: lower is better), and the Student-t
  interval of the mean paired difference ``A - B``.
- :func:`wilcoxon_p`, :func:`ttest_p`, :func:`holm`, :func:`wilson`: the tests the report's
  comparisons, its scorecard and its robustness margins share (a signed-rank p-value, a one-sample
  t-test's, Holm's adjustment of a family of them, a binomial proportion's interval).

The Student-t quantiles and the signed-rank test are computed with ``scipy.special`` (a tenth of a
second to import), not ``scipy.stats`` (most of a second), with the same formulas as
``scipy.stats.t.ppf``, ``ttest_1samp`` and ``wilcoxon``; the signed-rank cases those formulas do not
cover (ties or zeros among 13 or fewer differences: a permutation test) go to ``scipy.stats``.

Only runs with ``status == "ok"`` enter the statistics: a failed run's ISE covers a
partial interval and is not comparable. Failed runs are counted (``n_failed``), never
hidden; a seed with a failed run in either controller drops out of the pairing.

Units follow the metrics: ISE in rad^2 s, forces in N.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from dualarm.schema import JOINTS

ISE = [f"ise{ij}" for ij in JOINTS]
#: ISE of every joint, their sum, and the squeeze-force errors (MODEL §8).
DEFAULT_METRICS: list[str] = [
    *ISE,
    "ise_sum",
    "squeeze_rms_N",
    "squeeze_max_N",
    "squeeze_rms_after_N",
    "f1_rms_N",
    "f2_rms_N",
]


def add_derived(df: pd.DataFrame) -> pd.DataFrame:
    """Copy of ``df`` with ``ise_sum`` (sum of the six joint ISEs, rad^2 s) added."""
    out = df.copy()
    if all(c in out.columns for c in ISE):
        out["ise_sum"] = out[ISE].sum(axis=1, skipna=False)
    return out


def mean_ci(x: Sequence[float] | np.ndarray, confidence: float = 0.95) -> tuple[float, float, float, float]:
    """Mean, sample standard deviation and Student-t confidence interval of the mean.

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples; NaNs are dropped.
    confidence : float
        Two-sided coverage, e.g. 0.95.

    Returns
    -------
    mean, std, low, high : float
        ``std`` uses ``ddof = 1``. With fewer than two samples std and the interval are
        NaN; with zero spread the interval is the mean itself.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    a = np.asarray(x, dtype=float)
    a = a[~np.isnan(a)]
    n = a.size
    if n == 0:
        return (np.nan, np.nan, np.nan, np.nan)
    mean = float(a.mean())
    if n < 2:
        return (mean, np.nan, np.nan, np.nan)
    std = float(a.std(ddof=1))
    from scipy.special import stdtrit  # what scipy.stats.t.ppf evaluates

    half = float(stdtrit(n - 1, 0.5 + confidence / 2.0)) * std / np.sqrt(n)
    return (mean, std, mean - half, mean + half)


def _ok(df: pd.DataFrame) -> pd.Series:
    return df["status"] == "ok" if "status" in df.columns else pd.Series(True, index=df.index)


def _metrics(df: pd.DataFrame, metrics: Sequence[str] | None) -> list[str]:
    if metrics is None:
        return [m for m in DEFAULT_METRICS if m in df.columns]
    missing = [m for m in metrics if m not in df.columns]
    if missing:
        raise KeyError(f"no metric column {missing[0]!r}; have: {', '.join(map(str, df.columns))}")
    return list(metrics)


def summarize(
    df: pd.DataFrame,
    metrics: Sequence[str] | None = None,
    by: Sequence[str] = ("controller", "scenario"),
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Mean, standard deviation and confidence interval of each metric per group.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per run.
    metrics : sequence of str, optional
        Metric columns (default :data:`DEFAULT_METRICS` that are present; ``ise_sum``
        is derived).
    by : sequence of str
        Grouping columns.
    confidence : float
        Two-sided coverage of the interval.

    Returns
    -------
    pandas.DataFrame
        Long format: the ``by`` columns, ``metric``, ``n`` (ok runs with a value),
        ``n_failed`` (runs not ok), ``mean``, ``std``, ``ci_low``, ``ci_high``.
    """
    df = add_derived(df)
    names = _metrics(df, metrics)
    ok = _ok(df)
    rows = []
    for key, group in df.groupby(list(by), sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        g_ok = group[ok.loc[group.index]]
        n_failed = int(len(group) - len(g_ok))
        for m in names:
            values = pd.to_numeric(g_ok[m], errors="coerce").to_numpy(dtype=float)
            mean, std, lo, hi = mean_ci(values, confidence)
            rows.append(
                {
                    **dict(zip(by, key, strict=True)),
                    "metric": m,
                    "n": int(np.count_nonzero(~np.isnan(values))),
                    "n_failed": n_failed,
                    "mean": mean,
                    "std": std,
                    "ci_low": lo,
                    "ci_high": hi,
                }
            )
    return pd.DataFrame(rows)


def paired(
    df: pd.DataFrame,
    a: str = "smc",
    b: str = "pd",
    metrics: Sequence[str] | None = None,
    by: Sequence[str] = ("scenario",),
    controller_col: str = "controller",
    on: str = "seed",
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Paired comparison of controller ``a`` against ``b`` over common seeds.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per run; at most one row per (``by``, controller, seed).
    a, b : str
        Controller labels (values of ``controller_col``).
    metrics : sequence of str, optional
        Metric columns, lower is better (default :data:`DEFAULT_METRICS`).
    by : sequence of str
        Columns that define a comparison (e.g. the scenario).
    controller_col, on : str
        Column of the controller label and of the pairing key (the seed).
    confidence : float
        Two-sided coverage of the interval of the mean difference.

    Returns
    -------
    pandas.DataFrame
        The ``by`` columns, ``metric``, ``n_pairs`` (seeds where both ran ok and have a
        value), ``win_frac`` (fraction of those seeds with ``a < b``), ``tie_frac``
        (``a == b``), ``mean_a``, ``mean_b``, ``mean_diff`` (mean of ``a - b``),
        ``ci_low``, ``ci_high`` (interval of the mean difference) and ``ratio``
        (``mean_a / mean_b``).

    Raises
    ------
    ValueError
        If a (group, controller, seed) appears twice: merge the folders with
        :func:`dualarm.batch.merge_results` first, which counts every run once.
    """
    df = add_derived(df)
    names = _metrics(df, metrics)
    keys = [*by, controller_col, on]
    sub = df[df[controller_col].isin([a, b])]
    dup = sub.duplicated(subset=keys, keep=False)
    if dup.any():
        first = sub[dup].iloc[0]
        raise ValueError(
            f"run {dict(first[keys])} appears {int(dup.sum())} times; deduplicate with dualarm.batch.merge_results"
        )
    sub = sub[_ok(sub)]
    rows = []
    for key, group in sub.groupby(list(by), sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        ga = group[group[controller_col] == a].set_index(on)
        gb = group[group[controller_col] == b].set_index(on)
        common = ga.index.intersection(gb.index)
        for m in names:
            va = pd.to_numeric(ga.loc[common, m], errors="coerce").to_numpy(dtype=float)
            vb = pd.to_numeric(gb.loc[common, m], errors="coerce").to_numpy(dtype=float)
            keep = ~(np.isnan(va) | np.isnan(vb))
            va, vb = va[keep], vb[keep]
            d = va - vb
            mean, _, lo, hi = mean_ci(d, confidence)
            n = int(d.size)
            mb = float(vb.mean()) if n else np.nan
            rows.append(
                {
                    **dict(zip(by, key, strict=True)),
                    "metric": m,
                    "n_pairs": n,
                    "win_frac": float(np.mean(d < 0)) if n else np.nan,
                    "tie_frac": float(np.mean(d == 0)) if n else np.nan,
                    "mean_a": float(va.mean()) if n else np.nan,
                    "mean_b": mb,
                    "mean_diff": mean,
                    "ci_low": lo,
                    "ci_high": hi,
                    "ratio": float(va.mean()) / mb if n and mb != 0 else np.nan,
                }
            )
    return pd.DataFrame(rows)


def wilcoxon_p(d: Sequence[float] | np.ndarray, min_n: int = 6) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired differences ``d`` (NaN below ``min_n`` finite pairs).

    NaN too when every difference is 0: there is nothing to rank.
    """
    d = np.asarray(d, dtype=float)
    d = d[np.isfinite(d)]
    if d.size < min_n or np.all(d == 0):
        return float("nan")
    return _signed_rank_p(d)


#: Above this many differences ``scipy.stats.wilcoxon`` uses the normal approximation whatever the data.
EXACT_MAX = 50
#: With ties or zeros among at most this many differences it runs an exhaustive permutation test.
PERMUTATION_MAX = 13


def _signed_rank_p(d: np.ndarray) -> float:
    """``scipy.stats.wilcoxon(d).pvalue`` (two-sided, zeros dropped, no continuity correction), d finite.

    The exact null distribution without ties or zeros up to :data:`EXACT_MAX` differences, the
    normal approximation with the tie correction otherwise; the permutation test's case is
    handed to scipy.stats.
    """
    from scipy.special import ndtr

    nz = d[d != 0]
    a = np.abs(nz)
    order = np.argsort(a, kind="mergesort")
    sorted_a = a[order]
    # average ranks of tied values, and the size of each tie group
    starts = np.flatnonzero(np.r_[True, sorted_a[1:] != sorted_a[:-1]])
    sizes = np.diff(np.r_[starts, a.size])
    avg = starts + (sizes + 1) / 2.0
    ranks = np.empty(a.size)
    ranks[order] = np.repeat(avg, sizes)
    has_ties = bool((sizes > 1).any())
    has_zeros = nz.size < d.size
    n = float(nz.size)
    r_plus = float(np.sum(ranks[nz > 0]))
    if d.size <= EXACT_MAX and not (has_ties or has_zeros):
        k = int(nz.size)
        pmf = np.ones(1)
        for j in range(1, k + 1):  # the distribution of the sum of ranks of the positive differences
            prev = pmf
            pmf = np.zeros(j * (j + 1) // 2 + 1)
            pmf[: prev.size] = prev * 0.5
            pmf[-prev.size :] += prev * 0.5
        mean = k * (k + 1) / 4
        lo, hi = int(np.floor(r_plus)), int(np.ceil(r_plus))
        sf = pmf[lo:].sum() if lo <= mean else 1 - pmf[:lo].sum()
        cdf = pmf[: hi + 1].sum() if hi <= mean else 1 - pmf[hi + 1 :].sum()
        return float(np.clip(2 * min(sf, cdf), 0.0, 1.0))
    if d.size <= PERMUTATION_MAX:
        from scipy import stats as sps

        return float(sps.wilcoxon(d).pvalue)
    mn = n * (n + 1.0) * 0.25
    se = n * (n + 1.0) * (2.0 * n + 1.0)
    se = np.sqrt((se - float(np.sum(sizes.astype(float) ** 3 - sizes)) / 2) / 24)
    z = (r_plus - mn) / se
    return float(2 * ndtr(-abs(z)))


def ttest_p(x: Sequence[float] | np.ndarray, popmean: float) -> float:
    """Two-sided p-value of the one-sample t-test of ``mean(x) == popmean`` (``scipy.stats.ttest_1samp``).

    Parameters
    ----------
    x : array_like, shape (n,)
        Samples, n >= 2.
    popmean : float
        The mean under the null hypothesis, in the samples' unit.
    """
    from scipy.special import stdtr

    a = np.asarray(x, dtype=float)
    n = a.size
    t = (a.mean() - popmean) / (a.std(ddof=1) / np.sqrt(n))
    return float(2 * stdtr(n - 1, -abs(t)))


def holm(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of p-values (family-wise error control), in their order; NaN stays NaN.

    Sort, scale the i-th smallest by ``m - i``, take the running maximum, cap at 1.
    (``scipy.stats.false_discovery_control`` is Benjamini-Hochberg, not Holm.)
    """
    p = np.asarray(p, dtype=float)
    out = np.full_like(p, np.nan)
    ok = ~np.isnan(p)
    q = p[ok]
    m = len(q)
    if m == 0:
        return out
    order = np.argsort(q)
    adj = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * q[order]))
    back = np.empty(m)
    back[order] = adj
    out[ok] = back
    return out


def binom_p(k: int, n: int, p: float) -> float:
    """Two-sided exact binomial test of ``k`` successes in ``n`` trials against the probability ``p``.

    The p-value of ``scipy.stats.binomtest(k, n, p)``: the total probability of the outcomes no more
    likely than ``k`` (within a relative 1e-7, scipy's tolerance for ties of the probabilities).
    """
    from scipy.special import gammaln

    k, n = int(k), int(n)
    if not 0 <= k <= n or n < 1 or not 0.0 < p < 1.0:
        raise ValueError(f"need 0 <= k <= n, n >= 1 and 0 < p < 1, got k = {k}, n = {n}, p = {p}")
    if k == n * p:
        return 1.0
    i = np.arange(n + 1)
    pmf = np.exp(gammaln(n + 1) - gammaln(i + 1) - gammaln(n - i + 1) + i * np.log(p) + (n - i) * np.log1p(-p))
    return float(min(1.0, pmf[pmf <= pmf[k] * (1 + 1e-7)].sum()))


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n``, two-sided, without continuity correction: the formulas
    of ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`` (Newcombe 1998)."""
    from scipy.special import ndtri

    k, n = int(k), int(n)
    if not 0 <= k <= n or n < 1:
        raise ValueError(f"need 0 <= k <= n and n >= 1, got k = {k}, n = {n}")
    p = k / n
    z = ndtri(0.5 + 0.5 * confidence)
    denom = 2 * (n + z**2)
    center = (2 * n * p + z**2) / denom
    delta = z / denom * np.sqrt(4 * n * p * (1 - p) + z**2)
    lo = 0.0 if k == 0 else center - delta
    hi = 1.0 if k == n else center + delta
    return float(lo), float(hi)
