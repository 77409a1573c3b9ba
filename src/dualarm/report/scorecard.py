"""The paper's claims, one row each, judged on paired runs over seeds.

It reads the runs of a folder that holds SMC and PD over two or more seeds (common random
numbers: a seed draws the same encoder noise for both) on the circle, the square and the
circle under the payload step, and the paper's-noise runs (``paper_table2`` has them: its
``seeds_*`` blocks, 30 seeds each, and ``paper_noise``). A claim's verdict:

- **holds**: the evidence is significant in its direction (Holm-adjusted p < 0.05 across the
  claims of the card);
- **fails**: significant in the other direction (or, for the noise claim, the object is lost
  in more than 5 % of the runs with 95 % confidence);
- **inconclusive**: neither, or too few seeds (fewer than 6 pairs).

Tests, chosen for each claim's form (all two-sided, so that "fails" is a finding too):

- *SMC's ISE below PD's on every joint, per scenario*: a Wilcoxon signed-rank test of
  SMC − PD per joint; the claim (all six) is judged by the intersection-union principle: its p
  is the largest of the six, and it holds only when every joint's SMC is lower. Effect: the
  geometric mean over seeds of SMC/PD total ISE.
- *tracking under 1 mm* (SMC's worst end-effector error) and *squeeze held at 5 N* (SMC's RMS
  squeeze error against 0.5 N, a tenth of the squeeze): one-sample t-tests of the per-seed value
  against the bound. Effect: the mean over the bound.
- *larger errors at the square's corners*: SMC's worst end-effector error on the square against
  the circle, paired by seed (Wilcoxon). Effect: the mean ratio.
- *robust to the payload step*: the increase of SMC's total ISE from the nominal circle to the
  payload step against PD's, paired by seed (Wilcoxon on the two increases). Effect: the ratio
  of the mean increases.
- *robust to the paper's noise*: the share of the paper's-noise runs (σ² = 0.005 rad²) where
  SMC lost the object; fails when the Wilson interval's lower end is above 5 %, holds when its
  upper end is below. p: an exact binomial test against 5 %.

**Object-level control against joint-space control** (:func:`object_claims`, docs/model.md §14):
where a folder holds an object-level law (:data:`OBJECT_LAWS`) and the joint-space laws over the
same seeds on the circle and the square, its targets are judged the same way, as a card of their
own (Holm across it, so that the paper's card keeps its verdicts):

- *the internal force to 0.01 N RMS*: a one-sample t-test of the per-seed squeeze RMS error
  against :data:`OBJECT_SQUEEZE_BOUND_N`;
- *the squeeze RMS error below CTC's, below SMC's*: Wilcoxon on the paired differences; effect:
  the geometric mean of the ratios;
- *tracking no worse than tuned computed torque*: Wilcoxon on the paired worst end-effector
  errors; holds when the object-level law's are lower, fails when higher.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from dualarm import stats
from dualarm.report.render import Block, Heading, Para, TableBlock
from dualarm.report.tables import ISE_COLS, THETA, Table, sig

ALPHA = 0.05
MIN_PAIRS = 6
EE_BOUND_MM = 1.0
SQUEEZE_BOUND_N = 0.5
#: The object-level laws the second card judges, and the joint-space laws they are compared with.
OBJECT_LAWS = ("object_impedance", "object_impedance_adaptive", "object_impedance_hybrid_tuned")
#: [N] The object-level target: half the best joint-space law's squeeze RMS error (CTC's 0.02 N).
OBJECT_SQUEEZE_BOUND_N = 0.01


@dataclass
class Claim:
    """One claim of the paper, judged.

    Attributes
    ----------
    claim, scenario : str
    n : int
        Runs (or pairs of runs) it is judged on.
    estimate : str
        What was measured, in words (``mean 0.41 mm``).
    estimate_value : float
        Its number, in ``estimate_unit`` (NaN when the estimate is a count in words).
    ci_low, ci_high : float
        The 95 % interval, in ``ci_unit`` (for the noise claim: P(lost), unit ``1``).
    effect : str
        The effect size in words; ``effect_value`` its number, in ``effect_unit``.
    p, p_holm : float
        The test's p and Holm's adjustment across the card.
    direction : int
        +1 the evidence points to the claim, -1 against it, 0 neither.
    verdict : str
        ``holds``, ``fails`` or ``inconclusive ...``.
    """

    claim: str
    scenario: str
    n: int
    estimate: str
    ci: str
    effect: str
    p: float
    direction: int  # +1 the evidence points to the claim, -1 against it, 0 neither
    min_n: int = MIN_PAIRS  # runs below which no verdict is given (an exact test needs fewer)
    p_holm: float = math.nan
    verdict: str = ""
    estimate_value: float = math.nan
    estimate_unit: str = ""
    ci_low: float = math.nan
    ci_high: float = math.nan
    ci_unit: str = ""
    effect_value: float = math.nan
    effect_unit: str = ""
    sensor: str = ""  # the judged runs' sensor and its rate estimate, in words (:func:`sensor_text`)


def _ttest(x: np.ndarray, bound: float) -> float:
    x = x[np.isfinite(x)]
    if x.size < MIN_PAIRS:
        return math.nan
    return stats.ttest_p(x, bound)


#: The runs the scorecard judges (beside the path, the disturbance and the controller): the
#: encoder, the default object and payload, an exact model, the ideal actuator, no joint friction,
#: the nominal plant (no population drawn).
BASE = {
    "sensor": "encoder",
    "object": "default",
    "payload": "nominal",
    "uncertainty": "none",
    "actuator": "ideal",
    "joint_friction": "none",
    "population": "nominal",
}


def _cell(runs: pd.DataFrame, controller: str, path: str, disturbance: str, base: dict[str, str]) -> pd.DataFrame:
    mask = (runs["controller"] == controller) & (runs["path"] == path) & (runs["disturbance"] == disturbance)
    for column, value in base.items():
        if column in runs.columns:
            mask &= runs[column] == value
    return runs[mask].drop_duplicates("seed").set_index("seed")


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] == "ok"]


SCENARIOS = {
    "circle": ("circle", "none"),
    "square": ("square", "none"),
    "circle + payload step": ("circle", "payload_step"),
}


def claims(runs: pd.DataFrame, base: dict[str, str] | None = None) -> list[Claim]:
    """Every claim the runs can judge (see the module docstring).

    ``base``: the choices the judged runs must have besides path, disturbance and controller
    (:data:`BASE` by default; ``{}`` for runs already chosen, e.g. one setting of a study).
    """
    runs = stats.add_derived(runs)
    base = BASE if base is None else base
    out: list[Claim] = []
    cells = {(c, name): _cell(runs, c, *where, base) for c in ("smc", "pd") for name, where in SCENARIOS.items()}
    for name in SCENARIOS:
        a, b = _ok(cells[("smc", name)]), _ok(cells[("pd", name)])
        common = a.index.intersection(b.index)
        if len(common) < 2:
            continue
        ps, lower = [], []
        for col in ISE_COLS:
            d = (a.loc[common, col] - b.loc[common, col]).to_numpy(float)
            ps.append(stats.wilcoxon_p(d, MIN_PAIRS))
            lower.append(float(np.median(d)) < 0)
        ratio = np.exp(np.mean(np.log((a.loc[common, "ise_sum"] / b.loc[common, "ise_sum"]).to_numpy(float))))
        d_sum = (a.loc[common, "ise_sum"] - b.loc[common, "ise_sum"]).to_numpy(float)
        _, _, lo, hi = stats.mean_ci(d_sum)
        p = max(ps) if all(math.isfinite(x) for x in ps) else math.nan
        direction = 1 if all(lower) else (-1 if not any(lower) else 0)
        worst = THETA[int(np.nanargmax(ps))] if all(math.isfinite(x) for x in ps) else "—"
        out.append(
            Claim("SMC's ISE is below PD's on every joint", name, len(common),
                  f"SMC lower on {sum(lower)}/6 joints (median of SMC − PD)",
                  f"total ISE SMC − PD: {sig(lo)} … {sig(hi)} rad²·s",
                  f"SMC/PD total ISE {sig(ratio)}× (geometric mean); least certain joint {worst}", p, direction,
                  estimate_value=float(sum(lower)), estimate_unit="joints of 6", ci_low=lo, ci_high=hi,
                  ci_unit="rad^2 s", effect_value=float(ratio), effect_unit="SMC/PD")
        )  # fmt: skip
    for name in SCENARIOS:
        a = _ok(cells[("smc", name)])
        if len(a) < 2:
            continue
        for col, bound, what, unit in (
            ("ee_max_mm", EE_BOUND_MM, "SMC tracks the path to under 1 mm (worst end-effector error)", "mm"),
            ("squeeze_rms_N", SQUEEZE_BOUND_N, "SMC holds the squeeze at 5 N (RMS error under 0.5 N)", "N"),
        ):
            if col not in a.columns:
                continue
            x = a[col].to_numpy(float)
            mean, _, lo, hi = stats.mean_ci(x)
            out.append(
                Claim(what, name, len(x), f"mean {sig(mean)} {unit}", f"{sig(lo)} … {sig(hi)} {unit}",
                      f"{sig(mean / bound)}× the bound", _ttest(x, bound), 1 if mean < bound else -1,
                      estimate_value=float(mean), estimate_unit=unit, ci_low=lo, ci_high=hi, ci_unit=unit,
                      effect_value=float(mean / bound), effect_unit="of the bound")
            )  # fmt: skip
    sq, ci_ = _ok(cells[("smc", "square")]), _ok(cells[("smc", "circle")])
    common = sq.index.intersection(ci_.index)
    if len(common) >= 2 and "ee_max_mm" in sq.columns:
        d = (sq.loc[common, "ee_max_mm"] - ci_.loc[common, "ee_max_mm"]).to_numpy(float)
        _, _, lo, hi = stats.mean_ci(d)
        r = float(np.mean(sq.loc[common, "ee_max_mm"])) / float(np.mean(ci_.loc[common, "ee_max_mm"]))
        out.append(
            Claim("The square's corners give larger errors than the circle (SMC, worst end-effector error)",
                  "square against circle", len(common), f"square − circle median {sig(float(np.median(d)))} mm",
                  f"{sig(lo)} … {sig(hi)} mm", f"{sig(r)}× the circle's", stats.wilcoxon_p(d, MIN_PAIRS),
                  1 if np.median(d) > 0 else -1, estimate_value=float(np.median(d)), estimate_unit="mm", ci_low=lo,
                  ci_high=hi, ci_unit="mm", effect_value=r, effect_unit="square/circle")
        )  # fmt: skip
    parts = {c: (_ok(cells[(c, "circle")]), _ok(cells[(c, "circle + payload step")])) for c in ("smc", "pd")}
    common = None
    for nominal, step in parts.values():
        idx = nominal.index.intersection(step.index)
        common = idx if common is None else common.intersection(idx)
    if common is not None and len(common) >= 2:
        inc = {c: (s.loc[common, "ise_sum"] - n.loc[common, "ise_sum"]).to_numpy(float) for c, (n, s) in parts.items()}
        d = inc["smc"] - inc["pd"]
        _, _, lo, hi = stats.mean_ci(d)
        r = float(np.mean(inc["smc"])) / float(np.mean(inc["pd"])) if np.mean(inc["pd"]) != 0 else math.nan
        rise = f"rise SMC {sig(float(np.mean(inc['smc'])))}, PD {sig(float(np.mean(inc['pd'])))} rad²·s"
        out.append(
            Claim("SMC is robust to the payload step: its ISE rises less than PD's", "circle, 1 N step at 2.3 s",
                  len(common), rise,
                  f"SMC − PD rise: {sig(lo)} … {sig(hi)} rad²·s", f"SMC's rise {sig(r)}× PD's",
                  stats.wilcoxon_p(d, MIN_PAIRS),
                  1 if np.median(d) < 0 else -1, estimate_value=float(np.mean(inc["smc"])), estimate_unit="rad^2 s",
                  ci_low=lo, ci_high=hi, ci_unit="rad^2 s", effect_value=r, effect_unit="SMC/PD")
        )  # fmt: skip
    noisy = runs[(runs["controller"] == "smc") & (runs["sensor"] == "gaussian_paper") & (runs["object"] == "default")]
    if "actuator" in noisy.columns:
        noisy = noisy[(noisy["actuator"] == "ideal") & (noisy["joint_friction"] == "none")]
    if "population" in noisy.columns and "population" in base:
        noisy = noisy[noisy["population"] == base["population"]]
    if len(noisy):
        k, n = int((noisy["status"] != "ok").sum()), len(noisy)
        low, high = stats.wilson(k, n)
        direction = -1 if low > ALPHA else (1 if high < ALPHA else 0)
        out.append(
            Claim("SMC is robust to the paper's noise (σ² = 0.005 rad²): it keeps the object", "circle, paper's noise",
                  n, f"object lost in {k}/{n} runs", f"P(lost) {low:.0%} … {high:.0%} (Wilson)",
                  f"{k / n:.0%} lost", stats.binom_p(k, n, ALPHA), direction, min_n=1,
                  estimate_value=float(k), estimate_unit=f"runs lost of {n}", ci_low=low, ci_high=high,
                  ci_unit="P(lost)", effect_value=k / n, effect_unit="share lost")
        )  # fmt: skip
    judged = runs
    for column, value in base.items():
        if column in judged.columns:
            judged = judged[judged[column] == value]
    usual = sensor_text(judged[judged["controller"].isin(["smc", "pd"])])
    for c in out:
        c.sensor = sensor_text(noisy) if c.scenario == "circle, paper's noise" else usual
    _judge(out)
    return out


def _paired(a: pd.DataFrame, b: pd.DataFrame, col: str, claim: str, scenario: str, unit: str, who: str) -> Claim | None:
    """``a`` below ``b`` on ``col``, paired by seed (Wilcoxon, two-sided); None with fewer than two pairs."""
    common = a.index.intersection(b.index)
    if len(common) < 2 or col not in a.columns:
        return None
    x, y = a.loc[common, col].to_numpy(float), b.loc[common, col].to_numpy(float)
    d = x - y
    _, _, lo, hi = stats.mean_ci(d)
    ratio = float(np.exp(np.mean(np.log(x / y))))
    return Claim(claim, scenario, len(common), f"median of the differences {sig(float(np.median(d)))} {unit}",
                 f"{sig(lo)} … {sig(hi)} {unit}", f"{sig(ratio)}× {who}'s (geometric mean)",
                 stats.wilcoxon_p(d, MIN_PAIRS), 1 if np.median(d) < 0 else -1, estimate_value=float(np.median(d)),
                 estimate_unit=unit, ci_low=lo, ci_high=hi, ci_unit=unit, effect_value=ratio,
                 effect_unit=f"ratio to {who}")  # fmt: skip


def object_claims(runs: pd.DataFrame, base: dict[str, str] | None = None) -> list[Claim]:
    """The object-level targets (see the module docstring), judged as one card; empty without an object-level law.

    ``base``: as :func:`claims` takes it. Rows per law of :data:`OBJECT_LAWS` and path (circle,
    square) present: the squeeze RMS error against :data:`OBJECT_SQUEEZE_BOUND_N`, against CTC's and
    SMC's (for a law with the fixed squeeze: the metric is the error against it), and the worst
    end-effector error against tuned CTC's; a comparison needs both laws' runs.
    """
    base = BASE if base is None else base
    out: list[Claim] = []
    for law in OBJECT_LAWS:
        for path in ("circle", "square"):
            a = _ok(_cell(runs, law, path, "none", base))
            if len(a) < 2:
                continue
            fixed = "cfg.controller.squeeze" not in a.columns or (a["cfg.controller.squeeze"] == "fixed").all()
            if not fixed:  # squeeze_rms_N is the error against the task's squeeze, which it leaves on purpose
                c = _paired(a, _ok(_cell(runs, "ctc_tuned", path, "none", base)), "ee_max_mm",
                            f"{law} tracks at least as well as tuned CTC (worst end-effector error)", path, "mm",
                            "tuned CTC")  # fmt: skip
                out += [c] if c is not None else []
                continue
            x = a["squeeze_rms_N"].to_numpy(float)
            mean, _, lo, hi = stats.mean_ci(x)
            bound = OBJECT_SQUEEZE_BOUND_N
            out.append(
                Claim(f"{law} holds the internal force to {sig(bound)} N RMS", path, len(x), f"mean {sig(mean)} N",
                      f"{sig(lo)} … {sig(hi)} N", f"{sig(mean / bound)}× the bound", _ttest(x, bound),
                      1 if mean < bound else -1, estimate_value=float(mean), estimate_unit="N", ci_low=lo,
                      ci_high=hi, ci_unit="N", effect_value=float(mean / bound), effect_unit="of the bound")
            )  # fmt: skip
            for other, who in (("ctc", "CTC"), ("smc", "SMC")):
                c = _paired(a, _ok(_cell(runs, other, path, "none", base)), "squeeze_rms_N",
                            f"{law}'s squeeze RMS error is below {who}'s", path, "N", who)  # fmt: skip
                if c is not None:
                    out.append(c)
            c = _paired(a, _ok(_cell(runs, "ctc_tuned", path, "none", base)), "ee_max_mm",
                        f"{law} tracks at least as well as tuned CTC (worst end-effector error)", path, "mm",
                        "tuned CTC")  # fmt: skip
            if c is not None:
                out.append(c)
    if out:
        usual = sensor_text(_based(runs, base)[lambda r: r["controller"].isin(OBJECT_LAWS)])
        for c in out:
            c.sensor = usual
        _judge(out)
    return out


def _based(runs: pd.DataFrame, base: dict[str, str]) -> pd.DataFrame:
    for column, value in base.items():
        if column in runs.columns:
            runs = runs[runs[column] == value]
    return runs


RATE_WORDS = {"ideal": "the true rate", "difference": "the backward difference"}


def sensor_text(runs: pd.DataFrame) -> str:
    """The sensors of ``runs`` in words, each with its rate estimate: ``encoder (σ = 0.0001 rad; rate: a 50 Hz
    filtered difference)``; ``""`` without the sensor's columns."""
    if "sensor" not in runs.columns or runs.empty:
        return ""
    parts = []
    for name, g in runs.groupby("sensor", sort=True):
        r = g.iloc[0]
        velocity = str(r.get("cfg.sensor.velocity", ""))
        rate = RATE_WORDS.get(velocity, "")
        if velocity == "filtered_difference":
            rate = f"a {sig(float(r.get('cfg.sensor.cutoff_hz', math.nan)))} Hz filtered difference"
        sigma = float(r.get("cfg.sensor.sigma", math.nan))
        bits = r.get("cfg.sensor.bits")
        what = [f"σ = {sig(sigma)} rad" if sigma > 0 else "no noise"]
        if bits is not None and bits == bits and str(bits) not in ("", "None"):
            what.append(f"{int(float(bits))} bits")
        parts.append(f"{name} ({', '.join(what)}; rate: {rate or velocity or '?'})")
    return "; ".join(parts)


