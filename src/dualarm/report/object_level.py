"""The object-level comparison's table: per block and controller, the squeeze, the tracking, the
object's error, the ISE and the chattering (``experiments/object_level.yaml``).

``python -m dualarm.report.object_level results/object_level`` prints it as Markdown, one table per
block; :func:`section` is the report's section of it, for a study that ran an object-level
controller (docs/model.md §14), with :func:`squeeze_figure`, the load-adaptive squeeze under a
payload step, where such a run wrote its time series. Plain pandas; the command reads the study's
metrics table through :func:`dualarm.store.read_study`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dualarm.schema import JOINTS

#: Columns of the table: (name, metric, how it is reduced over the seeds whose runs held the object).
COLUMNS = [
    ("squeeze RMS error [N]", "squeeze_rms_N", "mean"),
    ("squeeze max error [N]", "squeeze_max_N", "max"),
    ("worst end-effector error [mm]", "ee_max_mm", "max"),
    ("object RMS error [mm]", "obj_rms_mm", "mean"),
    ("object max error [mm]", "obj_max_mm", "max"),
    ("total ISE [rad^2 s]", "ise", "mean"),
    ("chattering [N m/s]", "chattering", "mean"),
    ("least friction margin [N]", "friction_margin_min_N", "min"),
]


def summary(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (block, controller): runs, runs that lost the object, and :data:`COLUMNS` over the rest.

    Parameters
    ----------
    runs : pandas.DataFrame
        The study's metrics rows (``scenario``, ``controller``, ``status``, the metrics).

    Returns
    -------
    pandas.DataFrame
        Indexed by (scenario, controller), sorted (the runs' order is the engine's, not the study's).
    """
    runs = runs.assign(ise=runs[[f"ise{ij}" for ij in JOINTS]].sum(axis=1))
    rows = []
    for (scenario, controller), group in runs.groupby(["scenario", "controller"]):
        held = group[group["status"] == "ok"]
        row = {"scenario": scenario, "controller": controller, "runs": len(group), "lost": len(group) - len(held)}
        for name, metric, how in COLUMNS:
            row[name] = getattr(held[metric], how)() if len(held) else float("nan")
        rows.append(row)
    return pd.DataFrame(rows).set_index(["scenario", "controller"])


def markdown(table: pd.DataFrame) -> str:
    """One Markdown table per block, three significant digits."""
    out = []
    for scenario, block in table.groupby(level=0, sort=False):
        out.append(f"### {scenario}\n")
        block = block.droplevel(0)
        out.append("| controller | " + " | ".join(block.columns) + " |")
        out.append("|---" * (len(block.columns) + 1) + "|")
        for ctrl, row in block.iterrows():
            out.append(f"| {ctrl} | " + " | ".join(f"{v:.3g}" for v in row) + " |")
        out.append("")
    return "\n".join(out)


def squeeze_set_point(df: pd.DataFrame, mu: float, margin: float, fixed: float, top: float) -> np.ndarray:
    """The load-adaptive squeeze's set point at each row of a run, from the contact forces it recorded [N].

    The least internal force ``f_int >= fixed`` with ``F_n,i >= |f_t,i| / mu + margin`` at both
    contacts, bounded by ``top``: with ``F_n,i = f_int + (F_n,i - f_int)`` (the object's x force
    splits the two normal forces about their mean), ``f_int >= |f_t,i| / mu - (F_n,i - f_int) + margin``
    (:mod:`dualarm.controllers.object_impedance`). The law computes it from the wrist sensors,
    which measure these forces.

    Parameters
    ----------
    df : pandas.DataFrame
        The run's rows (``f{i}_n``, ``f{i}_ty``, ``f{i}_tz`` [N]), n of them.
    mu, margin, fixed, top : float
        The friction coefficient the law assumes [-], the margin [N], the task's squeeze [N] and the bound [N].

    Returns
    -------
    numpy.ndarray, shape (n,)
        The set point [N].
    """
    f_int = 0.5 * (df["f1_n"].to_numpy() + df["f2_n"].to_numpy())
    need = np.full(len(df), -np.inf)
    for i in (1, 2):
        t = np.hypot(df[f"f{i}_ty"].to_numpy(), df[f"f{i}_tz"].to_numpy())
        need = np.maximum(need, t / mu - (df[f"f{i}_n"].to_numpy() - f_int))
    return np.clip(need + margin, fixed, top)


