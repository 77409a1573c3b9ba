"""The report's tables: Table 2 rebuilt beside the paper's, SMC/PD ratios, per-run metrics.

A table is a :class:`Table` of strings, rendered to Markdown and HTML by
:mod:`dualarm.report.render`. The numbers behind Table 2 are also returned as a
DataFrame (written to ``table2.csv`` at full precision).

Scenarios of the paper's Table 2 (MODEL §6) and how runs map to them, by their choice
names (payload ``nominal``, uncertainty ``none``, the ideal actuator and no joint friction in every
case):

=========================  ===========================================================
paper row                  runs
=========================  ===========================================================
``circle``                 path circle, disturbance none, sensor ideal
``square``                 path square, disturbance none, sensor ideal
``mass_disturbance_1N``    path circle, disturbance payload_step, sensor ideal
``noise_sigma_0.1``        path circle, disturbance none, any other sensor (encoder,
                           gaussian_paper, gaussian_sigma01, ...): one row each
=========================  ===========================================================
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
import pandas as pd

from dualarm.report.load import CHOICES, Results
from dualarm.schema import JOINTS

ISE_COLS = [f"ise{j}" for j in JOINTS]
THETA = [f"θ{j}" for j in JOINTS]
GAP = "—"
SPAN = "\x00span"  # a cell merged into the one on its left (colspan in HTML, empty in Markdown)
PAPER_ROWS = ["circle", "square", "mass_disturbance_1N", "noise_sigma_0.1"]
PAPER_CONTROLLERS = {"smc": "SMC", "pd": "PD"}  # our choice name -> the paper's row label
NOISE_ORDER = ["filtered", "encoder", "gaussian_paper", "gaussian_sigma01"]
# The paper grid whose absence is reported as "missing": MODEL §9 item 7 makes the
# encoder level the noise comparison.
GRID = [("circle", "none", "ideal"), ("square", "none", "ideal"), ("circle", "payload_step", "ideal")]
GRID_NOISE = ("circle", "none", "encoder")
PLAIN = ("none", "nominal", "default")  # choice values a short run label leaves out


@dataclass
class Table:
    """A table of already formatted cells.

    Attributes
    ----------
    header : list of str
    rows : list of list of str
    marks : set of (int, int)
        Cells (row, column) shown in bold: the better of a pair.
    row_class : dict of int to str
        A row's class in HTML (``fail``: a claim that fails, shown marked).
    """

    header: list[str]
    rows: list[list[str]] = field(default_factory=list)
    marks: set[tuple[int, int]] = field(default_factory=set)
    row_class: dict[int, str] = field(default_factory=dict)


def sig(value: float, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; NaN -> "—".

    Positional between 1e-4 and 1e6 (``0.000322``, ``1940``), scientific outside
    (``3.11e-10``), so that tiny ISE values stay readable.
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return GAP
    value = float(value)
    if math.isinf(value):
        return "∞" if value > 0 else "-∞"
    if value == 0:
        return "0"
    if not 1e-4 <= abs(value) < 1e6:
        text = np.format_float_scientific(value, precision=digits - 1, unique=False, trim="-", exp_digits=1)
        return text.replace(".e", "e")  # numpy keeps the point of "1.e-6"
    return np.format_float_positional(value, precision=digits, unique=False, fractional=False, trim="-")


def plain(value: float, digits: int = 3) -> str:
    """A number in positional notation with ``digits`` significant digits, as the paper prints its table
    (``0.000322``, ``7370``); NaN -> "—"."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return GAP
    value = float(value)
    if value == 0 or not math.isfinite(value):
        return sig(value)
    return np.format_float_positional(value, precision=digits, unique=False, fractional=False, trim="-")


