"""The "what agrees and what does not" paragraph, computed from the numbers of a report."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from dualarm.report.load import Results
from dualarm.report.tables import THETA, Cell, Comparison, Scenario, drop_text, paper_table2, sig


def hold_errors(res: Results, run_dir: str) -> tuple[float, float]:
    """Errors over the final hold (path at rest, ``t > cfg.path.lap_time``) of one run.

    Returns
    -------
    ee_mm : float
        Mean end-effector position error of both arms [mm].
    joint_min_mrad : float
        The smallest, over the six joints, of the mean |e_ij| [mrad].
        Both NaN when the run has no time series or no hold.
    """
    if not res.has_timeseries(run_dir):
        return math.nan, math.nan
    df = res.timeseries(run_dir)
    lap = float(res.configs[run_dir]["path"]["lap_time"])
    hold = df[df["t"] > lap]
    if hold.empty:
        return math.nan, math.nan
    errs = []
    for i in (1, 2):
        d = hold[[f"ee{i}_{c}" for c in "xyz"]].to_numpy() - hold[[f"ee{i}_{c}_ref" for c in "xyz"]].to_numpy()
        errs.append(np.linalg.norm(d, axis=1).mean())
    joint = min(float(hold[f"e{ij}"].abs().mean()) for ij in ("11", "12", "13", "21", "22", "23"))
    return 1e3 * float(np.mean(errs)), 1e3 * joint


# End-effector error beyond which a run has left its path [mm]: the default squeeze
# compression (F_d / k_e = 10 mm) and a tenth of the circle's radius.
PATH_LOST_MM = 10.0


def path_lost_time(res: Results, cell: Cell) -> float:
    """First time [s] an end-effector of the cell's first run is more than PATH_LOST_MM off; NaN if never."""
    run_dir = str(cell.runs.sort_values(["seed", "run_dir"])["run_dir"].iloc[0])
    if not res.has_timeseries(run_dir):
        return math.nan
    df = res.timeseries(run_dir)
    err = np.zeros(len(df))
    for i in (1, 2):
        d = df[[f"ee{i}_{c}" for c in "xyz"]].to_numpy() - df[[f"ee{i}_{c}_ref" for c in "xyz"]].to_numpy()
        err = np.maximum(err, 1e3 * np.linalg.norm(d, axis=1))
    hit = np.flatnonzero(err > PATH_LOST_MM)
    return float(df["t"].iloc[hit[0]]) if len(hit) else math.nan


def shifted_copies(paper: pd.DataFrame, rtol: float = 0.01) -> list[tuple[str, str, str, int, int]]:
    """Rows of the paper's table that repeat another row of the same controller shifted one column left.

    Value k of row B is compared with value k + 1 of row A, within ``rtol`` (1 %: the
    paper prints the same number with 2-4 digits, e.g. 0.0797 and 0.079).

    Returns
    -------
    list of (controller, row B, row A, matches, compared)
        Only pairs where at least 4 of the 5 shifted values match.
    """
    cols = [c for c in paper.columns if c.startswith("theta")]
    out = []
    for ctrl in paper["controller"].unique():
        rows = paper[paper["controller"] == ctrl]
        for _, b in rows.iterrows():
            for _, a in rows.iterrows():
                if a["scenario"] == b["scenario"]:
                    continue
                pairs = [
                    (float(b[cols[k]]), float(a[cols[k + 1]]))
                    for k in range(len(cols) - 1)
                    if b[cols[k]].strip() and a[cols[k + 1]].strip()
                ]
                hits = sum(abs(x - y) <= rtol * max(abs(x), abs(y)) for x, y in pairs)
                if hits >= 4:
                    out.append((ctrl, b["scenario"], a["scenario"], hits, len(pairs)))
    return out


