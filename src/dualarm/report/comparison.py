"""The controllers compared: every pair that ran the same condition, paired over seeds.

It appears in the report of any study where two controllers (or two values of a swept
controller gain) ran the same condition (:mod:`dualarm.report.labels`) over two or more
common seeds: a Monte Carlo study, the ``controller_comparison`` study, the paper's seeded
blocks, a sweep of the user's own. Per condition, it compares controller A against
controller B seed by seed (common random numbers: both saw the same noise), on the total ISE,
the chattering and, where the condition has a disturbance, the object's overshoot and
settling time after it:

- the fraction of seeds where A is lower, the ratio of the means, the Student-t 95 % interval
  of the mean of A - B (:func:`dualarm.stats.mean_ci`);
- a Wilcoxon signed-rank test of A - B (:func:`dualarm.stats.wilcoxon_p`), with the p-values
  of the whole table adjusted by Holm's step-down method for the number of comparisons made
  (:func:`dualarm.stats.holm`);
- the runs each controller lost, counted, never averaged (a seed where either lost the
  object drops out of the pairs).

The scorecard of the paper's claims (:mod:`dualarm.report.scorecard`) tests in the same way.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from dualarm import stats
from dualarm.report.labels import CONDITION, ENTITY, condition_order, controller_label, entity_order, group_runs
from dualarm.report.load import Results
from dualarm.report.render import Block, Bullets, Collapsed, Heading, Para, TableBlock
from dualarm.report.tables import Table, controller_order, sig

ALPHA = 0.05
METRICS = {
    "ise_sum": "total ISE",
    "chattering": "chattering",
    "dist_overshoot_mm": "overshoot after the disturbance",
    "dist_settling_s": "settling after the disturbance",
}
UNITS = {"ise_sum": "rad²·s", "chattering": "N·m/s", "dist_overshoot_mm": "mm", "dist_settling_s": "s"}
#: The pairs the headline sentences judge, and their orientation: the paper's, then each tuned one
#: against tuned PD (every other pair present is compared too, oriented by the report's order).
PAIRS = [
    ("smc", "pd"),
    ("smc_tuned", "pd_tuned"),
    ("smc_sat_tuned", "pd_tuned"),
    ("sta_tuned", "pd_tuned"),
    ("ctc_tuned", "pd_tuned"),
    ("smc_tuned", "smc"),
    ("pd_tuned", "pd"),
    ("smc_implicit", "smc"),
    ("smc_implicit_tuned", "smc_tuned"),
]
#: Above this many rows the table of every pair is collapsed, and the headline pairs shown open.
OPEN_ROWS = 40


def _pairs(entities: Sequence[str], controller: dict[str, str]) -> list[tuple[str, str]]:
    """Every pair of ``entities``, as :data:`PAIRS` orients it, else in the report's order (SMC, PD, the rest)."""
    order = {e: (controller_order(controller[e]), e) for e in entities}
    out = []
    for a, b in itertools.combinations(sorted(entities, key=lambda e: order[e]), 2):
        if (controller[b], controller[a]) in PAIRS:
            a, b = b, a
        out.append((a, b))
    return out