def sci(value: float, digits: int = 3) -> str:
    """A number in one notation for a whole table: ``3.22e-4``, ``1.6e0``, ``2.12e1``; NaN -> "—"."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return GAP
    value = float(value)
    if value == 0:
        return "0"
    text = np.format_float_scientific(value, precision=digits - 1, unique=False, trim="-", exp_digits=1)
    return text.replace(".e", "e")  # numpy keeps the point of "5.e-4"


def paper_table2() -> pd.DataFrame:
    """The paper's Table 2 as printed: strings, ``""`` where the paper has a gap.

    Returns
    -------
    pandas.DataFrame
        Columns ``scenario, controller, theta11 ... theta23`` (ISE x 1e-3 rad^2 s).
    """
    text = resources.files("dualarm").joinpath("data", "paper_table2.csv").read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header, body = rows[0], rows[1:]
    return pd.DataFrame(body, columns=header, dtype=str)


def paper_notes() -> list[str]:
    """The comment lines of the shipped CSV (its own description of the source)."""
    text = resources.files("dualarm").joinpath("data", "paper_table2.csv").read_text(encoding="utf-8")
    return [line.lstrip("# ").rstrip() for line in text.splitlines() if line.lstrip().startswith("#")]


@dataclass(frozen=True)
class Scenario:
    """A row group of Table 2: which paper row it compares with, and its label."""

    order: tuple[int, int, str]
    paper_row: str
    label: str


def ideal_plant(row: pd.Series) -> bool:
    """Whether a run's actuator is ideal, its joints frictionless and its plant the nominal one (no
    population drawn), as the paper's (a table of an earlier version, without these columns, was)."""
    return (
        row.get("actuator", "ideal") == "ideal"
        and row.get("joint_friction", "none") == "none"
        and row.get("population", "nominal") == "nominal"
    )


def ideal_plants(runs: pd.DataFrame) -> pd.Series:
    """:func:`ideal_plant` of every run at once (bool, on ``runs``' index)."""
    ok = pd.Series(True, index=runs.index)
    for col, plain in (("actuator", "ideal"), ("joint_friction", "none"), ("population", "nominal")):
        if col in runs.columns:
            ok &= runs[col] == plain
    return ok


def scenario_of(row: pd.Series) -> Scenario | None:
    """The Table 2 scenario of a run (by its choice names), or None if it is not one."""
    if row["payload"] != "nominal" or row["uncertainty"] != "none" or not ideal_plant(row):
        return None
    path, dist, noise = row["path"], row["disturbance"], row["sensor"]
    suffix = "" if row["object"] == "default" else f" (object {row['object']})"
    # the paper's rows first, in its order; the same rows with another object below them, each a row of its own
    after = 0 if row["object"] == "default" else len(PAPER_ROWS)
    if dist == "none" and noise == "ideal" and path in ("circle", "square"):
        i = PAPER_ROWS.index(path)
        return Scenario((after + i, 0, row["object"]), path, f"{path}, nominal{suffix}")
    if path == "circle" and dist == "payload_step" and noise == "ideal":
        return Scenario((after + 2, 0, row["object"]), "mass_disturbance_1N", f"circle + payload step (1 N){suffix}")
    if path == "circle" and dist == "none" and noise != "ideal":
        k = NOISE_ORDER.index(noise) if noise in NOISE_ORDER else len(NOISE_ORDER)
        sigma = float(row.get("cfg.sensor.sigma", math.nan))
        velocity = row.get("cfg.sensor.velocity", "")
        velocity = velocity if isinstance(velocity, str) else ""
        rate = {"ideal": "true rate", "difference": "differenced rate", "filtered_difference": "filtered rate"}.get(
            velocity, ""
        )
        noise_text = [] if math.isnan(sigma) else (["no noise"] if sigma == 0 else [f"σ = {sig(sigma)} rad"])
        what = noise_text + ([rate] if rate else [])
        level = f" ({', '.join(what)})" if what else ""
        return Scenario((after + 3, k, noise + row["object"]), "noise_sigma_0.1",
                        f"circle + noise {noise}{level}{suffix}")  # fmt: skip
    return None


def short_verdict(verdict: str) -> str:
    """A verdict's first word or words, without its reason (``"holds"``); ``"—"`` for none."""
    return verdict.split(" (")[0] if verdict else "—"


def median_text(ok: pd.DataFrame, col: str) -> str:
    """The median of a metric over runs, 3 significant digits; ``"—"`` without runs or the column."""
    return sig(float(ok[col].astype(float).median())) if col in ok.columns and len(ok) else "—"


def controller_order(name: str) -> tuple[int, str]:
    """Sort key: smc, pd, then the others alphabetically."""
    return ({"smc": 0, "pd": 1}.get(name, 2), name)


def variant_label(row: pd.Series, swept: list[str]) -> str:
    """``"eps=0.01, ..."`` from the swept config keys of a run ("" when nothing is swept)."""
    parts = []
    for col in swept:
        value = row[col]
        text = sig(value) if isinstance(value, float) else str(value)
        parts.append(f"{col.split('.')[-1]}={text}")
    return ", ".join(parts)


