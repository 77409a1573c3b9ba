"""Which unit did the paper's Table 2 use? Its plausible readings tested against our values.

The paper prints "ISE ... x 10^-3" with no usable unit, and its values sit three to four
decades above ours in rad² s. For each reading of its numbers, on every entry that has a
counterpart here (a scenario of its rows run at its own conditions, both cells held the
object, the paper gives a value), this computes log10(paper / ours) and reports its median,
its interquartile range and the share of entries within one decade:

- ``rad² s as printed``: the paper's value x 1e-3 against our ISE;
- ``deg² s``: against our ISE x (180/π)²;
- ``sum over samples, no dt``: against our ISE / T_s (a sum of e² over the 1 ms samples);
- ``deg², no dt``: both;
- ``end-effector mm² s``: against arm i's end-effector ∫|e|² dt in mm² s (from its RMS error
  and the run's duration), for each of its joints.

A reading that explains the magnitudes puts the median near 0 with most entries within a
decade. None can explain the paper's square being 10-500x its circle on the same joints
while our square is within a factor of a few of our circle: that ratio is unit-free.
"""

from __future__ import annotations

import math

import numpy as np

from dualarm.report.tables import JOINTS, Comparison, Table, sig

DEG2 = (180.0 / math.pi) ** 2


def _entries(comps: list[Comparison]) -> list[tuple[str, str, int, float, float, float]]:
    """(scenario, controller, joint index, paper value x 1e-3, our ISE [rad² s], our EE ∫e² [mm² s]) per entry."""
    from dualarm.report.tables import _paper_values, paper_table2

    paper = paper_table2()
    out = []
    for c in comps:
        if c.scenario.paper_row == "noise_sigma_0.1" and "gaussian" not in c.scenario.label:
            continue  # our encoder-noise run is not the paper's noise row
        if "(object " in c.scenario.label:
            continue  # the same paper row again, with another object: counted once, with the default one
        for cell in (c.smc, c.pd):
            if cell is None or not cell.ok:
                continue
            vals = _paper_values(paper, cell.scenario.paper_row, cell.controller)
            runs = cell.runs
            duration = float(runs["cfg.sim.duration"].astype(float).mean()) if "cfg.sim.duration" in runs else math.nan
            for k, v in enumerate(vals):
                try:
                    pv = float(v) * 1e-3
                except ValueError:
                    continue
                if pv <= 0:
                    continue
                arm = int(JOINTS[k][0])
                rms = float(runs[f"ee{arm}_rms_mm"].astype(float).mean()) if f"ee{arm}_rms_mm" in runs else math.nan
                out.append((c.scenario.label, cell.controller, k, pv, float(cell.ise[k]), rms * rms * duration))
    return out


def readings(comps: list[Comparison], dt: float = 1e-3) -> list[dict]:
    """One dict per reading: name, n, median, q1, q3 of log10(paper/ours), and the share within one decade."""
    entries = _entries(comps)
    if not entries:
        return []
    pv = np.array([e[3] for e in entries])
    ise = np.array([e[4] for e in entries])
    ee = np.array([e[5] for e in entries])
    ours = {
        "rad² s as printed": ise,
        "deg² s": ise * DEG2,
        "sum over samples, no dt (rad²)": ise / dt,
        "deg², no dt": ise * DEG2 / dt,
        "end-effector mm² s": ee,
    }
    out = []
    for name, o in ours.items():
        keep = np.isfinite(o) & (o > 0)
        d = np.log10(pv[keep] / o[keep])
        if d.size == 0:
            continue
        q1, med, q3 = np.percentile(d, [25, 50, 75])
        out.append(dict(reading=name, n=int(d.size), median=float(med), q1=float(q1), q3=float(q3),
                        within=float(np.mean(np.abs(d) <= 1.0))))  # fmt: skip
    return out


def square_to_circle(comps: list[Comparison]) -> tuple[list[float], list[float]]:
    """Per joint and controller, the square's ISE over the circle's: the paper's and ours (nominal rows)."""
    from dualarm.report.tables import _paper_values, paper_table2

    paper = paper_table2()
    by = {c.scenario.label: c for c in comps}
    circle, square = by.get("circle, nominal"), by.get("square, nominal")
    if circle is None or square is None:
        return [], []
    theirs, mine = [], []
    for attr in ("smc", "pd"):
        a, b = getattr(circle, attr), getattr(square, attr)
        if a is None or b is None or not (a.ok and b.ok):
            continue
        pa = _paper_values(paper, "circle", a.controller)
        pb = _paper_values(paper, "square", b.controller)
        for k in range(6):
            try:
                theirs.append(float(pb[k]) / float(pa[k]))
            except (ValueError, ZeroDivisionError):
                pass
            mine.append(float(b.ise[k]) / float(a.ise[k]))
    return theirs, mine


def section(comps: list[Comparison]) -> tuple[Table | None, str]:
    """The readings table and what it shows (one paragraph)."""
    rows = readings(comps)
    if not rows:
        return None, ""
    t = Table(["Reading of the paper's unit", "Entries", "Median log10(paper / ours)", "Quartiles", "Within 1 decade"])
    for r in rows:
        t.rows.append([r["reading"], str(r["n"]), f"{r['median']:+.2f}", f"{r['q1']:+.2f} … {r['q3']:+.2f}",
                       f"{r['within']:.0%}"])  # fmt: skip
    best = min(rows, key=lambda r: abs(r["median"]))
    printed = next(r for r in rows if r["reading"].startswith("rad²"))
    text = (
        f"As printed (rad² s) the paper's values sit {printed['median']:+.1f} decades from ours (median over "
        f"{printed['n']} entries). The closest reading is '{best['reading']}': median {best['median']:+.2f} decades, "
        f"{best['within']:.0%} of the entries within one decade, quartiles {best['q1']:+.2f} … {best['q3']:+.2f}. "
        "A unit conversion moves every entry by the same factor, so it can place the median but not narrow the "
        "spread: entries that differ from ours by decades in opposite directions stay apart under every reading."
    )
    theirs, mine = square_to_circle(comps)
    if theirs and mine:
        text += (
            f" Nor can any reading explain the square against the circle, a unit-free ratio: the paper's square is "
            f"{sig(min(theirs))} … {sig(max(theirs))}× its circle on the same joint and controller (median "
            f"{sig(float(np.median(theirs)))}×), ours {sig(min(mine))} … {sig(max(mine))}× (median "
            f"{sig(float(np.median(mine)))}×)."
        )
    return t, text