def _judge(card: list[Claim]) -> None:
    adj = stats.holm(np.array([c.p for c in card], dtype=float))
    for c, p in zip(card, adj, strict=True):
        c.p_holm = float(p)
        if c.n < c.min_n or not math.isfinite(p):
            c.verdict = "inconclusive (too few runs)"
        elif p < ALPHA and c.direction > 0:
            c.verdict = "holds"
        elif p < ALPHA and c.direction < 0:
            c.verdict = "fails"
        else:
            c.verdict = "inconclusive"


#: The columns of ``scorecard.csv``: numbers with their units, the words beside them.
CSV_COLUMNS = ["claim", "scenario", "sensor", "n", "estimate", "estimate_value", "estimate_unit", "ci_low", "ci_high",
               "ci_unit", "effect", "effect_value", "effect_unit", "p", "p_holm", "verdict"]  # fmt: skip


def table(card: list[Claim], nominal_only: dict[tuple[str, str], list[str]] | None = None) -> Table:
    """The scorecard as the report shows it; a claim that fails is marked (row class ``fail``).

    ``nominal_only``: ``(claim, scenario) -> populations where it does not hold``, for the claims
    that hold only on the nominal plant (:func:`dualarm.report.population.nominal_only`), said in
    their verdict.
    """
    t = Table(["Claim (the paper's)", "Scenario", "Sensor (rate estimate)", "n", "Estimate", "95 % CI", "Effect size",
               "p", "Holm p", "Verdict"])  # fmt: skip
    for i, c in enumerate(card):
        where = (nominal_only or {}).get((c.claim, c.scenario))
        verdict = ("✗ " if c.verdict == "fails" else "") + c.verdict
        if where:
            verdict += f" — only on the nominal plant; not on {', '.join(where)}"
        t.rows.append([c.claim, c.scenario, c.sensor, str(c.n), c.estimate, c.ci, c.effect, sig(c.p), sig(c.p_holm),
                       verdict])  # fmt: skip
        if c.verdict == "fails":
            t.row_class[i] = "fail"
    return t