def drop_text(cell: pd.DataFrame) -> str:
    """What the failed runs of a cell did, e.g. ``"dropped at t = 0.007 s"``."""
    failed = cell[cell["status"] != "ok"]
    times = sorted(float(t) for t in failed["fail_time"] if not math.isnan(float(t)))
    dropped = bool(failed["lost_contact"].all())
    what = "dropped" if dropped else "failed"
    if len(times) == 0:
        when = ""
    elif len(times) == 1:
        when = f" at t = {sig(times[0], 5)} s"
    else:
        when = f" at t = {sig(times[0], 5)} … {sig(times[-1], 5)} s"
    if len(failed) < len(cell):
        return f"{what} in {len(failed)}/{len(cell)} runs{when}"
    return f"{what}{when}"


@dataclass
class Cell:
    """The runs of one scenario x controller (x variant) cell of Table 2."""

    scenario: Scenario
    controller: str
    variant: str
    runs: pd.DataFrame

    @property
    def n(self) -> int:
        return len(self.runs)

    @property
    def missing(self) -> bool:
        """A cell of the paper grid that no run filled."""
        return len(self.runs) == 0

    @property
    def ok(self) -> bool:
        return not self.missing and bool((self.runs["status"] == "ok").all())

    @property
    def ise(self) -> np.ndarray:
        """Mean ISE over the cell's runs, per joint [rad^2 s], shape (6,)."""
        return self.runs[ISE_COLS].astype(float).mean().to_numpy()


def table2_cells(res: Results) -> list[Cell]:
    """Group the runs of the Table 2 scenarios into cells, in the paper's order."""
    runs = res.runs
    groups: dict[tuple, list[int]] = {}
    keys: dict[tuple, tuple[Scenario, str, str]] = {}
    scenarios = res.per_kind(scenario_of)
    variants = res.per_kind(lambda row: variant_label(row, res.swept_in(row)))
    for i, sc, variant, ctrl in zip(runs.index, scenarios, variants, runs["controller"], strict=True):
        if sc is None:
            continue
        key = (sc.order, controller_order(ctrl), variant)
        groups.setdefault(key, []).append(i)
        keys[key] = (sc, ctrl, variant)
    cells = {k: Cell(*keys[k], runs.loc[groups[k]]) for k in groups}
    if is_table2_study(res):
        # Cells of the paper grid that were not run: shown as "missing", never left out.
        for path, dist, noise in [*GRID, GRID_NOISE]:
            probe = {"payload": "nominal", "uncertainty": "none", "object": "default"}
            probe.update(path=path, disturbance=dist, sensor=noise)
            same = runs[
                (runs["sensor"] == noise)
                & (runs["path"] == path)
                & (runs["disturbance"] == dist)
                & (runs["object"] == "default")
            ]
            for key in ("cfg.sensor.sigma", "cfg.sensor.velocity"):  # what the scenario's label says
                probe[key] = same[key].iloc[0] if len(same) and key in same.columns else math.nan
            sc = scenario_of(pd.Series(probe))
            for ctrl in PAPER_CONTROLLERS:
                if not any(c.scenario == sc and c.controller == ctrl and not c.variant for c in cells.values()):
                    key = (sc.order, controller_order(ctrl), "")
                    cells[key] = Cell(sc, ctrl, "", runs.iloc[0:0])
    return [cells[k] for k in sorted(cells)]


def is_table2_study(res: Results) -> bool:
    """True if the folder looks like a Table 2 study: named so, or runs of two or more grid scenarios."""
    if "table2" in res.root.resolve().name.lower():
        return True
    grid = {*GRID, GRID_NOISE}
    runs = res.runs
    paper = runs[
        (runs["payload"] == "nominal")
        & (runs["uncertainty"] == "none")
        & runs["controller"].isin(list(PAPER_CONTROLLERS))
        & ideal_plants(runs)
    ]
    seen = set(zip(paper["path"], paper["disturbance"], paper["sensor"], strict=True))
    return len(seen & grid) >= 2


def missing_cells(res: Results) -> list[str]:
    """Cells of the paper grid (4 scenarios x SMC, PD; the sensor at encoder level) with no run.

    Empty unless :func:`is_table2_study`: a chattering sweep is not missing the square.
    """
    if not is_table2_study(res):
        return []
    runs = res.runs
    plain_runs = runs[(runs["payload"] == "nominal") & (runs["uncertainty"] == "none") & (runs["object"] == "default")]
    cols = [plain_runs[c] for c in ("path", "disturbance", "sensor", "controller")]
    have = set(zip(*cols, strict=True))
    out = []
    for path, dist, noise in [*GRID, GRID_NOISE]:
        for ctrl in PAPER_CONTROLLERS:
            if (path, dist, noise, ctrl) not in have:
                out.append(f"path={path}, disturbance={dist}, sensor={noise}, controller={ctrl}")
    return out