def compare(
    runs: pd.DataFrame, by: str = "scenario", entity: str = "controller", metrics: Sequence[str] | None = None
) -> pd.DataFrame:
    """One row per (``by`` group, A, B, metric) that both ran over common seeds: the paired statistics, p, Holm's p.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row per run: ``by``, ``entity``, ``controller``, ``seed``, ``status`` and the metrics.
    by, entity : str
        The columns of the condition and of what is compared (a controller, with its swept values).
    metrics : sequence of str, optional
        :data:`METRICS` by default (those the runs have).

    Returns
    -------
    pandas.DataFrame
        ``by``, ``a``, ``b`` (entities), ``a_controller``, ``b_controller``, ``metric``, ``n_pairs``,
        ``win_frac`` (share of seeds with A < B), ``mean_a``, ``mean_b``, ``mean_diff`` (A - B),
        ``ci_low``, ``ci_high`` (its 95 % interval), ``ratio`` (mean A / mean B), ``p`` (Wilcoxon)
        and ``p_holm`` (Holm over every row).
    """
    df = stats.add_derived(runs.copy())
    names = [m for m in (metrics or METRICS) if m in df.columns]
    controller = dict(zip(df[entity], df["controller"], strict=True))
    ok = df[df["status"] == "ok"]
    rows = []
    for group, sub in ok.groupby(by, sort=False):
        present = list(dict.fromkeys(sub[entity]))
        for metric in names:
            values = pd.to_numeric(sub[metric], errors="coerce")
            if not values.notna().any():
                continue  # undefined in this condition (no disturbance)
            wide = sub.assign(_v=values).pivot_table(index="seed", columns=entity, values="_v", aggfunc="first")
            for a, b in _pairs(present, controller):
                if a not in wide or b not in wide:
                    continue
                pair = wide[[a, b]].dropna()
                if len(pair) < 2:
                    continue
                va, vb = pair[a].to_numpy(float), pair[b].to_numpy(float)
                d = va - vb
                mean, _, lo, hi = stats.mean_ci(d)
                rows.append({by: group, "a": a, "b": b, "a_controller": controller[a], "b_controller": controller[b],
                             "metric": metric, "n_pairs": len(d), "win_frac": float(np.mean(d < 0)),
                             "mean_a": float(va.mean()), "mean_b": float(vb.mean()), "mean_diff": mean, "ci_low": lo,
                             "ci_high": hi, "ratio": float(va.mean() / vb.mean()) if vb.mean() != 0 else math.nan,
                             "p": stats.wilcoxon_p(d)})  # fmt: skip
    out = pd.DataFrame(rows)
    if not out.empty:
        out["p_holm"] = stats.holm(out["p"].to_numpy())
    return out


