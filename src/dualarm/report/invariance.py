"""Matched and unmatched disturbances in the sliding-mode theory section (MODEL §13).

A disturbance in the input channel (``disturbance=joint_torque``: a torque added to every joint's)
is *matched*: on the surface the sliding motion does not see it (Draženović, "The invariance
conditions in variable structure systems", Automatica 5(3), 1969), so with |d| < K the error
stays inside the law's band whatever d is. A force on the object (``disturbance=force_pulse``
held on) is *unmatched*: the object rides on the grasp's tangential springs, which no joint
torque reaches, so its height moves by F / (2 k_t) whatever the joints do.

From the time series of the blocks ``matched`` and ``unmatched`` (a constant disturbance from
early in the run; its second half, when the step's transient is over): the mean of every joint's
error and of the object's height error, against the run without the disturbance. The sensitivity
(the change per unit disturbance) is fitted by least squares with its t-interval and compared
with what each law predicts in closed form:

- ``smc_sat``: inside the layer ``M ds/dt = -(K / eps) s + d``, so ``s = eps d / K`` and the
  error moves by ``-eps d / (K lam)``;
- ``smc_implicit``: the sampled loop settles at ``s = T_s g d`` (the period's disturbance, g the
  joint's entry of the model's inverse inertia), so ``-T_s g d / lam``;
- ``sta``: its integral state takes up a constant d, so 0 (to the sampling's O(T_s^2));
- ``smc`` (sign): no point prediction, only the band ``T_s g (K + |d|)``;
- ``pd``: no sliding mode, ``-d / kp`` (a linear law's error is proportional to it);
- the object's height under a force F_z, for every law that holds its end-effectors: ``F_z / (2 k_t)``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from dualarm.report.load import Results
from dualarm.report.render import Block, Bullets, FigureBlock, Heading, Para, TableBlock
from dualarm.report.tables import Table, sig
from dualarm.schema import JOINTS

MATCHED = "matched"
UNMATCHED = "unmatched"
LEVEL = 0.95
#: A closed-form sensitivity "holds" when the fit is within this of it (or its interval contains it): the
#: predictions are exact for the loop inside the band, and the path's own motion moves the late means by
#: less than a per cent of the smallest shift fitted (tests/test_invariance.py).
AGREE = 0.05


def linear_fit(x: np.ndarray, y: np.ndarray, level: float = LEVEL) -> tuple[float, float, float]:
    """The slope of ``y = a + b x`` by least squares and its two-sided t-interval.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
    level : float

    Returns
    -------
    slope, low, high : float
        NaN with fewer than three points; a zero-width interval for points on a line.
    """
    from scipy import stats

    x, y = np.asarray(x, float), np.asarray(y, float)
    n = len(x)
    if n < 3 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan
    A = np.column_stack([x, np.ones(n)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ coef
    se = math.sqrt(float(resid @ resid) / (n - 2) / float(np.sum((x - x.mean()) ** 2)))
    half = float(stats.t.ppf(0.5 + level / 2.0, n - 2)) * se
    return float(coef[0]), float(coef[0]) - half, float(coef[0]) + half


def late_means(df: pd.DataFrame) -> dict[str, np.ndarray | float]:
    """Over a run's second half: the mean error of every joint [rad] (6,), the mean height error of
    the object [m], the largest |s| of every joint [rad/s] (6,) and the joints' angles (for the gains)."""
    t = df["t"].to_numpy()
    late = t >= 0.5 * t[-1]
    d = df[late]
    return {
        "e": np.array([d[f"e{ij}"].mean() for ij in JOINTS]),
        "z": float((d["obj_z"] - d["obj_z_ref"]).mean()),
        "s": np.array([d[f"s{ij}"].abs().max() for ij in JOINTS]),
        "q": d[[f"q{ij}" for ij in JOINTS]].to_numpy()[::10],
    }


def input_gains(q: np.ndarray, arm) -> np.ndarray:
    """g_j = (M^-1)_jj of both arms, the mean over the angles ``q`` (n, 6) [1 / (kg m^2)], shape (6,)."""
    from dualarm.model.arm import mass_matrix

    g = [np.mean([np.diag(np.linalg.inv(mass_matrix(row[3 * a : 3 * a + 3], arm))) for row in q], axis=0)
         for a in (0, 1)]  # fmt: skip
    return np.concatenate(g)


def _arm(cfg: dict):
    from dualarm.params import ArmConfig

    return ArmConfig(**{k: v for k, v in cfg["arm"].items() if k in ArmConfig.__dataclass_fields__})