def _paper_values(paper: pd.DataFrame, paper_row: str, controller: str) -> list[str]:
    label = PAPER_CONTROLLERS.get(controller)
    hit = paper[(paper["scenario"] == paper_row) & (paper["controller"] == label)]
    if label is None or hit.empty:
        return [GAP] * 6
    return [v if v.strip() else GAP for v in hit.iloc[0][[f"theta{j}" for j in JOINTS]]]


UNIT_CSV = "rad^2 s"  # the unit of table2.csv's ISE columns (not scaled)


def table2(cells: list[Cell]) -> tuple[Table, pd.DataFrame]:
    """Table 2 rebuilt: for each joint our ISE beside the paper's, both x 1e-3 rad^2 s in one notation.

    Returns
    -------
    table : Table
        Columns ``θij ours``, ``θij paper`` side by side per joint: the paper's values as it
        prints them, ours in the same positional notation to 3 significant digits
        (:func:`plain`). In each scenario the lower of SMC's and PD's ISE on each joint is
        marked, ours and the paper's apart (so that the orderings compare at a glance).
    numbers : pandas.DataFrame
        One row per cell: scenario, controller, variant, n, status text, the mean
        ``ise11 [rad^2 s]`` ... (not scaled) and the paper's values as printed
        ``paper theta11 [1e-3 rad^2 s]`` ..., for ``table2.csv``: the units are in the header.
    """
    paper = paper_table2()
    header = ["Scenario", "Controller", "n"] + [f"{t} {who}" for t in THETA for who in ("ours", "paper")]
    table = Table(header)
    numbers = []
    for cell in cells:
        name = cell.controller + (f" ({cell.variant})" if cell.variant else "")
        paper_vals = _paper_values(paper, cell.scenario.paper_row, cell.controller) if not cell.variant else [GAP] * 6
        paper_shown = list(paper_vals)  # as printed
        if cell.missing:
            state = "missing (not run)"
        elif cell.ok:
            state = "ok"
        else:
            state = drop_text(cell.runs)
        if cell.ok:
            cols = [x for v, p in zip(cell.ise, paper_shown, strict=True) for x in (plain(1e3 * v), p)]
        else:  # the state in the first column, the paper's values still beside their joints
            cols = [x for k, p in enumerate(paper_shown) for x in ((state if k == 0 else GAP), p)]
        table.rows.append([cell.scenario.label, name, str(cell.n), *cols])
        rec = {
            "scenario": cell.scenario.label,
            "paper_row": cell.scenario.paper_row,
            "controller": cell.controller,
            "variant": cell.variant,
            "n": cell.n,
            "status": state,
        }
        rec.update({f"{c} [{UNIT_CSV}]": (v if cell.ok else math.nan) for c, v in zip(ISE_COLS, cell.ise, strict=True)})
        rec.update({f"paper theta{j} [1e-3 {UNIT_CSV}]": (float(v) if v != GAP else math.nan)
                    for j, v in zip(JOINTS, paper_vals, strict=True)})  # fmt: skip
        numbers.append(rec)
    _mark_better(table, cells)
    return table, pd.DataFrame(numbers)


def _mark_better(table: Table, cells: list[Cell]) -> None:
    """Mark, per scenario and joint, the lower ISE of SMC and PD: ours where both held, the paper's where given."""
    rows: dict[Scenario, dict[str, int]] = {}
    for i, cell in enumerate(cells):
        if not cell.variant and cell.controller in PAPER_CONTROLLERS and not cell.missing:
            rows.setdefault(cell.scenario, {})[cell.controller] = i
    for pair in rows.values():
        if set(pair) != {"smc", "pd"}:
            continue
        a, b = pair["smc"], pair["pd"]
        both_held = cells[a].ok and cells[b].ok
        for k in range(len(JOINTS)):
            if both_held and cells[a].ise[k] != cells[b].ise[k]:
                table.marks.add((a if cells[a].ise[k] < cells[b].ise[k] else b, 3 + 2 * k))
            try:  # the paper's values as printed (a gap: nothing to compare)
                va, vb = float(table.rows[a][4 + 2 * k]), float(table.rows[b][4 + 2 * k])
            except ValueError:
                continue
            if va != vb:
                table.marks.add((a if va < vb else b, 4 + 2 * k))