def sweep_sentences(res: Results) -> list[str]:
    """One sentence per swept parameter: ISE sum and chattering at its smallest and largest value."""
    from dualarm.report.figures import series_columns, sweep_params

    out = []
    runs = res.runs.copy()
    runs["ise_sum"] = runs[[f"ise{j}" for j in ("11", "12", "13", "21", "22", "23")]].astype(float).sum(axis=1)
    swept = res.swept()
    for param in sweep_params(res):
        keys = series_columns(res, param, swept)
        have = runs[runs[param].notna()]  # the runs of the controller kinds that have this key
        ok = have[have["status"] == "ok"]
        parts = []
        for key, grp in ok.groupby(keys) if keys else [((), ok)]:
            mean = grp.groupby(param)[["ise_sum", "chattering"]].mean().sort_index()
            if len(mean) < 2:
                continue
            lo, hi = mean.index[0], mean.index[-1]
            vals = key if isinstance(key, tuple) else (key,)
            name = " · ".join(str(v) for v in vals) or "all runs"
            parts.append(
                f"{name}: chattering {sig(mean['chattering'].iloc[0])} → {sig(mean['chattering'].iloc[-1])} N·m/s and "
                f"ISE sum {sig(mean['ise_sum'].iloc[0])} → {sig(mean['ise_sum'].iloc[-1])} rad²·s "
                f"from {sig(lo)} to {sig(hi)}"
            )
        bad = have[have["status"] != "ok"]
        if len(bad) and parts:
            where = ", ".join(sorted({sig(float(v)) for v in bad[param]}, key=float))
            parts.append(f"{len(bad)} failed run(s), at {param.removeprefix('cfg.')} = {where}, are left out")
        if parts:
            out.append(f"Sweep over {param.removeprefix('cfg.')}: " + "; ".join(parts) + ".")
    return out


FAST_DROP_S = 0.0105  # [s] a drop this early is "within tens of milliseconds" of the start (MODEL §6)


#: [mm/s] A slip rate at rest above this is a slip still growing (0.3 mm a minute); below it, the
#: rows' rounding and the creep of a settled contact.
CREEP_RATE = 5e-3
#: The sensors whose noise is the paper's own (the grasp is lost within milliseconds: not a grip figure).
PAPER_NOISE = ("gaussian_paper", "gaussian_sigma01")


def grip_sentence(res: Results) -> str:
    """The grip over every run of the default object on the ideal plant, with its n.

    Every such run of the folder counts (the scorecard's seed blocks too), except under the
    paper's own noise: how many held, the largest slip with its condition and controller and
    the median over that condition's runs, and the runs whose slip still grew while the object
    rested (:data:`CREEP_RATE`, the final hold's ``slip_rate_hold_mm_s``), with the time the
    fastest would take to reach the slip limit at that rate.
    """
    from dualarm.report.labels import CONDITION, group_runs
    from dualarm.report.tables import ideal_plants

    runs = group_runs(res)
    if "slip1_mm" not in runs.columns or "cfg.object.mu" not in runs.columns:
        return ""
    plant = ideal_plants(runs)
    sel = runs[(runs["object"] == "default") & plant & ~runs["sensor"].isin(PAPER_NOISE)].copy()
    if sel.empty:
        return ""
    sel["slip"] = sel[["slip1_mm", "slip2_mm"]].astype(float).max(axis=1)
    held = sel[sel["status"] == "ok"]
    mu = float(sel["cfg.object.mu"].astype(float).iloc[0])
    text = (
        f"Friction-limited grasp (|F_t| <= μ F_n, μ = {sig(mu)}, the default object): every run of this folder on "
        f"the ideal plant without the paper's own noise counts, {len(sel)} runs in {sel[CONDITION].nunique()} "
        f"conditions; {len(held)} of {len(sel)} held the object"
    )
    if len(held):
        w = held.loc[held["slip"].idxmax()]
        same = held[(held[CONDITION] == w[CONDITION]) & (held["controller"] == w["controller"])]
        limit = 1e3 * float(w.get("cfg.object.slip_limit", math.nan))
        text += (
            f"; the largest slip at a contact was {sig(w['slip'])} mm ({w[CONDITION]}, {w['controller']}; median "
            f"{sig(float(same['slip'].median()))} mm over its {len(same)} runs), against the {sig(limit)} mm that "
            "loses the grasp"
        )
        if "slip_rate_hold_mm_s" in held.columns:
            rate = held["slip_rate_hold_mm_s"].astype(float)
            creep = held[rate > CREEP_RATE]
            if len(creep):
                c = creep.loc[rate[creep.index].idxmax()]
                left = (limit - float(c["slip"])) / float(c["slip_rate_hold_mm_s"])
                text += (
                    f"; in {len(creep)} of {len(held)} the slip still grew while the object rested (above "
                    f"{sig(CREEP_RATE)} mm/s over the final hold), fastest {sig(float(c['slip_rate_hold_mm_s']))} "
                    f"mm/s ({c[CONDITION]}, {c['controller']}): at that rate it reaches the limit about "
                    f"{sig(left)} s later, so such a run holds only for its length"
                )
            elif rate.notna().any():
                text += f"; no slip grew at rest (every final-hold rate at most {sig(CREEP_RATE)} mm/s)"
    lost = sel[sel["status"] != "ok"]
    if len(lost):
        by = lost.groupby([CONDITION, "controller"]).size()
        text += "; lost: " + ", ".join(f"{cond} {ctrl} ({k} runs)" for (cond, ctrl), k in by.items())
    return text + "."