def _step_runs(res: Any) -> tuple[str, str | None] | None:
    """The adaptive-squeeze run under the heaviest payload step that wrote a time series (its lowest seed), and a
    fixed-squeeze object-level run of the same path, step and seed to set beside it (None if there is none)."""
    runs = res.runs
    need = ("cfg.controller.squeeze", "cfg.disturbance.kind", "cfg.controller.kind")
    if not all(c in runs.columns for c in need):
        return None
    under = runs[
        (runs["cfg.disturbance.kind"] == "payload_step")
        & runs["cfg.controller.kind"].astype(str).str.startswith("object_")
    ]
    under = under.assign(weight=[float(res.configs[d]["disturbance"]["payload_step_weight"]) for d in under["run_dir"]])
    adaptive = under[under["cfg.controller.squeeze"] == "adaptive"].sort_values(
        ["weight", "seed", "run_dir"], ascending=[False, True, True]
    )
    for _, row in adaptive.iterrows():
        run_dir = str(row["run_dir"])
        if not res.has_timeseries(run_dir):
            continue
        same = under[
            (under["cfg.controller.squeeze"] == "fixed")
            & (under["weight"] == row["weight"])
            & (under["seed"] == row["seed"])
            & (under["path"] == row["path"])
        ].sort_values("run_dir")
        fixed = next((str(d) for d in same["run_dir"] if res.has_timeseries(str(d))), None)
        return run_dir, fixed
    return None


