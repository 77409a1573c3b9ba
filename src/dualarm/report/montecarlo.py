"""The Monte Carlo section of the report: spreads and intervals over seeds, SMC against PD paired.

It appears when a folder holds several seeds of one (controller, scenario) cell, e.g. the
``monte_carlo`` study (batched or as Hydra jobs). The statistics are those of
:mod:`dualarm.stats`:

- :func:`dualarm.stats.summarize` per controller and scenario: ``n`` ok runs, ``n_failed``
  (counted, never averaged), mean, sample standard deviation and the Student-t 95 %
  interval of the mean of every ISE (shown x 10^-3 rad^2 s, like Table 2), of their sum
  and of the squeeze-force errors [N];
- :func:`dualarm.stats.paired` SMC against PD over common seeds: the fraction of seeds
  where SMC's value is lower, and the 95 % interval of the mean paired difference
  SMC - PD (a seed with a failed run in either controller drops out of the pairing).

The scenario of a run is its ``scenario`` column (the sweep name a batched study
wrote). A per-run folder has none: its scenario is named by its choices other than the
controller (and by the swept parameters), and a per-run row with the same choices as a
batched scenario takes that scenario's name. Only the metrics rows are read: nothing
here touches a time series.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from dualarm import stats
from dualarm.report.figures import Figure
from dualarm.report.load import CHOICES, Results
from dualarm.report.tables import ISE_COLS, PLAIN, THETA, Table, controller_order, sig, variant_label

SCENARIO = "mc_scenario"
ISE_SCALE = 1e3  # ISE shown in 10^-3 rad^2 s, as in Table 2
METRIC_LABELS = {
    **{c: f"ISE {t} [10⁻³ rad²·s]" for c, t in zip(ISE_COLS, THETA, strict=True)},
    "ise_sum": "ISE sum [10⁻³ rad²·s]",
    "squeeze_rms_N": "squeeze error RMS [N]",
    "squeeze_max_N": "squeeze error max [N]",
    "squeeze_rms_after_N": "squeeze error RMS after dist. [N]",
    "f1_rms_N": "F1 error RMS [N]",
    "f2_rms_N": "F2 error RMS [N]",
}


def scale(metric: str) -> float:
    """Display factor of a metric: 1e3 for ISE (10^-3 rad^2 s), 1 otherwise."""
    return ISE_SCALE if metric.startswith("ise") else 1.0


def _choice_label(row: pd.Series, res: Results) -> str:
    parts = [str(row["path"])]
    parts += [f"{c}={row[c]}" for c in CHOICES[2:] if row[c] not in PLAIN]
    v = variant_label(row, res.swept_in(row))
    return " · ".join(parts + ([v] if v else []))


def scenario_frame(res: Results) -> pd.DataFrame:
    """The runs with a :data:`SCENARIO` column (see the module docstring)."""
    runs = res.runs.copy()
    has = runs["scenario"].notna() if "scenario" in runs.columns else pd.Series(False, index=runs.index)
    others = [c for c in CHOICES if c != "controller"]
    named: dict[tuple, set[str]] = {}
    with_scenario = runs[has]
    keys = zip(*(with_scenario[c] for c in others), strict=True)
    for key, scenario in zip(keys, with_scenario["scenario"], strict=True):
        named.setdefault(key, set()).add(str(scenario))

    def label(r: pd.Series) -> str:  # the same for every seed of a kind of run
        if "scenario" in r.index and pd.notna(r["scenario"]):
            # Merged folders whose runs of one scenario differ (e.g. in sim.duration) stay apart.
            v = variant_label(r, res.swept_in(r))
            return str(r["scenario"]) + (f" · {v}" if v else "")
        hit = named.get(tuple(r[c] for c in others), set())
        return next(iter(hit)) if len(hit) == 1 and not res.swept_in(r) else _choice_label(r, res)

    runs[SCENARIO] = res.per_kind(label, runs)
    return runs


def mc_runs(res: Results) -> pd.DataFrame:
    """Runs of the cells (controller, scenario) that hold two or more seeds; empty if none."""
    runs = scenario_frame(res)
    seeds = runs.groupby(["controller", SCENARIO])["seed"].transform("nunique")
    return runs[seeds >= 2].reset_index(drop=True)


def _sorted(df: pd.DataFrame, order: list[str]) -> pd.DataFrame:
    key = df[SCENARIO].map({s: i for i, s in enumerate(order)})
    cols = [key.rename("_s")]
    if "controller" in df.columns:
        cols.append(df["controller"].map(controller_order).rename("_c"))
    tmp = pd.concat([df, *cols], axis=1)
    by = ["_s"] + (["_c"] if "controller" in df.columns else [])
    if "metric" in df.columns:
        tmp["_m"] = tmp["metric"].map({m: i for i, m in enumerate(METRIC_LABELS)})
        by.append("_m")
    return tmp.sort_values(by, kind="stable").drop(columns=[c for c in ("_s", "_c", "_m") if c in tmp.columns])


def summary_stats(runs: pd.DataFrame) -> pd.DataFrame:
    """:func:`dualarm.stats.summarize` of the MC runs per controller and scenario (unscaled units)."""
    metrics = [m for m in METRIC_LABELS if m in runs.columns or m == "ise_sum"]
    return stats.summarize(runs, metrics=metrics, by=("controller", SCENARIO))


def paired_stats(runs: pd.DataFrame) -> pd.DataFrame:
    """:func:`dualarm.stats.paired` SMC - PD per scenario, only scenarios that ran both."""
    both = runs.groupby(SCENARIO)["controller"].agg(lambda c: {"smc", "pd"} <= set(c))
    sub = runs[runs[SCENARIO].isin(both[both].index)]
    if sub.empty:
        return pd.DataFrame()
    metrics = [m for m in METRIC_LABELS if m in runs.columns or m == "ise_sum"]
    return stats.paired(sub, a="smc", b="pd", metrics=metrics, by=(SCENARIO,))


def _ci(lo: float, hi: float, k: float) -> str:
    if math.isnan(lo) or math.isnan(hi):
        return "—"
    return f"{sig(k * lo)} … {sig(k * hi)}"


def summary_table(summ: pd.DataFrame) -> Table:
    """Mean, std and 95 % CI per scenario, controller and metric."""
    table = Table(["Scenario", "Controller", "Metric", "n ok", "n failed", "Mean", "Std", "95 % CI of the mean"])
    for _, r in summ.iterrows():
        k = scale(r["metric"])
        table.rows.append(
            [
                str(r[SCENARIO]),
                str(r["controller"]),
                METRIC_LABELS.get(r["metric"], r["metric"]),
                str(int(r["n"])),
                str(int(r["n_failed"])),
                sig(k * r["mean"]),
                sig(k * r["std"]),
                _ci(r["ci_low"], r["ci_high"], k),
            ]
        )
    return table


def paired_table(pair: pd.DataFrame) -> Table:
    """SMC against PD: win fraction and the interval of the mean paired difference."""
    table = Table(
        ["Scenario", "Metric", "Pairs", "SMC wins", "Mean SMC", "Mean PD", "Mean SMC − PD", "95 % CI of SMC − PD",
         "Verdict"]
    )  # fmt: skip
    for _, r in pair.iterrows():
        k = scale(r["metric"])
        n = int(r["n_pairs"])
        wins = "—" if n == 0 else f"{sig(r['win_frac'])} ({round(r['win_frac'] * n)}/{n})"
        lo, hi = r["ci_low"], r["ci_high"]
        if n < 2 or math.isnan(lo):
            verdict = "too few pairs"
        elif hi < 0:
            verdict = "SMC lower"
        elif lo > 0:
            verdict = "PD lower"
        else:
            verdict = "no significant difference"
        table.rows.append(
            [
                str(r[SCENARIO]),
                METRIC_LABELS.get(r["metric"], r["metric"]),
                str(n),
                wins,
                sig(k * r["mean_a"]),
                sig(k * r["mean_b"]),
                sig(k * r["mean_diff"]),
                _ci(lo, hi, k),
                verdict,
            ]
        )
    return table


def ise_sum_figure(
    runs: pd.DataFrame, order: list[str], out: Path, titles: dict[str, str] | None = None
) -> Figure | None:
    """Box and strip plot of the ISE sum of the ok runs per controller, one panel per scenario.

    ``titles``: a scenario's title in words (its block name otherwise).
    """
    from dualarm.report.figures import COLUMN, PAGE, _done, _figure, _grid, _letters
    from dualarm.report.labels import controller_label

    data = stats.add_derived(runs)
    data = data[(data["status"] == "ok") & data["ise_sum"].notna()]
    scenarios = [s for s in order if s in set(data[SCENARIO])]
    if not scenarios:
        return None
    n = len(scenarios)
    per_row = min(n, 4)
    rows = math.ceil(n / per_row)
    ctrls_max = max(data.groupby(SCENARIO)["controller"].nunique())
    rotate = ctrls_max > 2  # more than two controllers' names under a narrow panel: set them at an angle
    fig = _figure(COLUMN if n == 1 else PAGE, 0.3 + rows * (2.0 + 0.45 * rotate))
    axes = _grid(fig, rows, per_row, sharey=True, top=0.3, wspace=0.12, hspace=0.5 + 0.45 * rotate,
                 bottom=0.3 + 0.45 * rotate)  # fmt: skip
    rng = np.random.default_rng(0)  # jitter of the strip only
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, sc in zip(axes.flat, scenarios, strict=False):
        grp = data[data[SCENARIO] == sc]
        ctrls = sorted(set(grp["controller"]), key=controller_order)
        values = [ISE_SCALE * grp.loc[grp["controller"] == c, "ise_sum"].to_numpy(dtype=float) for c in ctrls]
        ax.boxplot(values, showfliers=False, widths=0.5, medianprops=dict(color="black"))
        ax.set_xticks(range(1, len(ctrls) + 1), [controller_label(c) for c in ctrls], rotation=30 if rotate else 0,
                      ha="right" if rotate else "center")  # fmt: skip
        for i, v in enumerate(values, start=1):
            ax.plot(i + rng.uniform(-0.15, 0.15, v.size), v, ".", ms=2, alpha=0.5, color="tab:blue")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="major")
    for ax in axes[:, 0]:
        ax.set_ylabel("total ISE [10⁻³ rad²·s]")
    _letters(list(axes.flat[:n]), [(titles or {}).get(sc, sc) for sc in scenarios])
    n_fail = int((runs["status"] != "ok").sum())
    note = f" {n_fail} failed run(s) are not drawn (see the table)." if n_fail else ""
    return _done(
        fig,
        out / "mc_ise_sum.png",
        "Monte Carlo: ISE sum per controller and scenario",
        "One dot per seed (ok runs), box: quartiles and median, whiskers 1.5 IQR; log scale." + note,
    )


def _span(n: pd.Series) -> str:
    return str(n.min()) if n.min() == n.max() else f"{n.min()}–{n.max()}"


def _counts(grp: pd.DataFrame) -> tuple[int, int, int, int, int]:
    """Of one scenario's paired rows: SMC's wins on the ISE sum and its seeds, and the joints
    whose ISE is significantly lower / higher (95 % CI of SMC - PD below / above 0) of all."""
    joints = grp[grp["metric"].isin(ISE_COLS)]
    tot = grp[grp["metric"] == "ise_sum"]
    n = int(tot["n_pairs"].iloc[0]) if len(tot) else 0
    wins = round(float(tot["win_frac"].iloc[0]) * n) if n else 0
    return wins, n, int((joints["ci_high"] < 0).sum()), int((joints["ci_low"] > 0).sum()), len(joints)


def summary_sentence(pair: pd.DataFrame) -> str:
    """One sentence of the report's agree/disagree paragraph: the paired SMC - PD result per scenario.

    Parameters
    ----------
    pair : pandas.DataFrame
        :func:`paired_stats` (one row per scenario and metric); empty gives "".
    """
    parts = []
    for sc, grp in pair.groupby(SCENARIO, sort=False) if not pair.empty else []:
        wins, n, lower, _, n_joints = _counts(grp)
        if n:
            parts.append(
                f"{sc}: SMC's ISE sum lower on {wins} of {n} seeds, significantly lower ISE on {lower} of "
                f"{n_joints} joints"
            )
    if not parts:
        return ""
    return (
        "Monte Carlo (SMC against PD, paired over common seeds; 95 % intervals; runs that dropped the object left "
        "out): " + "; ".join(parts) + "."
    )


def section(res: Results, fig_dir: Path) -> tuple[list, pd.DataFrame, pd.DataFrame]:
    """The Monte Carlo blocks of the report, and the numbers behind them.

    Returns
    -------
    blocks : list of report blocks
        Empty when no cell holds two or more seeds.
    summary : pandas.DataFrame
        :func:`summary_stats` (``montecarlo_summary.csv``), unscaled units.
    paired : pandas.DataFrame
        :func:`paired_stats` (``montecarlo_paired.csv``), unscaled units.
    """
    from dualarm.report.render import Bullets, Collapsed, FigureBlock, Heading, Para, TableBlock

    runs = mc_runs(res)
    if runs.empty:
        return [], pd.DataFrame(), pd.DataFrame()
    titles = scenario_titles(res, runs)
    order = list(dict.fromkeys(runs.sort_values(["run_dir"])[SCENARIO]))
    summ = summary_stats(runs)
    # A metric undefined in a cell (the force error after a disturbance that never came) is left out.
    summ = _sorted(summ[(summ["n"] > 0) | (summ["n_failed"] > 0)], order).reset_index(drop=True)
    blocks: list = [Heading(2, "Monte Carlo: spread over seeds")]
    cells = runs.groupby(["controller", SCENARIO])
    n_seeds = cells["seed"].nunique()
    failed = runs[runs["status"] != "ok"]
    blocks.append(
        Para(
            f"{len(runs)} run(s) in {len(n_seeds)} cell(s) (controller × scenario) with {_span(n_seeds)} "
            "seeds each. Per cell: the mean, the sample standard deviation and the Student-t 95 % confidence "
            "interval of the mean over the runs that held the object (dualarm.stats.summarize); failed runs are "
            f"counted (n failed, {len(failed)} in all), never averaged: their metrics cover a shorter interval. "
            "ISE in 10⁻³ rad²·s as in Table 2, forces in N."
        )
    )
    shown = summ.assign(**{SCENARIO: summ[SCENARIO].map(lambda sc: titles.get(sc, sc))})
    if len(shown) > COLLAPSE_ROWS:
        blocks.append(Collapsed(f"The table of every cell and metric ({len(shown)} rows)",
                                [TableBlock(summary_table(shown))]))  # fmt: skip
    else:
        blocks.append(TableBlock(summary_table(shown)))
    try:
        pair = paired_stats(runs)
    except ValueError as exc:  # a (scenario, controller, seed) twice: the pairing would be ambiguous
        pair = pd.DataFrame()
        blocks.append(Para(f"No paired comparison: {exc}."))
    if not pair.empty:
        values = stats.add_derived(runs)[[SCENARIO, *sorted(set(pair["metric"]))]]
        defined = values.groupby(SCENARIO).agg(lambda c: pd.to_numeric(c, errors="coerce").notna().any())
        keep = [bool(defined.loc[sc, m]) for sc, m in zip(pair[SCENARIO], pair["metric"], strict=True)]
        pair = _sorted(pair[keep], order).reset_index(drop=True)
        blocks += [
            Heading(3, "SMC against PD, paired over common seeds"),
            Para(
                "SMC and PD of one seed saw the same sensor noise (common random numbers), so they are compared seed "
                "by seed (dualarm.stats.paired): 'SMC wins' is the fraction of seeds where SMC's value is lower (every "
                "metric here is an error), and the interval is the Student-t 95 % interval of the mean of SMC − PD. "
                "Below zero: SMC has the lower error. A seed where either controller failed is left out of the pairs."
            ),
            TableBlock(paired_table(pair.assign(**{SCENARIO: pair[SCENARIO].map(lambda sc: titles.get(sc, sc))}))),
        ]
        lines = []
        for sc, grp in pair.groupby(SCENARIO, sort=False):
            wins, n, lower, higher, n_joints = _counts(grp)
            frac = f"; its ISE sum is lower on {wins} of {n} seeds" if n else ""
            lines.append(
                f"{titles.get(sc, sc)}: SMC's ISE is significantly lower (95 % CI of SMC − PD below 0) on {lower} of "
                f"{n_joints} joints and significantly higher on {higher}{frac}."
            )
        blocks.append(Bullets(lines))
    fig = ise_sum_figure(runs, order, fig_dir, titles)
    if fig is not None:
        blocks.append(FigureBlock(fig.path, fig.title, fig.caption, fig.formats))
    return blocks, summ, pair if not pair.empty else pd.DataFrame()


#: Above this many rows the summary table of every cell and metric is collapsed (summary.csv has it).
COLLAPSE_ROWS = 24


def scenario_titles(res: Results, runs: pd.DataFrame) -> dict[str, str]:
    """A scenario's title in words (:func:`dualarm.report.labels.describe` of its runs' choices), not its block name.

    A block whose runs differ in more than the controller and the seed (``path=circle,square``)
    gets its conditions joined; two blocks that read the same keep their names in brackets.
    """
    from dualarm.report.labels import CONDITION, group_runs

    conditions = group_runs(res).set_index("run_dir")[CONDITION]
    out = {}
    for sc, grp in runs.groupby(SCENARIO, sort=False):
        out[str(sc)] = "; ".join(dict.fromkeys(conditions.loc[grp["run_dir"]]))
    seen: dict[str, int] = {}
    for title in out.values():
        seen[title] = seen.get(title, 0) + 1
    return {sc: (f"{t} ({sc})" if seen[t] > 1 else t) for sc, t in out.items()}