def friction_sentences(res: Results) -> list[str]:
    """Where the paper's claims stand with the friction-limited grasp (the objects' mu).

    - The default object: :func:`grip_sentence`, over every run of the folder.
    - A scenario run with several objects (``object=low_friction,default,high_friction``):
      its outcome at each mu, and which claims need the high-friction preset.
    - The paper's noise over several seeds: how fast SMC and PD lose the object.
    """
    from dualarm.report.tables import scenario_of

    runs = res.runs
    if "slip1_mm" not in runs.columns or "cfg.object.mu" not in runs.columns:
        return []
    grip = grip_sentence(res)
    out: list[str] = [grip] if grip else []
    rows = list(zip(runs.index, res.per_kind(scenario_of), strict=True))
    rows = [(i, sc) for i, sc in rows if sc is not None]
    if not rows:
        return out
    paper = runs.loc[[i for i, _ in rows]].copy()
    paper["base"] = [sc.label.split(" (object")[0] for _, sc in rows]
    paper["mu"] = paper["cfg.object.mu"].astype(float)
    paper["held"] = paper["status"] == "ok"
    # outcome by mu, for the scenarios run with more than one object
    by = paper[paper["sensor"].isin(["ideal", "encoder"])].groupby(["base", "controller"])
    needs_high, holds_default, lost_low = [], [], []
    for (base, ctrl), g in by:
        if g["mu"].nunique() < 2:
            continue
        outcome = g.groupby("mu")["held"].all()
        mus = sorted(outcome.index)
        held_mus = [m for m in mus if outcome[m]]
        label = f"{base} {ctrl}"
        if not held_mus:
            continue
        lowest = held_mus[0]
        dflt = g.loc[g["object"] == "default", "mu"]
        mu_default = float(dflt.iloc[0]) if len(dflt) else math.nan
        if not math.isnan(mu_default) and lowest > mu_default:
            needs_high.append(f"{label} (holds from μ = {sig(lowest)})")
        elif not outcome[mus[0]]:
            lost_low.append(f"{label} (lost at μ = {sig(mus[0])})")
        else:
            holds_default.append(label)
    if needs_high or holds_default or lost_low:
        parts = []
        if holds_default:
            parts.append(f"held at every μ run: {', '.join(holds_default)}")
        if lost_low:
            parts.append(f"held at the default μ but lost with the low-friction contact: {', '.join(lost_low)}")
        parts.append(
            "need the high-friction preset (object=high_friction): "
            + (", ".join(needs_high) if needs_high else "none of the scenarios run, all of which hold at the default μ")
        )
        out.append("The paper's claims by grip: " + "; ".join(parts) + ".")
    # the paper's noise over seeds: the drop times of SMC and PD
    noisy = paper[(paper["sensor"] == "gaussian_paper") & (paper["object"] == "default")]
    if noisy["seed"].nunique() > 1:
        texts = []
        for ctrl in ("smc", "pd"):
            g = noisy[noisy["controller"] == ctrl]
            if g.empty:
                continue
            t = g["fail_time"].astype(float)
            fast = int((t <= FAST_DROP_S).sum())
            lost = int((~g["held"]).sum())
            t_ok = t.dropna()
            span = f", at {sig(1e3 * t_ok.min())} … {sig(1e3 * t_ok.max())} ms" if len(t_ok) else ""
            texts.append(f"{ctrl.upper()} lost it in {lost} of {len(g)} seeds{span} ({fast} within 10.5 ms)")
        if texts:
            smc = noisy[noisy["controller"] == "smc"]["fail_time"].astype(float)
            pdt = noisy[noisy["controller"] == "pd"]["fail_time"].astype(float)
            verdict = ""
            if len(smc) and len(pdt) and smc.notna().all() and pdt.notna().all():
                ratio = smc.median() / pdt.median()
                last = 1e3 * max(smc.max(), pdt.max())
                verdict = (
                    f"; SMC's median drop time is {sig(ratio)}× PD's ({sig(1e3 * smc.median())} against "
                    f"{sig(1e3 * pdt.median())} ms)"
                    + (
                        f", but both lose the object within the first {sig(last)} ms of the run: at the paper's noise "
                        "neither controller holds it, as before the friction-limited grasp"
                        if last <= 50
                        else ""
                    )
                )
            out.append("At the paper's noise (σ² = 0.005 rad²) with friction: " + "; ".join(texts) + verdict + ".")
    return out