@dataclass
class Comparison:
    """SMC against PD in one scenario: ratios per joint, ours and the paper's."""

    scenario: Scenario
    smc: Cell | None
    pd: Cell | None
    ours: np.ndarray  # SMC/PD ISE ratio per joint, NaN where not available
    paper: np.ndarray

    @property
    def wins(self) -> int | None:
        """Joints where our SMC has the lower ISE (None if no comparison)."""
        if np.isnan(self.ours).all():
            return None
        return int((self.ours < 1).sum())

    @property
    def paper_wins(self) -> tuple[int, int]:
        """(joints where the paper's SMC is lower, joints the paper gives both values for)."""
        ok = ~np.isnan(self.paper)
        return int((self.paper[ok] < 1).sum()), int(ok.sum())


def _paper_float(paper: pd.DataFrame, row: str, ctrl: str) -> np.ndarray:
    vals = _paper_values(paper, row, ctrl)
    return np.array([math.nan if v == GAP else float(v) for v in vals])


def comparisons(cells: list[Cell]) -> list[Comparison]:
    """One comparison per scenario holding an SMC (sign) cell or a PD cell, no variants."""
    paper = paper_table2()
    by_scenario: dict[Scenario, dict[str, Cell]] = {}
    for cell in cells:
        if cell.variant or cell.controller not in PAPER_CONTROLLERS or cell.missing:
            continue
        by_scenario.setdefault(cell.scenario, {})[cell.controller] = cell
    out = []
    for sc in sorted(by_scenario, key=lambda s: s.order):
        smc, pd_ = by_scenario[sc].get("smc"), by_scenario[sc].get("pd")
        if smc is not None and pd_ is not None and smc.ok and pd_.ok:
            with np.errstate(divide="ignore", invalid="ignore"):
                ours = smc.ise / pd_.ise
        else:
            ours = np.full(6, math.nan)
        ps, pp = _paper_float(paper, sc.paper_row, "smc"), _paper_float(paper, sc.paper_row, "pd")
        out.append(Comparison(sc, smc, pd_, ours, ps / pp))
    return out


def verdict(c: Comparison) -> str:
    """One line: does SMC beat PD here, as the paper claims?"""
    pw, pn = c.paper_wins
    paper = f"the paper's own values: SMC lower on {pw} of {pn} joints" + (" (one gap)" if pn == 5 else "")
    if c.smc is None or c.pd is None:
        have = "SMC" if c.smc is not None else "PD"
        return f"{c.scenario.label}: only {have} was run, no comparison ({paper})."
    if not (c.smc.ok and c.pd.ok):
        parts = [f"{name} {drop_text(cell.runs)}" for name, cell in (("SMC", c.smc), ("PD", c.pd)) if not cell.ok]
        return f"{c.scenario.label}: {' and '.join(parts)}; no ISE comparison ({paper})."
    w = c.wins
    claim = "SMC beats PD" if w == 6 else ("SMC beats PD on most joints" if w >= 4 else "SMC does not beat PD")
    return f"{c.scenario.label}: {claim}, lower ISE on {w} of 6 joints ({paper})."


def ratio_table(comps: list[Comparison]) -> Table:
    """SMC/PD ISE ratio per joint, ours and the paper's (< 1: SMC better)."""
    header = ["Scenario"] + [f"{t} ours" for t in THETA] + [f"{t} paper" for t in THETA]
    table = Table(header)
    for c in comps:
        ours = [sig(v) for v in c.ours]
        table.rows.append([c.scenario.label, *ours, *[sig(v) for v in c.paper]])
    return table


def run_label(res: Results, row: pd.Series) -> str:
    """A short label of a run: path, controller, other choices unless none/nominal/default, swept keys, seed."""
    parts = [kind_label(res, row)]
    if res.runs["seed"].nunique() > 1:
        parts.append(f"seed {row['seed']}")
    return " · ".join(parts)


def kind_label(res: Results, row: pd.Series) -> str:
    """:func:`run_label` without the seed: the same for every run of a kind (:meth:`Results.per_kind`)."""
    parts = [str(row["path"]), str(row["controller"])]
    for c in CHOICES[2:]:
        if row[c] not in PLAIN:
            parts.append(f"{c}={row[c]}")
    v = variant_label(row, res.swept_in(row))
    if v:
        parts.append(v)
    return " · ".join(parts)