def _law(cfg: dict) -> str:
    c = cfg["controller"]
    return c["switching"] if c["kind"] == "smc" else c["kind"]


def predicted(cfg: dict, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The law's sensitivity of the joints' mean error to a torque on them [rad / (N m)], and its band
    on the error ``band / lam`` [rad] for |d| < K, per joint (6,); NaN where the law gives none."""
    c = cfg["controller"]
    law = _law(cfg)
    nan = np.full(6, math.nan)
    lam = np.tile(np.asarray(c.get("lam", [math.nan] * 3), float), 2)
    ts = float(cfg["sim"]["dt"])
    if law == "pd":
        return -1.0 / np.tile(np.asarray(c["kp"], float), 2), nan
    if law == "sta":
        return np.zeros(6), nan
    k = np.tile(np.asarray(c["k"], float), 2)
    if law == "sat":
        return -float(c["eps"]) / (k * lam), np.full(6, float(c["eps"])) / lam
    if law == "implicit":
        return -ts * g / lam, ts * g * k / lam
    if law == "sign":
        return nan, 2.0 * ts * g * k / lam  # the sampled relay's band T_s g (K + |d|), |d| < K
    return nan, nan


def verdict_matched(used: float, p: float, as_predicted: bool) -> str:
    """A matched row's verdict from the share of the band the error used (NaN: the law has none), the
    predicted sensitivity (NaN: none) and whether the fit agrees with it."""
    if math.isfinite(used) and used > 1.0:
        return "departs: leaves the band"
    if math.isfinite(p) and not as_predicted:
        return "departs from the prediction"
    if math.isfinite(used):
        return "holds: within the band" + (", as predicted" if math.isfinite(p) else "")
    if math.isfinite(p) and p == 0.0:
        return "holds: no shift (0 in the interval)"
    return "proportional (no band), as predicted" if math.isfinite(p) else "—"


def _runs(res: Results, prefix: str) -> list[dict]:
    block = res.runs
    if "scenario" not in block.columns:
        return []
    block = block[(block["scenario"].fillna("").astype(str) == prefix) & (block["status"] == "ok")]
    out = []
    for _, r in block.iterrows():
        if not res.has_timeseries(str(r["run_dir"])):
            continue
        cfg = json.loads(r["config_json"])
        dist = cfg["disturbance"]
        if prefix == MATCHED:
            mag = (
                np.asarray(dist.get("joint_torque", [0.0] * 6), float)
                if dist["kind"] == "joint_torque"
                else np.zeros(6)
            )
        else:
            mag = (
                np.asarray(dist.get("pulse_force", [0.0] * 3), float) if dist["kind"] == "force_pulse" else np.zeros(3)
            )
        out.append({"controller": str(r["controller"]), "cfg": cfg, "mag": mag,
                    **late_means(res.timeseries(str(r["run_dir"])))})  # fmt: skip
    return out


def _order(ctrl: str) -> int:
    known = ("smc", "smc_implicit", "smc_sat", "sta", "pd")
    return known.index(ctrl) if ctrl in known else len(known)


def _matched(runs: list[dict]) -> tuple[Table, list[dict], list[str], dict]:
    t = Table(["Controller", "d [N·m]", "joint", "sensitivity [rad/(N·m)] (95 % CI)", "predicted", "agreement",
               "largest |Δē| / (band / λ)", "verdict"])  # fmt: skip
    rows, notes, traces = [], [], {}
    for ctrl in sorted({r["controller"] for r in runs}, key=_order):
        mine = [r for r in runs if r["controller"] == ctrl]
        base = [r for r in mine if not np.any(r["mag"])]
        if not base:
            continue
        base = base[0]
        cfg = base["cfg"]
        # |d| < K, the switching gain (for laws without one the SMC's 1 N m: every law over the same torques)
        kmax = float(np.min(cfg["controller"]["k"])) if "k" in cfg["controller"] else 1.0
        inside = sorted((r for r in mine if np.any(r["mag"]) and np.max(np.abs(r["mag"])) < kmax),
                        key=lambda r: float(np.max(np.abs(r["mag"]))))  # fmt: skip
        beyond = [r for r in mine if np.max(np.abs(r["mag"])) >= kmax]
        if len(inside) < 2:
            continue
        g = input_gains(base["q"], _arm(cfg))
        sens, band = predicted(cfg, g)
        pts = [base, *inside]
        fits = []
        for j in range(6):
            x = [float(r["mag"][j]) for r in pts]
            y = [float(r["e"][j] - base["e"][j]) for r in pts]
            fits.append(linear_fit(np.array(x), np.array(y)))
        # the joint that moves most, with its fit
        j = int(np.argmax([abs(f[0]) if math.isfinite(f[0]) else -1.0 for f in fits]))
        b, lo, hi = fits[j]
        used = math.nan
        if np.all(np.isfinite(band)):
            used = max(float(np.max(np.abs(r["e"] - base["e"]) / band)) for r in inside)
        p = float(sens[j])
        agree = abs(b / p - 1.0) if math.isfinite(p) and p != 0.0 else math.nan
        as_predicted = math.isfinite(p) and (lo <= p <= hi or (math.isfinite(agree) and agree <= AGREE))
        said = verdict_matched(used, p, as_predicted)
        ds = sorted({sig(float(np.max(np.abs(r["mag"])))) for r in inside})
        t.rows.append([ctrl, ", ".join(ds), f"θ{JOINTS[j]}", f"{b:.3g} [{lo:.3g}, {hi:.3g}]",
                       f"{p:.3g}" if math.isfinite(p) else "—",
                       f"{sig(100 * agree, 2)} %" if math.isfinite(agree) else "—",
                       f"{used:.3g}" if math.isfinite(used) else "—", said])  # fmt: skip
        rows.append({"check": "matched disturbance", "controller": ctrl, "joint": JOINTS[j], "slope": b, "low": lo,
                     "high": hi, "predicted": p, "agreement": agree, "band_used": used, "verdict": said})  # fmt: skip
        every = sorted((r for r in mine if np.any(r["mag"])), key=lambda r: float(np.max(np.abs(r["mag"]))))
        traces[ctrl] = ([float(np.max(np.abs(r["mag"]))) for r in every],
                        [float(np.max(np.abs(r["e"] - base["e"]))) for r in every])  # fmt: skip
        for r in beyond if np.all(np.isfinite(band)) else []:
            worst = float(np.max(np.abs(r["e"] - base["e"])))
            where = f"{worst / float(np.max(band)):.3g} times the band"
            d = sig(float(np.max(np.abs(r["mag"]))))
            notes.append(f"{ctrl} at d = {d} N·m (≥ K): the mean error moves by up to {sig(worst)} rad ({where}).")
    return t, rows, notes, traces


def _unmatched(runs: list[dict]) -> tuple[Table, list[dict], dict]:
    t = Table(["Controller", "F_z [N]", "object height per F_z [m/N] (95 % CI)", "predicted 1 / (2 k_t)",
               "agreement", "joints' largest |Δē| per N [rad/N]", "verdict"])  # fmt: skip
    rows, traces = [], {}
    for ctrl in sorted({r["controller"] for r in runs}, key=_order):
        mine = [r for r in runs if r["controller"] == ctrl]
        base = [r for r in mine if not np.any(r["mag"])]
        pts = sorted(mine, key=lambda r: abs(float(r["mag"][2])))
        if not base or len(pts) < 3:
            continue
        base = base[0]
        x = np.array([float(r["mag"][2]) for r in pts])
        y = np.array([r["z"] - base["z"] for r in pts])
        b, lo, hi = linear_fit(x, y)
        p = 1.0 / (2.0 * float(base["cfg"]["object"]["k_t"]))
        agree = abs(b / p - 1.0)
        joints = max(float(np.max(np.abs(r["e"] - base["e"]))) / abs(float(r["mag"][2])) for r in pts if r["mag"][2])
        holds = agree <= AGREE or lo <= p <= hi
        said = "proportional, the grasp's compliance" if holds else "proportional, more than the grasp's compliance"
        t.rows.append([ctrl, ", ".join(sig(v) for v in x if v), f"{b:.3g} [{lo:.3g}, {hi:.3g}]", f"{p:.3g}",
                       f"{sig(100 * agree, 2)} %", f"{joints:.3g}", said])  # fmt: skip
        rows.append({"check": "unmatched disturbance", "controller": ctrl, "slope": b, "low": lo, "high": hi,
                     "predicted": p, "agreement": agree, "joints_per_N": joints, "verdict": said})  # fmt: skip
        traces[ctrl] = (x, y)
    return t, rows, traces


def _figure(matched: dict, unmatched: dict, k_t: float, path: Path):
    from dualarm.report.figures import PAGE, _done, _figure, _grid, _legend_above, _letter
    from dualarm.report.labels import controller_label

    fig = _figure(PAGE, 2.4)
    axes = _grid(fig, 1, 2, top=0.5, left=0.75, wspace=0.8).ravel()
    handles, labels, colours = [], [], {}
    for ctrl in sorted(set(matched) | set(unmatched), key=_order):
        colour = f"C{_order(ctrl)}"
        colours[ctrl] = colour
        h = None
        if ctrl in matched:
            x, y = matched[ctrl]
            (h,) = axes[0].semilogy(x, np.asarray(y), marker="o", ms=3, lw=0.9, color=colour)
        if ctrl in unmatched:
            x, y = unmatched[ctrl]
            (h2,) = axes[1].plot(x, 1e3 * np.asarray(y), marker="o", ms=3, lw=0.9, color=colour)
            h = h or h2
        handles.append(h)
        labels.append(controller_label(ctrl))
    if unmatched:
        xs = np.array(sorted({v for x, _ in unmatched.values() for v in x}))
        (hp,) = axes[1].plot(xs, 1e3 * xs / (2 * k_t), "k--", lw=0.8)
        handles.append(hp)
        labels.append("F_z / (2 k_t)")
    axes[0].axvline(1.0, color="k", ls=":", lw=0.8)
    axes[0].annotate("K", (1.0, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -9), textcoords="offset points",
                     fontsize=6)  # fmt: skip
    axes[0].set_xlabel("joint torque d on every joint [N·m]")
    axes[0].set_ylabel("largest |Δē| of the joints [rad]")
    axes[1].set_xlabel("force on the object F_z [N]")
    axes[1].set_ylabel("Δ mean object height error [mm]")
    for k, ax in enumerate(axes):
        ax.grid(True, alpha=0.3)
        _letter(ax, k, ("matched (input channel)", "unmatched (on the object)")[k])
    _legend_above(fig, handles, labels)
    return _done(
        fig, path, "Matched and unmatched disturbances",
        "The change of the mean over each run's second half against the run without the disturbance: (a) the "
        "largest of the six joints' errors under a torque d on every joint, on both sides of the switching gain K "
        "(dotted); (b) the object's height error under a downward force on it, with the grasp's compliance (dashed).",
    )  # fmt: skip


def section(res: Results, fig_dir: Path) -> tuple[list[Block], list[dict]]:
    """The subsection's blocks and its rows of ``theory.csv`` (none without the blocks)."""
    matched, unmatched = _runs(res, MATCHED), _runs(res, UNMATCHED)
    if not matched and not unmatched:
        return [], []
    blocks: list[Block] = [
        Heading(3, "Matched and unmatched disturbances"),
        Para(
            "A torque on the joints enters through the input channel (matched): on the surface the sliding motion "
            "does not see it (Draženović 1969), so with |d| < K the error stays inside the law's band. A force on the "
            "object does not (unmatched): the object rides on the grasp's tangential springs, which no joint torque "
            "reaches, and its height moves by F_z / (2 k_t). Each disturbance is constant from early in the run; "
            "Δē is the change of a joint's mean error over the run's second half against the run without it, and "
            "the sensitivity its least-squares slope against the disturbance (95 % t-interval). The prediction "
            "is the law's in closed form (MODEL §13): ε/(K λ) for the boundary layer, T_s g/λ for the implicit law, "
            "0 for super-twisting, 1/kp for PD (no sliding mode: a linear law's error is proportional); the band is "
            "the error the law's sliding band allows, band/λ (2 T_s g K for the sampled sign law, T_s g K for the "
            "implicit one, ε for the layer, the undisturbed run's sup |s| for super-twisting)."
        ),
    ]
    rows: list[dict] = []
    traces_m: dict = {}
    traces_u: dict = {}
    if matched:
        t, r, notes, traces_m = _matched(matched)
        rows += r
        blocks.append(TableBlock(t))
        if notes:
            blocks.append(Bullets(notes))
    k_t = math.nan
    if unmatched:
        t, r, traces_u = _unmatched(unmatched)
        rows += r
        blocks.append(TableBlock(t))
        k_t = float(unmatched[0]["cfg"]["object"]["k_t"])
    if traces_m or traces_u:
        fig = _figure(traces_m, traces_u, k_t, fig_dir / "theory_disturbance.png")
        blocks.append(FigureBlock(fig.path, fig.title, fig.caption))
    return blocks, rows


__all__ = ["AGREE", "input_gains", "late_means", "linear_fit", "predicted", "section"]