def summary(res: Results, comps: list[Comparison]) -> str:
    """One paragraph: where the reproduction agrees with the paper and where it does not, then the other findings."""
    return " ".join(summary_items(res, comps) + general_items(res))


def summary_items(res: Results, comps: list[Comparison]) -> list[str]:
    """What agrees with the paper and what does not, one item each; none without a run of its scenarios."""
    if not comps:
        return []
    s: list[str] = []
    paper = paper_table2()
    paper_vals = [float(v) for c in paper.columns[2:] for v in paper[c] if v.strip()]
    ours = [1e3 * float(v) for c in comps for cell in (c.smc, c.pd) if cell is not None and cell.ok for v in cell.ise]
    if ours:
        s.append(
            f"Magnitudes: our largest Table 2 entry is {sig(max(ours))}×10⁻³ rad²·s against the paper's "
            f"{sig(max(paper_vals), 5)}×10⁻³, as expected for a model tracking to millimetres (MODEL §9 item 8; "
            "the gap, and the units that could explain it: 'Which unit did the paper use?'); only orderings and "
            "ratios are compared."
        )
    compared = [c for c in comps if c.wins is not None]
    if compared:
        wins = "; ".join(f"{c.scenario.label} {c.wins}/6 (paper {c.paper_wins[0]}/{c.paper_wins[1]})" for c in compared)
        all_win = all(c.wins == 6 for c in compared)
        s.append(
            "SMC against PD, joints where SMC's ISE is lower: "
            + wins
            + (
                ". The paper's claim that SMC is better in all conditions holds here on every joint."
                if all_win
                else ". The paper's claim that SMC is better in all conditions does not hold on every joint here."
            )
        )
        # The paper's noise row is at sigma ~ 0.07-0.1 rad: only a run at that noise is its counterpart, not
        # the encoder-level one (1e-4 rad) where our comparison under noise is made.
        like = [c for c in compared if c.scenario.paper_row != "noise_sigma_0.1" or "gaussian" in c.scenario.label]
        # a row run with another object that gave the same ISE ratios (e.g. a grip that never slides at either
        # mu) is the same result again: counted once
        distinct: dict[tuple, Comparison] = {}
        for c in like:
            distinct.setdefault((c.scenario.paper_row, tuple(np.nan_to_num(c.ours, nan=-1.0).tolist())), c)
        repeats = len(like) - len(distinct)
        agree = sum(
            int(((c.ours < 1) == (c.paper < 1))[~np.isnan(c.paper) & ~np.isnan(c.ours)].sum())
            for c in distinct.values()
        )
        total = sum(int((~np.isnan(c.paper) & ~np.isnan(c.ours)).sum()) for c in distinct.values())
        if total:  # only scenarios run at the paper's own conditions compare with its orderings
            again = (
                f"; {repeats} row(s) run with another object gave the same ratios as a row above, bit for bit, and "
                "are counted once"
                if repeats
                else ""
            )
            s.append(
                f"The ordering of SMC and PD per joint agrees with the paper's table on {agree} of {total} joints of "
                f"the {len(distinct)} distinct results that correspond to its rows (not counting our encoder-noise "
                f"run, which is not the paper's noise level{again})."
            )
    # The paper's PD entries below its own SMC's (e.g. circle PD θ12 = 0.0005, θ13 = 0.001).
    odd: list[str] = []
    pd_runs: list[tuple[Scenario, str]] = []
    for c in comps:
        bad = [k for k in range(6) if not math.isnan(c.paper[k]) and c.paper[k] > 1]
        if not bad:
            continue
        pd_vals = paper[(paper["scenario"] == c.scenario.paper_row) & (paper["controller"] == "PD")].iloc[0]
        names = ", ".join(f"{THETA[k]} = {pd_vals[f'theta{THETA[k][1:]}']}" for k in bad)
        if c.wins is None:
            continue
        ours_k = ", ".join(f"{THETA[k]} {sig(1e3 * c.pd.ise[k])}" for k in bad)
        repro = [k for k in bad if c.ours[k] > 1]
        tag = "reproduced" if len(repro) == len(bad) else "not reproduced"
        odd.append(f"{c.scenario.label}: paper PD {names} (below its SMC) — {tag}, our PD gives {ours_k}")
        if tag == "not reproduced" and c.pd is not None:
            pd_runs.append((c.scenario, str(c.pd.runs["run_dir"].iloc[0])))
    if odd:
        s.append("The paper's near-zero PD entries: " + "; ".join(odd) + ".")
    if pd_runs:
        sc, run_dir = pd_runs[0]
        sag, joint_min = hold_errors(res, run_dir)
        why = (
            "PD compensates the arms' own gravity but has no model of the load, so it sags under the 5 N squeeze "
            "and the payload, and every joint carries a steady error"
        )
        if not math.isnan(sag):
            why += (
                f" (in {sc.label}, during the final hold PD's end-effectors stay {sig(sag)} mm off their commands and "
                f"its smallest mean joint error is {sig(joint_min)} mrad)"
            )
        s.append("Why: " + why + "; near-zero ISE on a joint that carries the load is not reachable for this PD.")
    noisy = [c for c in comps if c.scenario.paper_row == "noise_sigma_0.1"]
    for c in noisy:
        cells = [(n, cell) for n, cell in (("SMC", c.smc), ("PD", c.pd)) if cell is not None]
        failed = [(n, cell) for n, cell in cells if not cell.ok]
        texts = []
        for n, cell in failed:
            text = f"{n} {drop_text(cell.runs)}"
            t_off = path_lost_time(res, cell)
            if not math.isnan(t_off):
                text += f", though it was already over {sig(PATH_LOST_MM)} mm off the path at t = {sig(t_off, 4)} s"
            texts.append(text)
        if failed and len(failed) == len(cells):
            who = "both controllers" if len(cells) == 2 else "the controller"
            s.append(f"{c.scenario.label}: {who} lost the object ({'; '.join(texts)}), as MODEL §6 expects.")
        elif failed:
            s.append(f"{c.scenario.label}: {'; '.join(texts)}; the other controller held it.")
        elif c.wins is not None:
            s.append(f"{c.scenario.label}: both held the object; SMC lower on {c.wins}/6 joints.")
    copies = shifted_copies(paper) if compared else []
    if copies:
        rows = "; ".join(f"its {ctrl} row '{b}' repeats its row '{a}' ({hits} of {n} values within 1 %)"
                         for ctrl, b, a, hits, n in copies)  # fmt: skip
        s.append(
            f"Note on the paper's table: {rows}, each shifted one column to the left, so those rows may not be "
            "independent results."
        )
    s += friction_sentences(res)
    return s


def general_items(res: Results) -> list[str]:
    """Findings of any study: the sweeps' ends, the grip (the report's 'Findings' beside the paper's)."""
    s = sweep_sentences(res)
    mu = res.runs.loc[res.runs["status"] == "ok", "mu_req_max"].astype(float)
    if len(mu):
        s.append(
            f"Grip: max μ_req over the runs that held the object ranges {sig(mu.min())} … {sig(mu.max())}"
            + (
                "; above 1 a 5 N squeeze on a 1 kg object needs more friction than most grippers have (MODEL §3)."
                if mu.max() > 1
                else "."
            )
        )
    return s


__all__ = [
    "friction_sentences",
    "general_items",
    "summary_items",
    "hold_errors",
    "path_lost_time",
    "shifted_copies",
    "summary",
    "sweep_sentences",
]
