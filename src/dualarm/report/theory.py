"""The sliding-mode theory section of the report (the ``smc_theory`` study, MODEL §13).

It appears when the folder holds runs of blocks named ``ts_*`` or ``tsme_*`` (the control period
T_s swept, the integration step fixed; the exact model and the model error), ``mu_*`` (the motor
lag swept), ``layer`` or ``reach``. From the metrics rows (and, for reaching, the time series):

- the steady sliding accuracy ``sacc{ij}`` (the largest |s| over a run's second half) against
  T_s and against the lag, one point per joint and run, with the log-log slope fitted by least
  squares (one intercept per joint, one slope) and its t-interval, against the theory's order
  (sign SMC 1, super-twisting 2, Levant 2007);
- that the integration step does not matter (block ``integrator``: the same T_s, other substeps);
- the implicit sign SMC beside the explicit one and the boundary layer: ISE and chattering per T_s;
- harmonic balance on the arm (block ``relay_joint``): joint 1's chattering through the motor lag
  against the describing function's amplitude and frequency;
- the boundary layer's band (block ``layer``): sup |s| against eps and sup |e| against eps / lam over
  the seeds, and the ISE against chattering as eps varies;
- reaching (block ``reach``, from the runs' time series): joint 1's time to the surface against
  Slotine and Li's bound, and super-twisting's convergence time against Moreno and Osorio's;
- matched and unmatched disturbances (blocks ``matched``, ``unmatched``: :mod:`dualarm.report.invariance`).

Each check has a figure, a fitted value with its interval and a verdict: *holds* when the
interval contains the theory's order, *departs* otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from dualarm.report.load import CFG, Results
from dualarm.report.render import Block, Bullets, FigureBlock, Heading, Para, TableBlock
from dualarm.report.tables import ISE_COLS, Table, sig
from dualarm.schema import JOINTS

TS = "ts_"
INTEGRATOR = "integrator"
LAYER = "layer"
REACH = "reach"
#: The bound on the model error's torque the switching gain is documented against (dualarm.controllers.smc:
#: about 0.4 N m at the shoulder under a 20 % mass error); none with the exact model.
MODEL_ERROR_TORQUE = 0.4
#: The integration step "does not matter" when sup |s| moves by less than this between substeps: a
#: twentieth of what halving T_s does to a first-order law (a factor 2).
STEP_TOLERANCE = 0.05
#: An order law is asymptotic: a slope within this of the order "holds to 0.1" when the interval, narrow
#: on noise-free runs, excludes the order itself. Over the sweep's factor of 16 the law's constant then
#: moves by less than 16^0.1 = 1.3.
NEAR = 0.1


@dataclass(frozen=True)
class Check:
    """One accuracy check: the blocks it reads, what is swept and each law's expected order.

    ``orders`` maps a controller to ``(order, source)``.
    """

    prefix: str
    label: str
    x: str
    xlabel: str
    orders: dict[str, tuple[float, str]]
    alternatives: dict[str, tuple[float, str]] = dataclasses.field(default_factory=dict)


_LEVANT = "Levant 2007"
_PVF = "Pérez-Ventura and Fridman 2017"
#: The checks, in the report's order (MODEL §13 derives the orders that are not the literature's).
CHECKS = (
    Check("ts_", "T_s, exact model", "sim.dt", "T_s [ms]", {
        "smc": (1.0, _LEVANT), "sta": (2.0, _LEVANT),
        "smc_implicit": (2.0, "§13: T_s d, d = O(T_s)"), "smc_sat": (1.0, "§13: ε d / (g K), d = O(T_s)")}),
    Check("tsme_", "T_s, model error", "sim.dt", "T_s [ms]", {
        "smc": (1.0, _LEVANT), "sta": (2.0, _LEVANT),
        "smc_implicit": (1.0, "§13: T_s d"), "smc_sat": (0.0, "§13: ε d / (g K)")}),
    Check("mu_", "motor lag", "actuator.time_constant", "motor lag μ [ms]", {
        "smc": (1.0, _PVF), "sta": (2.0, _PVF)}, {"smc": (0.0, "harmonic balance of the sampled relay")}),
)  # fmt: skip
LEVEL = 0.95


@dataclass(frozen=True)
class Slope:
    """A fitted log-log slope and its interval.

    Attributes
    ----------
    slope, low, high : float
        The slope d log y / d log x and its two-sided ``level`` t-interval.
    n : int
        Points fitted.
    dof : int
        Residual degrees of freedom (n less the slope and one intercept per group).
    """

    slope: float
    low: float
    high: float
    n: int
    dof: int

    def contains(self, order: float) -> bool:
        """True when the interval contains ``order``."""
        return bool(self.low <= order <= self.high)

    @property
    def text(self) -> str:
        """``1.02 [0.98, 1.06]``."""
        return f"{self.slope:.3f} [{self.low:.3f}, {self.high:.3f}]" if math.isfinite(self.slope) else "—"


def loglog_slope(x: np.ndarray, y: np.ndarray, group: np.ndarray | None = None, level: float = LEVEL) -> Slope:
    """The slope of ``log y = a_g + b log x`` by least squares, one intercept ``a_g`` per group.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
        Positive values (others are dropped).
    group : ndarray, shape (n,), optional
        The group of each point (e.g. the joint): the fit shares the slope, not the level.
    level : float
        The interval's confidence.

    Returns
    -------
    Slope
        NaN when fewer points than parameters + 1 remain; a zero-width interval when the
        points lie exactly on the line.
    """
    from scipy import stats

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    g = np.zeros(len(x), dtype=int) if group is None else pd.factorize(np.asarray(group))[0]
    keep = (x > 0) & (y > 0) & np.isfinite(x) & np.isfinite(y)
    lx, ly, g = np.log(x[keep]), np.log(y[keep]), g[keep]
    groups = np.unique(g)
    n, p = len(lx), len(groups) + 1
    nan = float("nan")
    if n < p + 1:
        return Slope(nan, nan, nan, n, max(n - p, 0))
    A = np.column_stack([lx, *((g == k).astype(float) for k in groups)])
    coef, *_ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - A @ coef
    dof = n - p
    sigma2 = float(resid @ resid) / dof
    cov = sigma2 * np.linalg.pinv(A.T @ A)
    half = float(stats.t.ppf(0.5 + level / 2.0, dof)) * math.sqrt(max(cov[0, 0], 0.0))
    b = float(coef[0])
    return Slope(b, b - half, b + half, n, dof)


def relay_lag_cycle(g: float, k: float, ts: float, mu: float) -> tuple[float, float]:
    """Harmonic balance of a sampled relay driving a first-order lag and an integrator.

    The loop ``ds/dt = -g tau_m``, ``mu dtau_m/dt = K sign(s_k) - tau_m``, the relay sampled every
    ``ts`` and held: the hold is taken as a delay of half a period, so the loop is
    ``g exp(-s ts / 2) / (s (mu s + 1))``. Its phase reaches -180 degrees where
    ``atan(omega mu) + omega ts / 2 = pi / 2``, and the relay's describing function
    ``4 K / (pi A)`` then gives the amplitude ``A = 4 K g / (pi omega sqrt(1 + (omega mu)^2))``.
    For ``mu >> ts``: ``omega = sqrt(2 / (mu ts))`` and ``A = 2 g K ts / pi``, independent of ``mu``.

    Parameters
    ----------
    g : float
        The joint's input gain on ds/dt [1 / (kg m^2)].
    k : float
        The relay's amplitude K [N m].
    ts : float
        The sampling period [s].
    mu : float
        The lag's time constant [s].

    Returns
    -------
    amplitude : float
        Of s [rad/s].
    omega : float
        The oscillation's frequency [rad/s].
    """
    from scipy.optimize import brentq

    omega = float(brentq(lambda w: math.atan(w * mu) + w * ts / 2.0 - math.pi / 2.0, 1e-12, math.pi / ts))
    return 4.0 * k * g / (math.pi * omega * math.sqrt(1.0 + (omega * mu) ** 2)), omega


def _blocks(runs: pd.DataFrame, prefix: str) -> pd.DataFrame:
    if "scenario" not in runs.columns:
        return runs.iloc[0:0]
    return runs[runs["scenario"].fillna("").astype(str).str.startswith(prefix)]


def _lag(value: object) -> float:
    """The motor lag of a run [s] (its first joint's ``actuator.time_constant``)."""
    if isinstance(value, str):
        value = value.strip("[]() ").split(",")[0]
    if isinstance(value, (list, tuple, np.ndarray)):
        value = value[0]
    return float(value)


def _points(runs: pd.DataFrame, xcol: str) -> pd.DataFrame:
    """One row per ok run and joint: controller, x, joint, sacc."""
    rows = []
    for _, r in runs[runs["status"] == "ok"].iterrows():
        x = _lag(r[xcol]) if "time_constant" in xcol else float(r[xcol])
        for ij in JOINTS:
            rows.append({"controller": r["controller"], "x": x, "joint": ij, "sacc": float(r[f"sacc{ij}"])})
    return pd.DataFrame(rows, columns=["controller", "x", "joint", "sacc"])


def verdict(fit: Slope, order: float) -> str:
    """``holds`` (the interval contains the order), ``holds to 0.1`` (:data:`NEAR`) or ``departs``."""
    if not (math.isfinite(order) and math.isfinite(fit.slope)):
        return "—"
    if fit.contains(order):
        return "holds"
    return f"holds to {NEAR:g}" if abs(fit.slope - order) <= NEAR else "departs"


def _why(check: Check, ctrl: str, fit: Slope, order: float, per: dict[str, float]) -> str:
    """Where a check departs, in words: the joints off the order, and what the model says of them."""
    off = [ij for ij, b in per.items() if math.isfinite(b) and abs(b - order) > NEAR]
    said = verdict(fit, order)
    if said == "holds":
        return ""
    if said.startswith("holds to") and not off:
        return "asymptotic: the noise-free runs' interval is narrower than the law's higher-order terms"
    text = f"joints off the order (by > {NEAR:g}): {', '.join('θ' + ij for ij in off) or 'none alone'}"
    if off and all(ij[1] in "23" for ij in off):
        text += (
            "; likely cause: joints 2 and 3 of an arm are coupled through the off-diagonal of the plant's "
            "M⁻¹ times the switching term's gain (K for the sign law; M^ for super-twisting, which cancels "
            "it only without model error), so the pair's sampled loop is two-dimensional and its cycle is "
            "not scaled by T_s alone; joint 1 is decoupled in M (MODEL §2)"
        )
    if check.prefix == "mu_" and ctrl == "smc" and order == 0.0:
        return (
            f"sup |s| does not grow with μ, as harmonic balance says, but falls slowly (slope {fit.slope:.2f}); "
            "the sampled relay settles on one of several coexisting cycles (on one joint 0.7 to 1.3 times the "
            "prediction, tests/test_theory.py), which a single sinusoid does not tell apart"
        )
    if check.prefix == "mu_" and ctrl == "smc":
        text += (
            "; harmonic balance of the sampled relay driving the lag and the joint's integrator, g e^(−sT_s/2) / "
            "(s (μ s + 1)), gives the amplitude 2 g K T_s / π at ω = (2 / (μ T_s))^(1/2) for μ ≫ T_s: independent "
            "of μ (order 0), the sampling and not the lag setting the chattering"
        )
    return text


def _fit_rows(pts: pd.DataFrame, check: Check) -> list[dict]:
    out = []
    for ctrl in sorted(dict.fromkeys(pts["controller"]), key=_order):
        sub = pts[pts["controller"] == ctrl]
        fit = loglog_slope(sub["x"].to_numpy(), sub["sacc"].to_numpy(), sub["joint"].to_numpy())
        per = {ij: loglog_slope(s["x"].to_numpy(), s["sacc"].to_numpy()).slope for ij, s in sub.groupby("joint")}
        xs = sorted(set(sub["x"]))
        expected = [check.orders.get(ctrl, (float("nan"), ""))]
        if ctrl in check.alternatives:
            expected.append(check.alternatives[ctrl])
        out += [{
            "check": check.label, "controller": ctrl, "order": order, "source": source, "slope": fit.slope,
            "low": fit.low, "high": fit.high, "n": fit.n,
            "joint_min": min(per.values(), default=math.nan), "joint_max": max(per.values(), default=math.nan),
            "verdict": verdict(fit, order), "why": _why(check, ctrl, fit, order, per),
            "range": f"{sig(xs[0] * 1e3)}–{sig(xs[-1] * 1e3)} ms" if xs else "", "text": fit.text,
        } for order, source in expected]  # fmt: skip
    return out


def _order(ctrl: str) -> int:
    known = ("smc", "smc_implicit", "smc_sat", "sta")
    return known.index(ctrl) if ctrl in known else len(known)


def _ticks(ax, xs: np.ndarray) -> None:
    """Log x axis ticked at the swept values, in plain numbers."""
    from matplotlib.ticker import FixedLocator, NullLocator

    ax.xaxis.set_major_locator(FixedLocator(list(xs)))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([sig(float(x)) for x in xs])


def _loglog_figure(pts: pd.DataFrame, fits: list[dict], xlabel: str, path: Path, title: str, caption: str):
    from dualarm.report.figures import PAGE, _done, _figure, _grid, _letter
    from dualarm.report.labels import controller_label

    fits = [f for k, f in enumerate(fits) if f["controller"] not in {g["controller"] for g in fits[:k]}]
    ctrls = [f["controller"] for f in fits]
    ncol = 2 if len(ctrls) > 1 else 1
    nrow = math.ceil(len(ctrls) / ncol)
    fig = _figure(PAGE if ncol == 2 else PAGE / 2, 2.0 * nrow + 0.4)
    axes = _grid(fig, nrow, ncol, top=0.3, left=0.7, wspace=0.75, hspace=0.6).ravel()
    for k, (ax, f) in enumerate(zip(axes, fits, strict=False)):
        sub = pts[pts["controller"] == f["controller"]]
        for ij, s in sub.groupby("joint"):
            ax.loglog(s["x"] * 1e3, s["sacc"], marker="o", ms=2.5, lw=0.7, label=f"θ{ij}")
        xs = np.array(sorted(set(sub["x"])))
        if len(xs) and math.isfinite(f["slope"]):
            mid = float(np.exp(np.mean(np.log(sub["sacc"][sub["sacc"] > 0]))))
            xm = float(np.exp(np.mean(np.log(xs))))
            ax.loglog(xs * 1e3, mid * (xs / xm) ** f["slope"], "k-", lw=1.2, label=f"fit {f['slope']:.2f}")
            if math.isfinite(f["order"]):
                ax.loglog(xs * 1e3, mid * (xs / xm) ** f["order"], "k--", lw=0.8, label=f"order {f['order']:g}")
        _ticks(ax, xs * 1e3)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("sup |s| [rad/s]")
        ax.grid(True, which="both", alpha=0.25)
        _letter(ax, k, f"{controller_label(f['controller'])}: {f['text']}")
        ax.legend(fontsize=5.5, ncol=2, loc="lower right")
    for ax in axes[len(fits) :]:
        ax.set_visible(False)
    return _done(fig, path, title, caption)


def _implicit_figure(runs: pd.DataFrame, path: Path):
    from dualarm.report.figures import PAGE, _done, _figure, _grid, _legend_above, _letter
    from dualarm.report.labels import controller_label

    fig = _figure(PAGE, 2.3)
    axes = _grid(fig, 1, 2, top=0.45, left=0.7, wspace=0.75).ravel()
    handles, labels = [], []
    for ctrl in ("smc", "smc_implicit", "smc_sat", "sta"):
        sub = runs[(runs["controller"] == ctrl) & (runs["status"] == "ok")].sort_values(CFG + "sim.dt")
        if sub.empty:
            continue
        ts = sub[CFG + "sim.dt"].astype(float) * 1e3
        (h,) = axes[0].loglog(ts, sub[ISE_COLS].astype(float).sum(axis=1), marker="o", ms=2.5, lw=0.9)
        axes[1].loglog(ts, sub["chattering"].astype(float), marker="o", ms=2.5, lw=0.9, color=h.get_color())
        handles.append(h)
        labels.append(controller_label(ctrl))
    for k, (ax, ylab) in enumerate(zip(axes, ("total ISE [rad²·s]", "chattering [N·m/s]"), strict=True)):
        _ticks(ax, np.array(sorted(set(runs[CFG + "sim.dt"].astype(float)))) * 1e3)
        ax.set_xlabel("T_s [ms]")
        ax.set_ylabel(ylab)
        ax.grid(True, which="both", alpha=0.25)
        _letter(ax, k)
    _legend_above(fig, handles, labels)
    return _done(
        fig, path, "The implicit sign SMC against the explicit one and the boundary layer, across T_s",
        "The nominal circle, ideal sensor, the same gains at every T_s (the integration step 0.125 ms): (a) the "
        "total ISE of the six joints, (b) the chattering (total variation of the commanded torques per second).",
    )  # fmt: skip


def _integrator(runs: pd.DataFrame) -> tuple[Table, list[dict]]:
    """sup |s| at T_s of the integrator block, for each substeps, against the finest step."""
    block = _blocks(runs, INTEGRATOR)
    t = Table(["Controller", "T_s [ms]", "steps [ms]", "largest change of sup |s| [%]", "verdict"])
    rows: list[dict] = []
    if block.empty:
        return t, rows
    ok = runs[runs["status"] == "ok"]
    sacc = [f"sacc{ij}" for ij in JOINTS]
    for (ctrl, dt), _ in block.groupby(["controller", CFG + "sim.dt"]):
        same = ok[(ok["controller"] == ctrl) & (ok[CFG + "sim.dt"].astype(float) == float(dt))]
        same = same[same["scenario"].fillna("").astype(str).str.startswith((INTEGRATOR, TS))]
        if CFG + "actuator.kind" in same.columns:
            same = same[same[CFG + "actuator.kind"].fillna("ideal") != "motor"]
        if len(same) < 2:
            continue
        same = same.sort_values(CFG + "sim.substeps")
        finest = same.iloc[-1][sacc].astype(float).to_numpy()
        change = max(float(np.max(np.abs(r[sacc].astype(float).to_numpy() / finest - 1.0))) for _, r in same.iterrows())
        steps = ", ".join(sig(float(dt) / int(k) * 1e3) for k in same[CFG + "sim.substeps"])
        verdict = "holds" if change < STEP_TOLERANCE else "departs"
        t.rows.append([ctrl, sig(float(dt) * 1e3), steps, f"{100 * change:.2g}", verdict])
        rows.append({"check": "integration step", "controller": ctrl, "change": change, "verdict": verdict})
    return t, rows


def _implicit_table(ts: pd.DataFrame) -> tuple[Table, list[str]]:
    t = Table(["T_s [ms]", "ISE sign", "ISE implicit", "ISE sat", "chattering sign [N·m/s]", "implicit", "sat",
               "sign / implicit chattering"])  # fmt: skip
    notes = []
    ok = ts[ts["status"] == "ok"]
    ratios, worse = [], []
    for dt, g in ok.groupby(CFG + "sim.dt"):
        by = {r["controller"]: r for _, r in g.iterrows()}
        if "smc" not in by or "smc_implicit" not in by:
            continue
        three = ("smc", "smc_implicit", "smc_sat")
        ise = {c: float(by[c][ISE_COLS].astype(float).sum()) if c in by else math.nan for c in three}
        ch = {c: float(by[c]["chattering"]) if c in by else math.nan for c in three}
        ratio = ch["smc"] / ch["smc_implicit"] if ch["smc_implicit"] > 0 else math.inf
        ratios.append(ratio)
        if ise["smc_implicit"] > ise["smc"]:
            worse.append(sig(float(dt) * 1e3))
        t.rows.append([sig(float(dt) * 1e3), *(sig(ise[c]) for c in ise), *(sig(ch[c]) for c in ch), f"{ratio:.3g}×"])
    if ratios:
        target = min(ratios) >= 10 and not worse
        notes.append(
            f"The implicit law's chattering is {min(ratios):.3g}× to {max(ratios):.3g}× below the explicit sign "
            f"law's at the same K and T_s, and its ISE is {'never' if not worse else 'not always'} higher"
            + (f" (higher at T_s = {', '.join(worse)} ms)" if worse else "")
            + f": the target (at least 10× less chattering, no higher ISE) {'holds' if target else 'departs'}."
        )
    return t, notes


RELAY = "relay_joint"
#: Harmonic balance "holds" on the arm within the spread of the sampled relay's coexisting cycles on
#: the single-joint loop, which a single sinusoid cannot tell apart: 0.70 to 1.32 times the amplitude,
#: 0.88 to 1.25 times the frequency (tests/test_theory.py).
HB_SPREAD = (0.35, 0.30)


def cycle_of(t: np.ndarray, s: np.ndarray) -> tuple[float, float, float]:
    """A chattering cycle's amplitude and frequency from samples of s over whole cycles.

    Returns the first harmonic's amplitude as a sinusoid's, 2^(1/2) times the RMS about the mean
    [rad/s] (what harmonic balance predicts), the largest |s| [rad/s], and the frequency [rad/s] from
    the mean time between sign changes (half a period); NaN without two sign changes.
    """
    s = np.asarray(s, dtype=float)
    flips = np.flatnonzero(np.diff(np.sign(s)) != 0)
    if len(flips) < 3:
        return math.nan, math.nan, math.nan
    half = float(np.mean(np.diff(t[flips])))
    return math.sqrt(2.0) * float(np.std(s)), float(np.max(np.abs(s))), math.pi / half


def _relay(res: Results) -> tuple[list[Block], list[dict]]:
    """Harmonic balance on the arm (block ``relay_joint``): joint 1 of each arm under the sign law
    through the motor lag, its chattering against :func:`relay_lag_cycle` with g = 1 / M11 along the run."""
    import json

    from dualarm.report.invariance import input_gains

    block = _blocks(res.runs, RELAY)
    block = block[block["status"] == "ok"]
    if block.empty:
        return [], []
    from dualarm.params import ArmConfig

    table = Table(["μ [ms]", "T_s [ms]", "joint", "g = 1/M11 [1/(kg·m²)]", "amplitude: predicted, measured [rad/s]",
                   "agreement", "sup |s| [rad/s]", "ω: predicted, measured [rad/s]", "agreement",
                   "verdict"])  # fmt: skip
    rows = []
    for _, r in block.sort_values("run_dir").iterrows():
        if not res.has_timeseries(str(r["run_dir"])):
            continue
        cfg = json.loads(r["config_json"])
        df = res.timeseries(str(r["run_dir"]))
        t = df["t"].to_numpy()
        late = t >= 0.5 * t[-1]
        arm = ArmConfig(**{k: v for k, v in cfg["arm"].items() if k in ArmConfig.__dataclass_fields__})
        g = input_gains(df[[f"q{ij}" for ij in JOINTS]].to_numpy()[late][::50], arm)
        mu, ts = _lag(cfg["actuator"]["time_constant"]), float(cfg["sim"]["dt"])
        for a in (1, 2):
            j = 3 * (a - 1)
            amp, top, omega = cycle_of(t[late], df[f"s{a}1"].to_numpy()[late])
            k = float(cfg["controller"]["k"][0])
            p_amp, p_omega = relay_lag_cycle(float(g[j]), k, ts, mu)
            rows.append({"check": "harmonic balance", "controller": str(r["controller"]), "mu": mu, "joint": f"{a}1",
                         "amplitude": amp, "amplitude_predicted": p_amp, "omega": omega, "omega_predicted": p_omega,
                         "amplitude_agreement": amp / p_amp - 1.0,
                         "omega_agreement": omega / p_omega - 1.0})  # fmt: skip
            held = abs(amp / p_amp - 1.0) <= HB_SPREAD[0] and abs(omega / p_omega - 1.0) <= HB_SPREAD[1]
            rows[-1]["verdict"] = "holds" if held else "departs"
            table.rows.append([sig(mu * 1e3), sig(ts * 1e3), f"θ{a}1", f"{g[j]:.3g}", f"{p_amp:.3g}, {amp:.3g}",
                               f"{100 * (amp / p_amp - 1):+.0f} %", f"{top:.3g}", f"{p_omega:.4g}, {omega:.4g}",
                               f"{100 * (omega / p_omega - 1):+.0f} %", rows[-1]["verdict"]])  # fmt: skip
    if not rows:
        return [], []
    da = [abs(r["amplitude_agreement"]) for r in rows]
    dw = [abs(r["omega_agreement"]) for r in rows]
    blocks: list[Block] = [
        Heading(3, "Harmonic balance on the arm"),
        Para(
            "The sign law through the first-order motor lag μ, on joint 1 of each arm: the simulator has no joint "
            "lock, but joint 1 is decoupled from the others in M (M12 = M13 = 0, MODEL §2), so with the model "
            "cancelling the Coriolis and gravity terms its sliding variable is the single-joint loop "
            "g / (s (μ s + 1)) of the harmonic balance, g = 1/M11 (here its mean over the run's second half, "
            "as M11 moves with joints 2 and 3), the relay sampled every T_s and held "
            "(a delay T_s / 2). Predicted: the describing function's amplitude and frequency "
            "(relay_lag_cycle); measured over the run's second half: the amplitude of a sinusoid of the same RMS "
            "(the first harmonic, what harmonic balance predicts; sup |s| beside it) and the frequency from the "
            "mean time between sign changes. The verdict holds within the spread of the coexisting sampled cycles "
            f"on the single-joint loop (±{HB_SPREAD[0]:.0%} on the amplitude, ±{HB_SPREAD[1]:.0%} on the frequency)."
        ),
        TableBlock(table),
        Bullets(
            [
                f"Harmonic balance predicts the amplitude within {100 * max(da):.0f} % (median "
                f"{100 * float(np.median(da)):.0f} %) and the frequency within {100 * max(dw):.0f} % (median "
                f"{100 * float(np.median(dw)):.0f} %) over {len(rows)} joint-runs; on the single-joint loop the "
                "coexisting sampled cycles spread 0.70 to 1.32 times the amplitude, 0.88 to 1.25 times the frequency "
                "(tests/test_theory.py)."
            ]
        ),  # fmt: skip
    ]
    return blocks, rows


def _mean_ci(x: np.ndarray, level: float = LEVEL) -> tuple[float, float]:
    """The mean and the half-width of its t-interval (0 for one value)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float(np.mean(x)) if len(x) else math.nan, 0.0
    half = float(stats.t.ppf(0.5 + level / 2.0, len(x) - 1)) * float(np.std(x, ddof=1)) / math.sqrt(len(x))
    return float(np.mean(x)), half


def _layer(runs: pd.DataFrame, fig_dir: Path) -> tuple[list[Block], list[dict]]:
    """The boundary layer (block ``layer``): |s| within eps and |e| within eps / lam after reaching,
    over the seeds; ISE against chattering as eps varies."""
    block = _blocks(runs, LAYER)
    block = block[block["controller"].astype(str).str.startswith("smc")]
    if block.empty:
        return [], []
    ok = block[block["status"] == "ok"]
    sacc = [f"sacc{ij}" for ij in JOINTS]
    eacc = [f"eacc{ij}" for ij in JOINTS]
    lam: list[str] = []  # the slopes are one tuple column, cfg.controller.lam
    t = Table(["ε [rad/s]", "runs", "worst sup |s| / ε (the law's s)", "runs with sup |s| > ε",
               "worst sup |e| / (ε / λ) (true e)", "runs with sup |e| > ε / λ", "total ISE [rad²·s] (95 % CI)",
               "chattering [N·m/s] (95 % CI)"])  # fmt: skip
    rows = []
    for eps, g in ok.groupby(CFG + "controller.eps"):
        eps = float(eps)
        lams = _lams(g, lam)
        s_ratio = g[sacc].astype(float).to_numpy() / eps
        e_ratio = g[eacc].astype(float).to_numpy() / layer_error_bound(eps, np.tile(lams, 2))
        ise, ise_h = _mean_ci(g[ISE_COLS].astype(float).sum(axis=1).to_numpy())
        ch, ch_h = _mean_ci(g["chattering"].astype(float).to_numpy())
        rows.append({"check": "boundary layer", "eps": eps, "runs": len(g), "s_worst": float(s_ratio.max()),
                     "s_out": int((s_ratio.max(axis=1) > 1).sum()), "e_worst": float(e_ratio.max()),
                     "e_out": int((e_ratio.max(axis=1) > 1).sum()), "ise": ise, "ise_half": ise_h,
                     "chattering": ch, "chattering_half": ch_h})  # fmt: skip
        r = rows[-1]
        t.rows.append([sig(eps), str(len(g)), f"{r['s_worst']:.3g}", f"{r['s_out']}/{len(g)}", f"{r['e_worst']:.3g}",
                       f"{r['e_out']}/{len(g)}", f"{sig(ise)} ± {sig(ise_h)}", f"{sig(ch)} ± {sig(ch_h)}"])  # fmt: skip
    sensors = sorted({str(x) for x in block.get("sensor", pd.Series(["?"])).dropna()})
    held_s = [r for r in rows if r["s_worst"] <= 1]
    held_e = [r for r in rows if r["e_worst"] <= 1]
    blocks: list[Block] = [
        Heading(3, "The boundary layer"),
        Para(
            "Slotine and Li: once s has reached the layer, the saturated law keeps |s| ≤ ε, and then |e| ≤ ε / λ "
            f"(one surface slope λ per joint). Over {len(ok)} run(s) of smc_sat (sensor: {', '.join(sensors)}), "
            "sup |s| and sup |e| over each run's second half against those bounds; a ratio above 1 is a "
            "violation. The law keeps its own s, computed from the measured angles and rates; e is the true "
            "error."
        ),
        TableBlock(t),
        Bullets(
            [
                f"|s| ≤ ε holds at ε = {', '.join(sig(r['eps']) for r in held_s) or 'none'} and is violated at "
                f"{', '.join(sig(r['eps']) for r in rows if r['s_worst'] > 1) or 'none'}: where the measured s's noise "
                "(the rate estimate's) is larger than the layer, the noise, not the law, sets the band.",
                f"|e| ≤ ε / λ holds at ε = {', '.join(sig(r['eps']) for r in held_e) or 'none'} and is violated at "
                f"{', '.join(sig(r['eps']) for r in rows if r['e_worst'] > 1) or 'none'}" + _sigma_note(ok, rows),
            ]
        ),  # fmt: skip
    ]
    floor_table, floor_rows = _floors(runs)
    if floor_table.rows:
        blocks += [
            Para(
                "Where |e| ≤ ε / λ fails, the two floors apart: the same law without noise (block sampling_floor), "
                "where only the sampling can break the band (inside the layer the sampled loop is s_{k+1} = "
                "(1 − T_s g K / ε) s_k, which is no longer a contraction once T_s g K / ε > 2: the layer then "
                "chatters as a relay of step T_s g K), and with the noise at T_s = 0.25 ms (block noise_floor), "
                "where T_s g K / ε is four times lower and the noise is left: the law's s is made of the measured "
                "angles, so the loop passes their noise (σ) to the true error."
            ),
            TableBlock(floor_table),
        ]
        rows += floor_rows
    if len(rows) >= 2:
        fig = _layer_figure([r for r in rows if r["check"] == "boundary layer"], fig_dir / "theory_layer.png")
        blocks.append(FigureBlock(fig.path, fig.title, fig.caption))
    return blocks, rows


FLOORS = ("sampling_floor", "noise_floor")


def _floors(runs: pd.DataFrame) -> tuple[Table, list[dict]]:
    """The boundary layer's band without noise, and with noise at a shorter T_s (blocks :data:`FLOORS`)."""
    t = Table(["block", "sensor", "T_s [ms]", "ε [rad/s]", "runs", "worst sup |s| / ε", "worst sup |e| / (ε / λ)",
               "worst joint (e)"])  # fmt: skip
    rows: list[dict] = []
    sacc = [f"sacc{ij}" for ij in JOINTS]
    eacc = [f"eacc{ij}" for ij in JOINTS]
    for name in FLOORS:
        block = _blocks(runs, name)
        block = block[block["status"] == "ok"]
        for eps, g in block.groupby(CFG + "controller.eps"):
            eps = float(eps)
            lams = np.tile(_lams(g, []), 2)
            s_ratio = g[sacc].astype(float).to_numpy() / eps
            e_ratio = g[eacc].astype(float).to_numpy() / layer_error_bound(eps, lams)
            worst = JOINTS[int(np.argmax(e_ratio.max(axis=0)))]
            sensor = ", ".join(sorted({str(x) for x in g.get("sensor", pd.Series(["?"])).dropna()}))
            dt = float(g[CFG + "sim.dt"].astype(float).iloc[0])
            t.rows.append([name, sensor, sig(dt * 1e3), sig(eps), str(len(g)), f"{s_ratio.max():.3g}",
                           f"{e_ratio.max():.3g}", f"θ{worst}"])  # fmt: skip
            rows.append({"check": "boundary layer floor", "block": name, "eps": eps, "runs": len(g),
                         "s_worst": float(s_ratio.max()), "e_worst": float(e_ratio.max())})  # fmt: skip
    return t, rows


def _sigma_note(ok: pd.DataFrame, rows: list[dict]) -> str:
    """Where |e| <= eps / lam fails: the bound against the encoder's noise."""
    bad = [r for r in rows if r["e_worst"] > 1]
    col = CFG + "sensor.sigma"
    if not bad or col not in ok.columns:
        return "."
    sigma = float(ok[col].astype(float).max())
    if sigma <= 0:
        return "."
    eps = max(r["eps"] for r in bad)
    bound = eps / float(np.max(_lams(ok, [])))
    return (
        f": there ε / λ = {sig(bound)} rad is {bound / sigma:.2g} times the encoder noise's σ = {sig(sigma)} rad, "
        "which the loop passes to the true error."
    )


def _lams(g: pd.DataFrame, cols: list[str]) -> np.ndarray:
    """The surface slopes of a group's runs, per joint [1/s] (the preset's 30 1/s when not recorded)."""
    if cols and all(c in g.columns for c in cols):
        return g[cols].astype(float).iloc[0].to_numpy()
    if CFG + "controller.lam" in g.columns:
        v = g[CFG + "controller.lam"].iloc[0]
        return np.asarray(v if not isinstance(v, str) else [float(x) for x in v.strip("[]() ").split(",")], float)
    return np.full(3, 30.0)


def _layer_figure(rows: list[dict], path: Path):
    from dualarm.report.figures import COLUMN, _done, _figure, _grid, _letter

    fig = _figure(COLUMN, 2.6)
    ax = _grid(fig, 1, 1, top=0.3, left=0.85, right=0.45)[0, 0]
    x = np.array([r["chattering"] for r in rows])
    y = np.array([r["ise"] for r in rows])
    ax.errorbar(x, y, xerr=[r["chattering_half"] for r in rows], yerr=[r["ise_half"] for r in rows], marker="o",
                ms=3, lw=0.9, capsize=2)  # fmt: skip
    for r in rows:
        ax.annotate(f"ε={sig(r['eps'])}", (r["chattering"], r["ise"]), fontsize=6, xytext=(3, 3),
                    textcoords="offset points")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chattering [N·m/s]")
    ax.set_ylabel("total ISE [rad²·s]")
    ax.grid(True, which="both", alpha=0.25)
    _letter(ax, 0)
    return _done(
        fig, path, "The boundary layer's trade-off: ISE against chattering as ε varies",
        "smc_sat, one point per ε: the means over the seeds with their 95 % t-intervals (the bars).",
    )  # fmt: skip


def reaching_time(t: np.ndarray, s: np.ndarray, layer: float = 0.0) -> float:
    """The first time ``s`` reaches the surface (changes sign, or is zero) or the layer ``|s| <= layer``,
    interpolated linearly between the samples.

    Parameters
    ----------
    t, s : ndarray, shape (n,)
        Times [s] and the sliding variable [rad/s], from ``t[0]``.
    layer : float
        The boundary layer's half-width [rad/s] (0: the surface itself).

    Returns
    -------
    float
        [s] from ``t[0]``; NaN if it never does.
    """
    s = np.asarray(s, dtype=float)
    if layer > 0.0:
        hit = np.flatnonzero(np.abs(s) <= layer)
    else:
        hit = np.flatnonzero(np.sign(s) != np.sign(s[0])) if s[0] != 0.0 else np.array([0])
    if not hit.size:
        return math.nan
    k = int(hit[0])
    if k == 0:
        return 0.0
    # between the samples, linearly: where |s| meets the layer (0: the surface)
    a, b = abs(s[k - 1]) - layer, abs(s[k]) - layer if layer > 0.0 else -abs(s[k])
    return float(t[k - 1] - t[0] + (t[k] - t[k - 1]) * a / (a - b))


def reaching_bound(s0: float, m11: float, k: float, d: float, layer: float = 0.0) -> float:
    """``(|s(0)| - layer) / eta`` with ``eta = (K - D) / M11``: joint 1's reaching time bound [s].

    ``m11`` is the largest M11 [kg m^2] on the way (the slowest rate); ``s0`` [rad/s], ``k`` and ``d`` [N m].

    Joint 1 is decoupled in M, so ``ds1/dt = (-K sign(s1) + Delta) / M11`` with ``|Delta| <= D``
    (Slotine and Li, 1991, §7.1). Infinite when ``K <= D``.
    """
    return (abs(s0) - layer) * m11 / (k - d) if k > d else math.inf


def layer_error_bound(eps: float, lam: float | np.ndarray) -> float | np.ndarray:
    """``eps / lam``: the error's asymptotic bound once ``|s| <= eps`` [rad] (Slotine and Li, 1991, §7.2).

    With ``s = lam e + de/dt``, ``e`` is ``s`` through the filter ``1 / (p + lam)``, whose gain on a
    bounded input is ``1 / lam``: ``|e(t)| <= |e(t_r)| exp(-lam (t - t_r)) + eps / lam``.
    """
    return eps / np.asarray(lam, dtype=float) if np.ndim(lam) else eps / float(lam)


def _sta_forms(k1: float, k2: float) -> tuple[np.ndarray, np.ndarray]:
    """Moreno and Osorio's quadratic forms P and Q of the super-twisting algorithm, in
    zeta = (|x1|^(1/2) sign x1, x2): V = zeta' P zeta, dV/dt = -zeta' Q zeta / |x1|^(1/2)."""
    p = 0.5 * np.array([[4.0 * k2 + k1 * k1, -k1], [-k1, 2.0]])
    q = 0.5 * k1 * np.array([[2.0 * k2 + k1 * k1, -k1], [-k1, 1.0]])
    return p, q


def sta_decay_rate(k1: float, k2: float) -> tuple[float, float]:
    """The rate gamma of ``dV/dt <= -gamma V^(1/2)`` for Moreno and Osorio's V, unperturbed.

    Returns the exact one, the minimum over the directions of zeta of ``zeta' Q zeta / (|zeta_1|
    (zeta' P zeta)^(1/2))`` (the inequality is homogeneous of degree 0 in zeta), and the published
    estimate ``lambda_min(P)^(1/2) lambda_min(Q) / lambda_max(P)`` (Moreno and Osorio, "Strict Lyapunov
    functions for the super-twisting algorithm", IEEE TAC 57(4), 2012), which is below it.
    """
    from scipy.optimize import minimize_scalar

    p, q = _sta_forms(k1, k2)

    def rate(theta: float) -> float:
        z = np.array([math.cos(theta), math.sin(theta)])
        return float(z @ q @ z) / (abs(z[0]) * math.sqrt(float(z @ p @ z)))

    grid = np.linspace(-math.pi / 2 + 1e-6, math.pi / 2 - 1e-6, 2001)
    k = int(np.argmin([rate(t) for t in grid]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    exact = float(minimize_scalar(rate, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10}).fun)
    lp, lq = np.linalg.eigvalsh(p), np.linalg.eigvalsh(q)
    return exact, float(math.sqrt(lp[0]) * lq[0] / lp[-1])


def sta_reaching_bound(k1: float, k2: float, x1: float, x2: float = 0.0, published: bool = False) -> float:
    """Finite-time convergence bound of the unperturbed super-twisting algorithm [s].

    ``dx1/dt = -k1 |x1|^(1/2) sign x1 + x2``, ``dx2/dt = -k2 sign x1`` reaches the origin within
    ``2 V(x0)^(1/2) / gamma`` (:func:`sta_decay_rate`; ``published``: with the paper's gamma). On the
    arm with the exact model, x1 = s and x2 = -w (the law's integral state, 0 at the start).

    Parameters
    ----------
    k1 : float
        [(rad/s)^(1/2) / s]
    k2 : float
        [rad/s^3]
    x1, x2 : float
        The initial state [rad/s], [rad/s^2].
    """
    p, _ = _sta_forms(k1, k2)
    z = np.array([math.copysign(math.sqrt(abs(x1)), x1), x2])
    exact, paper = sta_decay_rate(k1, k2)
    return 2.0 * math.sqrt(float(z @ p @ z)) / (paper if published else exact)


def settling_time(t: np.ndarray, s: np.ndarray, band: float) -> float:
    """The time from ``t[0]`` after which ``|s| <= band`` for good [s] (NaN if it never settles;
    interpolated linearly at the last exit)."""
    s = np.abs(np.asarray(s, dtype=float))
    out = np.flatnonzero(s > band)
    if not out.size:
        return 0.0
    k = int(out[-1])
    if k == len(s) - 1:
        return math.nan
    a, b = s[k] - band, s[k + 1] - band
    return float(t[k] - t[0] + (t[k + 1] - t[k]) * a / (a - b))


#: Super-twisting has converged when |s| stays below this share of |s(0)| (above the sampled
#: loop's O(T_s^2) band: 1e-4 rad/s at 1 ms against 6e-4 here).
STA_SETTLED = 1e-3


def _reach(res: Results, fig_dir: Path) -> tuple[list[Block], list[dict]]:
    """Reaching from an initial offset (block ``reach``, with time series): joint 1 of each arm."""
    import json

    block = _blocks(res.runs, REACH)
    block = block[block["status"] == "ok"]
    if block.empty:
        return [], []
    from dualarm.model.arm import mass_matrix
    from dualarm.params import ArmConfig

    t_rows = []
    sta_paper = None
    table = Table(["Controller", "model", "joint", "s(0) [rad/s]", "measured [ms]", "bound [ms]", "ratio", "verdict"])
    traces = {}
    for _, r in block.sort_values(["controller", "run_dir"]).iterrows():
        if not res.has_timeseries(str(r["run_dir"])):
            continue
        cfg = json.loads(r["config_json"])
        c = cfg["controller"]
        df = res.timeseries(str(r["run_dir"]))
        t = df["t"].to_numpy()
        exact = float(cfg["uncertainty"]["link_mass_scale"]) == 1.0 and not any(cfg["uncertainty"]["friction"])
        # the hold: during reaching the model torque M^ lam de/dt ramps at lam K, and is held for T_s
        hold = float(c["lam"][0]) * float(c["k"][0]) * float(cfg["sim"]["dt"]) / 2.0 if "k" in c else 0.0
        d = (0.0 if exact else MODEL_ERROR_TORQUE) + hold
        arm = ArmConfig(**{k: v for k, v in cfg["arm"].items() if k in ArmConfig.__dataclass_fields__})
        for a in (1, 2):
            s = df[f"s{a}1"].to_numpy()
            layer = float(c.get("eps", 0.0)) if c.get("switching") == "sat" else 0.0
            sta = c["kind"] == "sta"
            # super-twisting's bound is on its convergence to s = ds/dt = 0, so its time is when s settles
            got = settling_time(t, s, STA_SETTLED * abs(s[0])) if sta else reaching_time(t, s, layer)
            # the largest M11 on the way (the slowest rate K / M11), up to the sample past the reaching
            upto = int(np.searchsorted(t, t[0] + got, side="right")) + 1 if math.isfinite(got) else len(t)
            q = df[[f"q{a}{j}" for j in (1, 2, 3)]].to_numpy()[:upto]
            m11 = max(float(mass_matrix(qk, arm)[0, 0]) for qk in q)
            bound = reaching_bound(s[0], m11, float(c["k"][0]), d, layer) if c["kind"] == "smc" else math.nan
            if sta and exact:  # unperturbed but for the hold's O(T_s): x1 = s, x2 = -w = 0 at the start
                bound = sta_reaching_bound(float(c["k1"][0]), float(c["k2"][0]), float(s[0]))
                sta_paper = sta_reaching_bound(float(c["k1"][0]), float(c["k2"][0]), float(s[0]), published=True)
            ratio = got / bound if math.isfinite(bound) and bound > 0 else math.nan
            said = "—" if not math.isfinite(ratio) else ("holds" if ratio <= 1.0 else "departs")
            model = ("exact" if exact else "model error") + (f" (D = {d:.3g} N·m)" if c["kind"] == "smc" else "")
            t_rows.append({"check": "reaching", "controller": str(r["controller"]), "model": model,
                           "joint": f"{a}1", "s0": float(s[0]), "measured": got, "bound": bound, "ratio": ratio,
                           "verdict": said})  # fmt: skip
            table.rows.append([str(r["controller"]), model, f"θ{a}1", f"{s[0]:.3g}", f"{1e3 * got:.3g}",
                               f"{1e3 * bound:.3g}" if math.isfinite(bound) else "—",
                               f"{ratio:.3f}" if math.isfinite(ratio) else "—", said])  # fmt: skip
            if a == 1 and exact:
                traces[str(r["controller"])] = (t, s, got)
    if not t_rows:
        return [], []
    blocks: list[Block] = [
        Heading(3, "Reaching"),
        Para(
            "From the initial offset, the time until the law's s of joint 1 (decoupled in M) first reaches the "
            "surface (its sign changes) or, for the boundary layer, the layer, against Slotine and Li's bound "
            "(|s(0)| − ε) / η with η = (K − D) / M11, M11 its largest on the way (D: the bound of the torque the "
            "model misses: the zero-order hold's λ K T_s / 2, as the model torque M̂ λ ė ramps at λ K during "
            f"reaching and is held a period, plus the documented {MODEL_ERROR_TORQUE:g} N·m under the model error). "
            "Super-twisting's time is its convergence, when |s| stays below "
            f"{STA_SETTLED:g} |s(0)|, against the finite-time bound 2 V(x₀)^½ / γ of Moreno and Osorio's Lyapunov "
            "function V = ζᵀPζ, ζ = (|s|^½ sign s, −w), with the exact model (x₂ = −w = 0 at the start; the hold's "
            "O(T_s) perturbation neglected) and γ the exact minimum over ζ's directions of −V̇ / V^½. Under the model "
            "error the perturbation's rate bound the gains were set against (L = 100 rad/s³, "
            "dualarm.controllers.sta) leaves this V's perturbed decay form indefinite: no bound, the time measured."
            + (
                f" Their published γ = λ_min(P)^½ λ_min(Q) / λ_max(P) gives {sig(sta_paper)} s for the same start, "
                "conservative by orders of magnitude."
                if sta_paper is not None
                else ""
            )
        ),
        TableBlock(table),
    ]
    if traces:
        fig = _reach_figure(traces, fig_dir / "theory_reach.png")
        blocks.append(FigureBlock(fig.path, fig.title, fig.caption))
    return blocks, t_rows


def _reach_figure(traces: dict, path: Path):
    from dualarm.report.figures import COLUMN, _done, _figure, _grid, _letter
    from dualarm.report.labels import controller_label

    fig = _figure(COLUMN, 2.6)
    ax = _grid(fig, 1, 1, top=0.3, left=0.75)[0, 0]
    for ctrl, (t, s, got) in sorted(traces.items(), key=lambda kv: _order(kv[0])):
        keep = t <= max(0.1, 3 * got if math.isfinite(got) else 0.1)
        (h,) = ax.plot(1e3 * t[keep], s[keep], lw=0.9, label=controller_label(ctrl))
        if math.isfinite(got):
            ax.axvline(1e3 * got, color=h.get_color(), ls=":", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("s₁₁ [rad/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
    _letter(ax, 0)
    return _done(
        fig, path, "Reaching the surface from the initial offset (arm 1, joint 1, exact model)",
        "The law's sliding variable; the dotted lines mark the measured reaching times (super-twisting: "
        "its convergence).",
    )  # fmt: skip


def section(res: Results, fig_dir: Path) -> tuple[list[Block], pd.DataFrame]:
    """The section's blocks and its table (``theory.csv``); nothing for a folder without such blocks."""
    runs = res.runs
    present = [(c, _blocks(runs, c.prefix)) for c in CHECKS]
    present = [(c, b) for c, b in present if not b.empty]
    from dualarm.report import invariance

    others = (LAYER, REACH, RELAY, *FLOORS, invariance.MATCHED, invariance.UNMATCHED)
    if not present and all(_blocks(runs, b).empty for b in others):
        return [], pd.DataFrame()
    blocks: list[Block] = [
        Heading(2, "Sliding-mode theory, checked"),
        Para(
            "The steady sliding accuracy sup |s| (the largest |s| of each joint over a run's second half, after "
            "reaching; metric sacc) against the control period T_s, with the exact model and with the model "
            "error, and against the actuator's lag (MODEL §13). Each slope is fitted to log sup |s| against log x "
            "with one intercept per joint (the joints' levels differ with their inertia) and one slope; its "
            "interval is the 95 % t-interval of the fit, and the per-joint slopes' range is beside it. The verdict "
            "holds when the interval contains the expected order; 'holds to 0.1' when the slope is within 0.1 of "
            "it (the noise-free runs make the interval narrower than an asymptotic law's higher-order terms; over "
            "the sweep's factor of 16 the law's constant then moves by less than 1.3×); otherwise it departs, and "
            "the last column says where."
        ),
    ]
    fits: list[dict] = []
    figs = []
    for check, rows_of in present:
        pts = _points(rows_of, CFG + check.x)
        rows = _fit_rows(pts, check)
        fits += rows
        what = "T_s (the integration step fixed at 0.125 ms, the gains unchanged)" if check.x == "sim.dt" else (
            "the first-order motor lag μ (T_s = 0.1 ms, one substep)")  # fmt: skip
        figs.append(_loglog_figure(
            pts, rows, check.xlabel, fig_dir / f"theory_{check.prefix.rstrip('_')}.png",
            f"Sliding accuracy against {check.label}",
            f"sup |s| over each run's second half, per joint (θij: arm i, joint j), against {what}; the solid line "
            "is the fitted slope, the dashed one the expected order.",
        ))  # fmt: skip
    t = Table(["Check", "Controller", "x", "order (source)", "slope [95 % CI]", "per joint", "n", "verdict", "where"])
    for f in fits:
        order = f"{f['order']:g} ({f['source']})" if math.isfinite(f["order"]) else "—"
        per = f"{f['joint_min']:.2f} to {f['joint_max']:.2f}"
        t.rows.append([f["check"], f["controller"], f["range"], order, f["text"], per, str(f["n"]), f["verdict"],
                       f["why"]])  # fmt: skip
    blocks.append(TableBlock(t))
    blocks += [FigureBlock(f.path, f.title, f.caption) for f in figs]
    int_table, int_rows = _integrator(runs)
    if int_table.rows:
        blocks += [
            Heading(3, "The integration step does not matter"),
            Para(
                "The same T_s with other RK4 substeps: the largest relative change of any joint's sup |s| against "
                f"the finest step. It holds below {STEP_TOLERANCE:.0%}, a twentieth of what halving T_s does to a "
                "first-order law."
            ),
            TableBlock(int_table),
        ]
    ts = _blocks(runs, TS)
    if not ts.empty:
        imp_table, notes = _implicit_table(ts)
        if imp_table.rows:
            fig = _implicit_figure(ts, fig_dir / "theory_implicit.png")
            blocks += [Heading(3, "The implicit sign SMC"), TableBlock(imp_table), Bullets(notes),
                       FigureBlock(fig.path, fig.title, fig.caption)]  # fmt: skip
    layer_blocks, layer_rows = _layer(runs, fig_dir)
    reach_blocks, reach_rows = _reach(res, fig_dir)
    dist_blocks, dist_rows = invariance.section(res, fig_dir)
    relay_blocks, relay_rows = _relay(res)
    blocks += relay_blocks + layer_blocks + reach_blocks + dist_blocks
    int_rows += relay_rows + layer_rows + reach_rows + dist_rows
    used = pd.concat([b for _, b in present] + [_blocks(runs, b) for b in others])
    lost = used[used["status"] != "ok"]
    if len(lost):
        blocks.append(Para(f"{len(lost)} run(s) of these blocks did not end ok and are left out of the fits."))
    return blocks, pd.DataFrame(fits + int_rows)


__all__ = [
    "CHECKS",
    "Check",
    "Slope",
    "layer_error_bound",
    "cycle_of",
    "loglog_slope",
    "reaching_bound",
    "reaching_time",
    "relay_lag_cycle",
    "section",
    "settling_time",
    "sta_decay_rate",
    "sta_reaching_bound",
    "verdict",
]