def _in_order(table: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """The rows by condition in the report's order, then as :func:`compare` made them."""
    rank = {c: i for i, c in enumerate(condition_order(runs))}
    return table.iloc[sorted(range(len(table)), key=lambda i: (rank.get(table[CONDITION].iloc[i], 1 << 30), i))]


def _verdict(r: pd.Series) -> str:
    if math.isnan(r["p_holm"]):
        return "too few pairs"
    if r["p_holm"] >= ALPHA:
        return "no significant difference"
    return f"{r['a']} lower" if r["mean_diff"] < 0 else f"{r['b']} lower"


def _table(rows: pd.DataFrame, by: str) -> Table:
    t = Table(["Condition", "A", "B", "Metric", "Pairs", "A wins", "A / B", "95 % CI of A − B", "p", "Holm p",
               "Verdict"])  # fmt: skip
    for _, r in rows.iterrows():
        unit = UNITS.get(r["metric"], "")
        t.rows.append(
            [str(r[by]), r["a"], r["b"], METRICS.get(r["metric"], r["metric"]), str(int(r["n_pairs"])),
             f"{r['win_frac']:.0%}", sig(r["ratio"]), f"{sig(r['ci_low'])} … {sig(r['ci_high'])} {unit}".rstrip(),
             sig(r["p"]), sig(r["p_holm"]), _verdict(r)]
        )  # fmt: skip
    return t


def lost_table(runs: pd.DataFrame) -> Table:
    """Runs that lost the object, lost / run, per condition and controller."""
    lost = runs.assign(lost=runs["status"] != "ok").groupby([CONDITION, ENTITY])["lost"].agg(["sum", "size"])
    entities = entity_order(runs)
    t = Table(["Condition", *entities])
    for c in condition_order(runs):
        t.rows.append([c] + [f"{int(lost.loc[(c, e), 'sum'])}/{int(lost.loc[(c, e), 'size'])}"
                             if (c, e) in lost.index else "—" for e in entities])  # fmt: skip
    return t


def section(res: Results) -> tuple[list[Block], pd.DataFrame]:
    """The blocks, and the table behind them (``comparison.csv``); nothing when no two controllers share seeds."""
    runs = group_runs(res)
    table = compare(runs, by=CONDITION, entity=ENTITY)
    if table.empty:
        return [], table
    table = _in_order(table, runs).reset_index(drop=True)
    blocks: list[Block] = [Heading(2, "Controllers compared, paired over seeds")]
    tuned = any(str(c).endswith("_tuned") for c in runs["controller"])
    blocks.append(
        Para(
            "Every two controllers that ran the same condition over common seeds, compared seed by seed (common "
            "random numbers: both saw the same noise): 'A wins' is the share of seeds where A's value is lower "
            "(lower is better for every metric here), A / B the ratio of the means, the interval the Student-t "
            "95 % interval of the mean of A − B, p a Wilcoxon signed-rank test, and Holm's p adjusts every p of this "
            f"table for the {len(table)} comparisons made. A verdict needs Holm's p < {ALPHA:g}. Seeds where either "
            "controller lost the object are left out of the pairs and counted below. comparison.csv has every "
            "number."
            + (
                " Each tuned preset comes from dualarm-tune with the same budget for every controller (the same "
                "trials, sampler, training runs and chattering budget; its YAML file records the provenance)."
                if tuned
                else ""
            )  # fmt: skip
        )
    )
    if len(table) > OPEN_ROWS:
        head = table[[(a, b) in PAIRS for a, b in zip(table["a_controller"], table["b_controller"], strict=True)]]
        if not head.empty:
            blocks += [Para(f"The headline pairs ({len(head)} rows; every pair below):"),
                       TableBlock(_table(head, CONDITION))]  # fmt: skip
        blocks.append(Collapsed(f"Every pair ({len(table)} rows)", [TableBlock(_table(table, CONDITION))]))
    else:
        blocks.append(TableBlock(_table(table, CONDITION)))
    blocks += [Heading(3, "Runs that lost the object (lost / run)"), TableBlock(lost_table(runs))]
    lines = headline(table, runs, by=CONDITION, entity=ENTITY)
    if lines:
        blocks.append(Bullets(lines))
    out = table.rename(columns={CONDITION: "condition"})
    return blocks, out


def headline(table: pd.DataFrame, runs: pd.DataFrame | None = None, by: str = "scenario",
             entity: str = "controller") -> list[str]:  # fmt: skip
    """Sentences: does SMC beat PD, with default gains and once both are tuned?

    A condition counts for A when A's total ISE is lower (Holm-adjusted), or when B lost the
    object in more runs than A (then there are few or no pairs to compare: holding the object
    is the first criterion).
    """
    out = []
    if table.empty:
        return out
    for a, b, what in (
        ("smc", "pd", "With the default gains"),
        ("smc_tuned", "pd_tuned", "Both tuned on the same budget"),
    ):
        sub = table[(table["a_controller"] == a) & (table["b_controller"] == b) & (table["metric"] == "ise_sum")]
        sub = sub[(sub["a"] == controller_label(a)) | (sub["a"] == a)]  # the controller itself, not a swept variant
        if sub.empty:
            continue
        name_a, name_b = str(sub["a"].iloc[0]), str(sub["b"].iloc[0])
        lost = {}
        if runs is not None:
            lost = runs.assign(lost=runs["status"] != "ok").groupby([by, entity])["lost"].sum().to_dict()
        held_better = [sc for sc in sub[by] if lost.get((sc, name_b), 0) > lost.get((sc, name_a), 0)]
        held_worse = [sc for sc in sub[by] if lost.get((sc, name_a), 0) > lost.get((sc, name_b), 0)]
        sig_ = sub[(sub["p_holm"] < ALPHA) & ~sub[by].isin(held_better + held_worse)]
        lower = list(sig_.loc[sig_["mean_diff"] < 0, by])
        higher = list(sig_.loc[sig_["mean_diff"] > 0, by])
        wins, losses = len(lower) + len(held_better), len(higher) + len(held_worse)
        text = (
            f"{what}: {name_a} is better than {name_b} in {wins} of {len(sub)} scenarios and worse in {losses}: lower "
            f"total ISE (Holm-adjusted p < {ALPHA:g}) in {len(lower)}"
        )
        if held_better:
            text += f", and it held the object where {name_b} lost it in {len(held_better)} ({', '.join(held_better)})"
        if higher or held_worse:
            text += f"; {name_b} is better in {', '.join(higher + held_worse)}"
        text += "." + (f" {name_a} beats {name_b} in every scenario." if wins == len(sub) else "")
        out.append(text)
    return out