def squeeze_figure(res: Any, fig_dir: Path) -> Any:
    """The load-adaptive squeeze under a payload step: the load, the internal force and its set point, the cones.

    (a) each contact's tangential force ``|f_t,i|`` (the load it carries) against time; (b) the
    internal force ``(F_n,1 + F_n,2) / 2`` and its set point (:func:`squeeze_set_point`), with a
    fixed-squeeze run of the same step and seed beside it where the study has one; (c) each
    contact's normal force against its tangential force, with the friction cone
    ``F_n = |f_t| / mu`` and the adaptive squeeze's target ``F_n = |f_t| / mu + margin``.

    Parameters
    ----------
    res : dualarm.report.load.Results
        The study's runs.
    fig_dir : pathlib.Path
        Where the figure's PNG, PDF and SVG go.

    Returns
    -------
    dualarm.report.figures.Figure or None
        None when no adaptive-squeeze run under a payload step wrote its time series.
    """
    from matplotlib.lines import Line2D

    from dualarm.report import figures as fg
    from dualarm.report.labels import controller_label
    from dualarm.report.tables import sig

    picked = _step_runs(res)
    if picked is None:
        return None
    run_dir, fixed_dir = picked
    cfg = res.configs[run_dir]
    ctrl, dist = cfg["controller"], cfg["disturbance"]
    mu, margin, top = float(ctrl["mu"]), float(ctrl["squeeze_margin"]), float(ctrl["squeeze_max"])
    fd = float(cfg["object"]["squeeze_force"])
    ts, weight = float(dist["payload_step_time"]), float(dist["payload_step_weight"])
    df = res.timeseries(run_dir)
    t = df["t"].to_numpy()
    tang = {i: np.hypot(df[f"f{i}_ty"], df[f"f{i}_tz"]).to_numpy() for i in (1, 2)}

    labels = ["contact 1", "contact 2", f"internal force, {controller_label(str(ctrl['name']))}", "its set point"]
    handles: list[Any] = [Line2D([], [], color=fg.ARM_COLORS[i], ls=fg.ARM_STYLES[i]) for i in (1, 2)]
    handles += [Line2D([], [], color="tab:blue", lw=0.6), Line2D([], [], color="tab:orange", lw=1.8, alpha=0.5)]
    fixed = res.timeseries(fixed_dir) if fixed_dir else None
    if fixed is not None:
        fixed_name = controller_label(str(res.configs[fixed_dir]["controller"]["name"]))
        labels.append(f"internal force, {fixed_name} (fixed squeeze)")
        handles.append(Line2D([], [], color="tab:brown", ls="-."))
    labels += ["friction cone F_n = |f_t|/μ", "target F_n = |f_t|/μ + margin", "payload step"]
    handles += [Line2D([], [], color="tab:red"), Line2D([], [], color="tab:orange", ls="--"),
                Line2D([], [], color="tab:purple", ls=":", lw=1.0)]  # fmt: skip
    lost = any(not np.isnan(fg._fail_time(res, d)) for d in (run_dir, fixed_dir) if d)
    if lost:
        handles.append(Line2D([], [], **fg.LOST))
        labels.append("object lost")
    ncol = fg._legend_columns(labels, fg.PAGE)
    head = 0.2 + fg._legend_rows(len(labels), ncol)
    fig = fg._figure(fg.PAGE, 2.3 + head)
    axes = fg._grid(fig, 1, 3, top=head, left=0.6, wspace=0.62)[0]
    a_load, a_int, a_cone = axes
    for i in (1, 2):
        fg._series(a_load, t, tang[i], color=fg.ARM_COLORS[i], ls=fg.ARM_STYLES[i])
    f_int = 0.5 * (df["f1_n"].to_numpy() + df["f2_n"].to_numpy())
    # the set point wide and light beneath, the measured force on it
    fg._series(a_int, t, squeeze_set_point(df, mu, margin, fd, top), color="tab:orange", lw=1.8, alpha=0.5)
    fg._series(a_int, t, f_int, color="tab:blue", lw=0.6)
    if fixed is not None:
        fg._series(a_int, fixed["t"], 0.5 * (fixed["f1_n"] + fixed["f2_n"]), color="tab:brown", ls="-.")
    for ax, d in ((a_load, run_dir), (a_int, run_dir), (a_int, fixed_dir)):
        if d:
            fg._mark_failure(ax, fg._fail_time(res, d))
    for ax in (a_load, a_int):
        ax.axvline(ts, color="tab:purple", ls=":", lw=1.0)
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    a_load.set_ylabel("tangential force |f_t,i| [N]")
    a_int.set_ylabel("internal force [N]")
    every = max(1, len(df) // 1000)  # a thousand points a contact draw the path through the plane
    for i in (1, 2):
        a_cone.plot(tang[i][::every], df[f"f{i}_n"].to_numpy()[::every], color=fg.ARM_COLORS[i], ls=fg.ARM_STYLES[i])
    if fixed is not None:
        for i in (1, 2):
            a_cone.plot(np.hypot(fixed[f"f{i}_ty"], fixed[f"f{i}_tz"])[::every], fixed[f"f{i}_n"][::every],
                        color="tab:brown", ls="-.")  # fmt: skip
    reach = max(float(np.nanmax(tang[1])), float(np.nanmax(tang[2])))
    x = np.array([0.0, 1.05 * reach])
    a_cone.plot(x, x / mu, color="tab:red")
    a_cone.plot(x, x / mu + margin, color="tab:orange", ls="--")
    a_cone.set_xlim(left=0.0)
    a_cone.set_xlabel("tangential force |f_t,i| [N]")
    a_cone.set_ylabel("normal force F_n,i [N]")
    a_cone.grid(alpha=0.3)
    fg._letters(list(axes), ["the load", "the squeeze", "the friction cones"])
    fg._legend_above(fig, handles, labels, ncol=ncol)
    before = f_int[t < ts]
    after = f_int[t >= max(ts, t[-1] - 0.5)]
    rise = ""
    if len(before) and len(after):
        rise = (
            f"the internal force rises from {sig(float(np.mean(before)))} N before the step to "
            f"{sig(float(np.mean(after)))} N over the run's last 0.5 s. "
        )
    runs = fg._names(res, [d for d in (run_dir, fixed_dir) if d])
    return fg._done(
        fig,
        fig_dir / "object_squeeze_load.png",
        f"The squeeze rising with the load: a {sig(weight)} N payload step",
        f"The object gets {sig(weight)} N heavier at t = {sig(ts)} s. (a) The tangential force each contact carries. "
        f"(b) The internal force (F_n,1 + F_n,2)/2 and the adaptive squeeze's set point, the least internal force "
        f"≥ {sig(fd)} N that keeps F_n,i ≥ |f_t,i|/μ + margin at both contacts (μ = {sig(mu)}, margin = "
        f"{sig(margin)} N, at most {sig(top)} N), recomputed from the contact forces the run recorded (the wrist "
        f"sensors the law reads measure them): {rise}"
        + (
            "A fixed squeeze holds its set point, and the object slides out of the grasp. " if fixed is not None else ""
        )  # fmt: skip
        + f"(c) Each contact's normal force against its tangential force: outside the red line (the cone) the "
        f"contact slides; the adaptive squeeze keeps it on the dashed line, a margin inside. Runs: {runs}.",
    )


def section(res: Any, fig_dir: Path | None = None) -> tuple[list[Any], pd.DataFrame]:
    """The report's blocks and table (``object_level.csv``); nothing for a study without an object-level controller.

    Parameters
    ----------
    res : dualarm.report.load.Results
        The study's runs (``res.runs``).
    fig_dir : pathlib.Path, optional
        Where :func:`squeeze_figure` goes; without it, no figure.
    """
    from dualarm.report.render import FigureBlock, Heading, Para, TableBlock
    from dualarm.report.tables import Table, sig

    runs = res.runs
    kinds = runs["cfg.controller.kind"] if "cfg.controller.kind" in runs.columns else runs["controller"]
    if "scenario" not in runs.columns or not kinds.astype(str).str.startswith("object_").any():
        return [], pd.DataFrame()
    table = summary(runs)
    blocks: list[Any] = [
        Heading(2, "Object-level control: the internal force and the tracking"),
        Para(
            "Per block and controller, over the runs that held the object (the lost ones counted): the error of "
            "the internal force, the mean squeeze (f1_n + f2_n)/2, against its 5 N set point (mean of the RMS, "
            "largest of the maxima); the worst end-effector error against its command; the object's error "
            "against its path; the total ISE; the chattering (total variation of the torque per second); the "
            "least friction margin mu F_n - |F_t|. The object-level controllers regulate the internal force "
            "from the wrist sensors; the joint-space ones set it through the contact stiffness (MODEL §14)."
        ),
    ]
    shown = ["runs", "lost", *(name for name, _, _ in COLUMNS)]
    for scenario, block in table.groupby(level=0, sort=False):
        blocks.append(Heading(3, str(scenario)))
        t = Table(["Controller", *shown])
        for ctrl, row in block.droplevel(0).iterrows():
            t.rows.append([str(ctrl), *(str(int(row[c])) if c in ("runs", "lost") else sig(row[c]) for c in shown)])
        blocks.append(TableBlock(t))
    fig = squeeze_figure(res, fig_dir) if fig_dir is not None else None
    if fig is not None:
        blocks.append(FigureBlock(fig.path, fig.title, fig.caption, fig.formats))
    return blocks, table.reset_index()


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table of a study folder (``argv[0]``)."""
    from dualarm.store import read_study

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        raise SystemExit("usage: python -m dualarm.report.object_level STUDY_DIR")
    table, problems = read_study(Path(args[0]))
    for p in problems:
        print(p, file=sys.stderr)
    print(markdown(summary(table.to_pandas())))


if __name__ == "__main__":
    main()
