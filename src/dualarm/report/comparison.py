"""The controller-comparison section: default against tuned gains, paired over seeds.

It appears when a folder holds runs of tuned presets (``<preset>_tuned``, written by
``dualarm-tune``) and of PD, over two or more seeds, e.g. the ``controller_comparison``
study. Per scenario (the study block with its choices), it compares controller A against
controller B seed by seed (common random numbers: both saw the same noise):

- the paired statistics of :func:`dualarm.stats.paired` on the total ISE and the chattering
  (fraction of seeds where A is lower, mean ratio, the 95 % interval of the mean of A - B);
- a Wilcoxon signed-rank test of A - B per comparison (:func:`dualarm.stats.wilcoxon_p`),
  with the p-values of the whole table adjusted by Holm's step-down method for the number
  of comparisons made (:func:`dualarm.stats.holm`);
- the runs each controller lost, counted, never averaged (a seed where either lost the
  object drops out of the pairs).
"""

from __future__ import annotations

import math

import pandas as pd

from dualarm import stats
from dualarm.report.load import Results
from dualarm.report.render import Block, Bullets, Heading, Para, TableBlock
from dualarm.report.tables import Table, sig

ALPHA = 0.05
METRICS = {"ise_sum": "total ISE", "chattering": "chattering"}
#: The comparisons made, where both controllers ran: the paper's, then each tuned one against tuned PD.
PAIRS = [
    ("smc", "pd"),
    ("smc_tuned", "pd_tuned"),
    ("smc_sat_tuned", "pd_tuned"),
    ("sta_tuned", "pd_tuned"),
    ("ctc_tuned", "pd_tuned"),
    ("smc_tuned", "smc"),
    ("pd_tuned", "pd"),
]


def applies(res: Results) -> bool:
    runs = res.runs
    tuned = {c for c in runs["controller"] if str(c).endswith("_tuned")}
    return bool(tuned) and runs.groupby(["controller", "scenario"])["seed"].nunique().max() >= 2