def section(res, nominal_only: dict[tuple[str, str], list[str]] | None = None) -> tuple[list[Block], pd.DataFrame]:
    """The scorecard's blocks and table (``scorecard.csv``); nothing without seeded SMC and PD runs.

    ``nominal_only``: the claims that hold only on the nominal plant, as :func:`table` takes them
    (:func:`dualarm.report.population.nominal_only`, which judges with this module's claims).
    """
    card = claims(res.runs)
    objects = object_claims(res.runs)
    if not card:
        if not objects:
            return [], pd.DataFrame()
        return _object_blocks(objects, 2), pd.DataFrame([{k: c.__dict__[k] for k in CSV_COLUMNS} for c in objects])
    only = nominal_only or {}
    counts = pd.Series([c.verdict.split(" (")[0] for c in card]).value_counts()
    blocks: list[Block] = [
        Heading(2, "The paper's claims, judged"),
        Para(
            f"{len(card)} claims: {', '.join(f'{v} {k}' for k, v in counts.items())}. Each is judged on runs paired by "
            "seed (common random numbers, encoder noise σ = 1e-4 rad, so that seeds differ), with a two-sided test "
            f"whose p-values are Holm-adjusted across the card; a verdict needs Holm's p < {ALPHA:g} (tests and "
            "bounds: dualarm.report.scorecard). A claim that fails is marked ✗. scorecard.csv has the numbers "
            "(the intervals' ends and their units), scorecard.tex the table for a paper. The sensor column gives "
            "each row's sensor and its rate estimate: the encoder's rate is a filtered difference, not the true "
            "rate, so its rows judge the filtered loop and the noise together; Table 2's row with sensor=filtered "
            "(the filter without the noise) separates the two. "
            "The runs meet the nominal "
            "plant: their seeds differ only in the noise, so a p-value here measures the noise realisation, not the "
            "spread of real plants; dualarm-study population judges the same claims on plants drawn within stated "
            "tolerances (MODEL §12)."
        ),
        TableBlock(table(card, only)),
    ]
    if only:
        blocks.append(
            Para(
                f"{len(only)} of the claims that hold here hold only on the nominal plant: on a population of plants "
                "drawn within stated tolerances they do not (marked in the verdict; the population section below "
                "has the numbers)."
            )
        )
    blocks += _object_blocks(objects)
    return blocks, pd.DataFrame([{k: c.__dict__[k] for k in CSV_COLUMNS} for c in [*card, *objects]])


def _object_blocks(card: list[Claim], level: int = 3) -> list[Block]:
    """The object-level card's heading (at ``level``), sentence and table (nothing for an empty card)."""
    if not card:
        return []
    counts = pd.Series([c.verdict.split(" (")[0] for c in card]).value_counts()
    t = table(card)
    t.header[0] = "Target (object-level control)"
    return [
        Heading(level, "Object-level control against joint-space control, judged"),
        Para(
            f"{len(card)} targets: {', '.join(f'{v} {k}' for k, v in counts.items())}. The fixed-squeeze laws' "
            f"squeeze RMS error is judged against {sig(OBJECT_SQUEEZE_BOUND_N)} N (half computed torque's) and against "
            "computed torque's and SMC's, and every object-level law's worst end-effector error against tuned "
            "computed torque's, on runs paired by seed as for the paper's claims; Holm's adjustment is across these "
            "rows (a card of their own); scorecard.csv has them after the paper's (MODEL §14)."
        ),
        TableBlock(t),
    ]