def run_labels(res: Results, runs: pd.DataFrame) -> list[str]:
    """:func:`run_label` of every row of ``runs`` (a selection of ``res.runs``), computed once per kind."""
    kinds = res.per_kind(lambda row: kind_label(res, row), runs)
    if res.runs["seed"].nunique() > 1:
        return [f"{k} · seed {s}" for k, s in zip(kinds, runs["seed"], strict=True)]
    return kinds


METRIC_HEADER = [
    "Run",
    "Status",
    "EE max [mm]",
    "EE RMS arm 1 / 2 [mm]",
    "Object RMS / max [mm]",
    "Squeeze RMS / max [N]",
    "Squeeze after dist. RMS / max [N]",
    "Chattering [N·m/s]",
    "Effort [N²·m²·s]",
    "μ_req max",
    "Lost contact",
]


def _metric_cells(r: Mapping[str, Any]) -> list[str]:
    """The metric cells of one row of :func:`metrics_table` (a run's values, or a kind's medians)."""
    return [
        sig(r["ee_max_mm"]),
        f"{sig(r['ee1_rms_mm'])} / {sig(r['ee2_rms_mm'])}",
        f"{sig(r['obj_rms_mm'])} / {sig(r['obj_max_mm'])}",
        f"{sig(r['squeeze_rms_N'])} / {sig(r['squeeze_max_N'])}",
        f"{sig(r['squeeze_rms_after_N'])} / {sig(r['squeeze_max_after_N'])}",
        sig(r["chattering"]),
        sig(r["effort"]),
        sig(r["mu_req_max"]),
    ]


def metrics_table(res: Results) -> Table:
    """Every other metric, one row per run (MODEL §8)."""
    table = Table(list(METRIC_HEADER))
    runs = ordered_runs(res)
    for label, r in zip(run_labels(res, runs), runs.to_dict("records"), strict=True):
        status = "ok" if r["status"] == "ok" else f"failed: {r['reason']}"
        table.rows.append([label, status, *_metric_cells(r), "yes" if bool(r["lost_contact"]) else "no"])
    return table


MEDIAN_COLUMNS = ["ee_max_mm", "ee1_rms_mm", "ee2_rms_mm", "obj_rms_mm", "obj_max_mm", "squeeze_rms_N",
                  "squeeze_max_N", "squeeze_rms_after_N", "squeeze_max_after_N", "chattering", "effort",
                  "mu_req_max"]  # fmt: skip


def metrics_kinds(res: Results) -> Table:
    """:func:`metrics_table` of a large study: a row per kind of run (its seeds), in the same order; each
    metric the median over the kind's runs that held the object (over all of them if none did)."""
    header = ["Runs (seeds)", "Status", *(f"{h}, median" for h in METRIC_HEADER[2:-1]), "Lost contact"]
    table = Table(header)
    runs = ordered_runs(res)
    kinds = pd.Series(res.per_kind(lambda row: kind_label(res, row), runs), index=runs.index)
    ok = runs["status"] == "ok"
    values = runs[MEDIAN_COLUMNS].apply(pd.to_numeric, errors="coerce")
    held = values[ok].groupby(kinds[ok], sort=False).median()
    every = values.groupby(kinds, sort=False).median()
    n = kinds.groupby(kinds, sort=False).size()
    n_ok = ok.groupby(kinds, sort=False).sum()
    lost = runs["lost_contact"].astype(bool).groupby(kinds, sort=False).sum()
    seeds = runs["seed"].groupby(kinds, sort=False).agg(lambda s: len(set(s)))
    for kind in n.index:
        k, k_ok = int(n[kind]), int(n_ok[kind])
        med = (held.loc[kind] if k_ok else every.loc[kind]).to_dict()
        status = f"{k_ok} of {k} ok" if k_ok < k else f"all {k} ok"
        lost_text = f"{int(lost[kind])} of {k}"
        table.rows.append([f"{kind} ({int(seeds[kind])} seeds)", status, *_metric_cells(med), lost_text])
    return table


def ordered_runs(res: Results) -> pd.DataFrame:
    """The runs, Table 2 scenarios first in the paper's order, then the rest by folder."""
    runs = res.runs
    first = [sc.order if sc is not None else (9, 0, "") for sc in res.per_kind(scenario_of)]
    ctrl = [controller_order(c) for c in runs["controller"]]
    keys = list(zip(first, ctrl, runs["run_dir"], strict=True))
    order = sorted(range(len(keys)), key=keys.__getitem__)  # stable: equal keys keep the table's order
    return runs.iloc[order].copy()