def compare(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (scenario, A, B, metric) that both ran: the paired statistics, p and Holm's p."""
    df = stats.add_derived(runs.copy())
    rows = []
    present = set(df["controller"])
    for a, b in PAIRS:
        if not {a, b} <= present:
            continue
        pair = stats.paired(df, a=a, b=b, metrics=list(METRICS), by=("scenario",))
        for _, r in pair.iterrows():
            sub = df[(df["scenario"] == r["scenario"]) & df["controller"].isin([a, b]) & (df["status"] == "ok")]
            wide = sub.pivot_table(index="seed", columns="controller", values=r["metric"], aggfunc="first").dropna()
            both = {a, b} <= set(wide.columns)
            p = stats.wilcoxon_p(wide[a].to_numpy(float) - wide[b].to_numpy(float)) if both else math.nan
            rows.append({**r.to_dict(), "a": a, "b": b, "p": p})
    out = pd.DataFrame(rows)
    if not out.empty:
        out["p_holm"] = stats.holm(out["p"].to_numpy())
    return out


def _verdict(r: pd.Series) -> str:
    if math.isnan(r["p_holm"]):
        return "too few pairs"
    if r["p_holm"] >= ALPHA:
        return "no significant difference"
    return f"{r['a']} lower" if r["mean_diff"] < 0 else f"{r['b']} lower"


def section(res: Results) -> tuple[list[Block], pd.DataFrame]:
    """The blocks, and the table behind them (``comparison.csv``)."""
    if not applies(res):
        return [], pd.DataFrame()
    runs = res.runs
    table = compare(runs)
    blocks: list[Block] = [Heading(2, "Controllers compared: default and tuned gains, paired over seeds")]
    blocks.append(
        Para(
            "Each tuned preset comes from dualarm-tune with the same budget for every controller (the same trials, "
            "sampler, training runs and chattering budget; its YAML file records the provenance). Per scenario, A "
            "against B seed by seed: 'A wins' is the fraction of seeds where A's value is lower, the ratio is "
            "mean A / mean B, the interval the Student-t 95 % interval of the mean of A − B, p a Wilcoxon "
            f"signed-rank test, and Holm's p adjusts every p of this table for the {len(table)} comparisons made. "
            f"A verdict needs Holm's p < {ALPHA:g}. Seeds where either controller lost the object are left out of "
            "the pairs and counted below."
        )
    )
    if table.empty:
        blocks.append(Para("No pair of the compared controllers ran the same scenario."))
        return blocks, table
    t = Table(
        ["Scenario", "A", "B", "Metric", "Pairs", "A wins", "A / B", "95 % CI of A − B", "p", "Holm p", "Verdict"]
    )
    for _, r in table[table["n_pairs"] > 0].iterrows():  # no pairs: a side lost every run (the table below)
        t.rows.append(
            [str(r["scenario"]), r["a"], r["b"], METRICS[r["metric"]], str(int(r["n_pairs"])),
             f"{r['win_frac']:.0%}" if not math.isnan(r["win_frac"]) else "—", sig(r["ratio"]),
             f"{sig(r['ci_low'])} … {sig(r['ci_high'])}", sig(r["p"]), sig(r["p_holm"]), _verdict(r)]
        )  # fmt: skip
    blocks.append(TableBlock(t))
    # the runs lost, per controller and scenario
    lost = runs.assign(lost=runs["status"] != "ok").groupby(["scenario", "controller"])["lost"].agg(["sum", "size"])
    ctrls = sorted(set(runs["controller"]))
    lt = Table(["Scenario", *ctrls])
    for sc in sorted(set(runs["scenario"])):
        lt.rows.append([sc] + [f"{int(lost.loc[(sc, c), 'sum'])}/{int(lost.loc[(sc, c), 'size'])}"
                               if (sc, c) in lost.index else "—" for c in ctrls])  # fmt: skip
    blocks += [Heading(3, "Runs that lost the object (lost / run)"), TableBlock(lt)]
    blocks.append(Bullets(headline(table, runs)))
    return blocks, table


def headline(table: pd.DataFrame, runs: pd.DataFrame | None = None) -> list[str]:
    """Sentences: does SMC beat PD, with default gains and once both are tuned?

    A scenario counts for A when A's total ISE is lower (Holm-adjusted), or when B lost the
    object in more runs than A (then there are few or no pairs to compare: holding the object
    is the first criterion).
    """
    out = []
    for a, b, what in (
        ("smc", "pd", "With the default gains"),
        ("smc_tuned", "pd_tuned", "Both tuned on the same budget"),
    ):
        sub = table[(table["a"] == a) & (table["b"] == b) & (table["metric"] == "ise_sum")]
        if sub.empty:
            continue
        lost = {}
        if runs is not None:
            lost = runs.assign(lost=runs["status"] != "ok").groupby(["scenario", "controller"])["lost"].sum().to_dict()
        held_better = [sc for sc in sub["scenario"] if lost.get((sc, b), 0) > lost.get((sc, a), 0)]
        held_worse = [sc for sc in sub["scenario"] if lost.get((sc, a), 0) > lost.get((sc, b), 0)]
        sig_ = sub[(sub["p_holm"] < ALPHA) & ~sub["scenario"].isin(held_better + held_worse)]
        lower = list(sig_.loc[sig_["mean_diff"] < 0, "scenario"])
        higher = list(sig_.loc[sig_["mean_diff"] > 0, "scenario"])
        wins, losses = len(lower) + len(held_better), len(higher) + len(held_worse)
        text = (
            f"{what}: {a} is better than {b} in {wins} of {len(sub)} scenarios and worse in {losses}: lower total "
            f"ISE (Holm-adjusted p < {ALPHA:g}) in {len(lower)}"
        )
        if held_better:
            text += f", and it held the object where {b} lost it in {len(held_better)} ({', '.join(held_better)})"
        if higher or held_worse:
            text += f"; {b} is better in {', '.join(higher + held_worse)}"
        text += "." + (f" {a} beats {b} in every scenario." if wins == len(sub) else "")
        out.append(text)
    return out
