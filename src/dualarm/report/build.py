"""The report: a results folder -> ``report.md`` and a self-contained ``report.html``.

It rebuilds the paper's Table 2 beside the published values, tabulates every other
metric, draws the paper's figures from the runs' time series, and records the
provenance of every run. When cells hold several seeds (a Monte Carlo study) it adds
their spread, confidence intervals and the paired SMC/PD comparison
(:mod:`dualarm.report.montecarlo`). It reads only what runs wrote (the study's metrics
table and the runs' time series, with their embedded configs, see
:mod:`dualarm.report.load`), never simulates, and imports no simulation code.

Command line::

    dualarm-report RESULTS_DIR [MORE_DIRS ...] [--out OUT_DIR] [--merge]

From Python::

    from dualarm.report import build_report
    path = build_report("results/paper_table2")   # -> results/paper_table2/report/report.md
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from dualarm.locations import FIG_DIR, MODEL_DOC, REPORT
from dualarm.report.comparison import headline as comparison_headline
from dualarm.report.comparison import section as comparison_section
from dualarm.report.figures import COLUMN, LABEL_PT, PAGE, SMALL_PT, all_figures
from dualarm.report.figures import style as figure_style
from dualarm.report.hardware import section as hardware_section
from dualarm.report.latex import to_latex
from dualarm.report.load import CHOICES, ReportError, Results, load
from dualarm.report.margins import margins_section, spec_of
from dualarm.report.montecarlo import section as montecarlo_section
from dualarm.report.montecarlo import summary_sentence as mc_summary_sentence
from dualarm.report.object_level import section as object_level_section
from dualarm.report.overview import section as overview_section
from dualarm.report.population import nominal_only
from dualarm.report.population import section as population_section
from dualarm.report.render import (
    Block,
    Bullets,
    Collapsed,
    Contents,
    Details,
    FigureBlock,
    Heading,
    Para,
    TableBlock,
    to_html,
    to_markdown,
)
from dualarm.report.scorecard import section as scorecard_section
from dualarm.report.summary import general_items, summary_items
from dualarm.report.tables import (
    THETA,
    Table,
    comparisons,
    metrics_kinds,
    metrics_table,
    missing_cells,
    ordered_runs,
    paper_notes,
    ratio_table,
    table2,
    table2_cells,
    verdict,
)
from dualarm.report.theory import section as theory_section
from dualarm.report.units import section as unit_readings

__all__ = ["ReportError", "build_report"]


def _version() -> str:
    from dualarm.version import version

    return version()


#: Up to this many runs the report lists every run (its metrics and its provenance); a larger study's report
#: has a row per kind of run (the seeds of one config) instead, and runs.csv and provenance.json every run.
LISTED_RUNS = 300


def _provenance(res: Results) -> tuple[list[Block], dict[str, Any]]:
    """The provenance blocks (every run, or every kind of run in a large study, and one config per distinct
    config) and every run as a record (provenance.json)."""
    runs = ordered_runs(res)
    record: dict[str, Any] = {"report": {"dualarm": _version(), "sources": [str(r) for r in res.roots or [res.root]]},
                              "runs": [], "configs": {}}  # fmt: skip
    rows = runs.to_dict("records")
    for r in rows:
        record["runs"].append({"run_dir": str(r["run_dir"]), **{c: str(r[c]) for c in CHOICES}, "seed": int(r["seed"]),
                               "config_hash": str(r["config_hash"]), "status": str(r["status"]),
                               "reason": str(r["reason"] or ""), "version": str(r["version"]),
                               "command": str(r["command"])})  # fmt: skip
        record["configs"][str(r["config_hash"])] = res.configs[str(r["run_dir"])]
    # One full config per distinct config up to the seed: a Monte Carlo cell of 100 seeds
    # shows its config once, with its seeds, not 100 times.
    groups: dict[str, list[int]] = {}
    for i, d in enumerate(runs["run_dir"]):
        cfg = res.configs[str(d)]
        key = json.dumps({g: v for g, v in cfg.items() if g != "sim"}, sort_keys=True)
        key += json.dumps({k: v for k, v in cfg.get("sim", {}).items() if k != "seed"}, sort_keys=True)
        groups.setdefault(key, []).append(i)
    if len(rows) > LISTED_RUNS:
        table = _provenance_kinds(rows, groups)
    else:
        table = Table(["Run folder", "Choices", "Seed", "Config hash", "Status", "dualarm", "Command"])
        for r in rows:
            choices = ", ".join(f"{c}={r[c]}" for c in CHOICES)
            status = "ok" if r["status"] == "ok" else f"failed ({r['reason']})"
            table.rows.append(
                [str(r["run_dir"]), choices, str(r["seed"]), str(r["config_hash"]), status, str(r["version"]),
                 str(r["command"]) or "—"]
            )  # fmt: skip
    blocks: list[Block] = [TableBlock(table)]
    for idx in groups.values():
        first = runs.iloc[idx[0]]
        users = [str(d) for d in runs["run_dir"].iloc[idx]]
        more = f" (and {len(users) - 1} more run(s))" if len(users) > 1 else ""
        seeds = sorted({int(s) for s in runs["seed"].iloc[idx]})
        seed_text = f", seeds {_ranges(seeds)} (only sim.seed differs)" if len(seeds) > 1 else ""
        cfg = res.configs[users[0]]
        text = "{\n" + ",\n".join(f" {json.dumps(g)}: {json.dumps(v)}" for g, v in cfg.items()) + "\n}"
        blocks.append(Details(f"Config {first['config_hash']}: {users[0]}{more}{seed_text}", text, "json"))
    return blocks, record


def _provenance_kinds(rows: list[dict[str, Any]], groups: dict[str, list[int]]) -> Table:
    """The provenance table of a large study: one row per distinct config up to the seed (its runs' folders,
    seeds, statuses, versions and first command); provenance.json lists every run."""
    table = Table(["Run folders", "Choices", "Seeds", "Config hashes", "Status", "dualarm", "Command"])
    for idx in groups.values():
        first = rows[idx[0]]
        n = len(idx)
        folders = str(first["run_dir"]) + (f" and {n - 1} more" if n > 1 else "")
        failed = sum(rows[i]["status"] != "ok" for i in idx)
        status = f"{n - failed} ok" + (f", {failed} failed" if failed else "")
        versions = ", ".join(sorted({str(rows[i]["version"]) for i in idx}))
        hashes = str(first["config_hash"]) + (f" and {n - 1} more" if n > 1 else "")
        seeds = _ranges(sorted({int(rows[i]["seed"]) for i in idx}))
        choices = ", ".join(f"{c}={first[c]}" for c in CHOICES)
        table.rows.append([folders, choices, seeds, hashes, status, versions, str(first["command"]) or "—"])
    return table


def _ranges(values: list[int]) -> str:
    """``[0, 1, 2, 5]`` -> ``"0–2, 5"``."""
    out: list[str] = []
    start = prev = values[0]
    for v in [*values[1:], None]:
        if v is not None and v == prev + 1:
            prev = v
            continue
        out.append(str(start) if start == prev else f"{start}–{prev}")
        if v is not None:
            start = prev = v
    return ", ".join(out)


def _sources(res: Results) -> str:
    """The folder(s) a report reads."""
    return ", ".join(str(r) for r in res.roots) if res.roots else str(res.root)


def _margins_document(res: Results, spec, fig_dir: Path, now: str) -> tuple[list[Block], Table, dict]:
    """The report of a margins study: its margins, what the runs did, its provenance (no Table 2)."""
    runs = res.runs
    n_fail = int((runs["status"] != "ok").sum())
    blocks: list[Block] = [
        Heading(1, f"dualarm report: {res.root.resolve().name}"),
        Para(
            f"Built {now} by dualarm {_version()} from {_sources(res)} — {len(runs)} run(s) of a robustness-margins "
            f"study, {len(runs) - n_fail} held the object and {n_fail} lost it (past a margin, losing it is what these "
            "runs measure). This report reads only what the runs wrote; nothing was simulated again. The model:",
            link=("model.md", "model.md"),
        ),
    ]
    section, table = margins_section(res, fig_dir)
    blocks += section
    blocks.append(Heading(2, "What the runs did"))
    how = runs.assign(
        outcome=runs["reason"].fillna("").map(lambda r: "held" if not r else r.split(":")[0]),
    )
    counts = how.groupby(["scenario", "controller", "outcome"]).size().unstack(fill_value=0)
    header = ["parameter", "controller", *counts.columns]
    rows = [[str(i[0]), str(i[1]), *(str(int(v)) for v in r)] for i, r in counts.iterrows()]
    blocks.append(TableBlock(Table(header, rows)))
    for p in res.problems:
        blocks.append(Para(p))
    blocks.append(Heading(2, "Provenance"))
    commands = sorted({str(c) for c in runs["command"] if c})
    text = (
        f"Report built {now} with dualarm {_version()}. The study's margins section (its spec, as run) follows; "
        f"the runs' configs differ only in the controller, the parameter's value and the seed. "
        f"Versions that wrote the runs: {', '.join(sorted({str(v) for v in runs['version']}))}."
    )
    blocks.append(Para(text))
    blocks.append(Details("margins spec", spec.to_json(), "json"))
    if commands:
        blocks.append(
            Details(f"commands ({len(commands)})", "\n".join(commands[:20]) + ("\n..." if len(commands) > 20 else ""))
        )
    return blocks, pd.DataFrame(), {"margins.csv": table}


def _document(res: Results, out_dir: Path, fig_dir: Path, say: Any = None) -> tuple[list[Block], Table, dict, dict]:
    """The report's blocks, Table 2's numbers, the CSV tables beside it and its text files (LaTeX, provenance)."""
    say = say or (lambda _: None)
    runs = res.runs
    n_fail = int((runs["status"] != "ok").sum())
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    spec = spec_of(res)
    if spec is not None:
        blocks, numbers, extra = _margins_document(res, spec, fig_dir, now)
        return blocks, numbers, extra, {}
    cells = table2_cells(res)
    comps = comparisons(cells)
    t2, numbers = table2(cells)
    say(f"figures of {len(runs)} run(s)")
    figs = all_figures(res, cells, fig_dir, say)  # first: an unreadable time series lands in res.problems
    say("summary, comparisons and the paper's claims")
    summary_blocks, summary_frame = overview_section(res, fig_dir)
    cmp_blocks, cmp_table = comparison_section(res)
    mc_blocks, mc_summary, mc_paired = montecarlo_section(res, fig_dir)
    score_blocks, score_table = scorecard_section(res, nominal_only(res.runs))
    items = summary_items(res, comps)
    mc_text = mc_summary_sentence(mc_paired)
    if mc_text and items:
        items.append(mc_text)
    if cmp_blocks and items:
        items += comparison_headline(cmp_table.rename(columns={"condition": "scenario"}))
    findings = general_items(res)
    blocks: list[Block] = [
        Heading(1, f"dualarm report: {res.root.resolve().name}"),
        Para(
            f"Built {now} by dualarm {_version()} from {_sources(res)} — {len(runs)} run(s), {len(runs) - n_fail} ok, "
            f"{n_fail} failed. This report reads only what the runs wrote (their Parquet files and embedded "
            "configs); nothing was simulated again. 'MODEL §n' is a section of the model this version of dualarm "
            "simulates, copied beside this report:",
            link=("model.md", "model.md"),
        ),
        Contents(),
    ]
    hw_blocks, hw_table = hardware_section(res, fig_dir)  # the same claims under each actuator and sensor
    pop_blocks, pop_table = population_section(res)  # the same claims on populations of plants
    paper: list[Block] = list(score_blocks) + hw_blocks + pop_blocks  # the claims, judged; the findings; Table 2
    if items:
        paper += [Heading(2, "What agrees with the paper and what does not"), Bullets(items)]
    if cells:
        paper += _table2_blocks(t2, comps)
    theory_blocks, theory_table = theory_section(res, fig_dir)  # sliding-mode theory checked (MODEL §13)
    obj_blocks, obj_table = object_level_section(res, fig_dir)  # the internal force, where object-level control ran
    general = theory_blocks + summary_blocks + obj_blocks + cmp_blocks + mc_blocks
    blocks += (paper + general) if paper else general
    if findings:
        blocks += [Heading(2, "Findings"), Bullets(findings)]
    failed = ordered_runs(res)
    failed = failed[failed["status"] != "ok"]
    missing = missing_cells(res) if cells else []
    if n_fail or missing or res.problems:
        blocks.append(Heading(2, "Failed, missing and skipped runs"))
        lines = [f"failed: {d} — {why}" for d, why in zip(failed["run_dir"], failed["reason"], strict=True)]
        lines += [f"missing from the paper grid: {m}" for m in missing]
        lines += list(res.problems)
        if len(lines) > 12:  # a margins-like study with many expected drops: the list is there, closed
            blocks.append(Collapsed(f"{len(lines)} lines", [Bullets(lines)]))
        else:
            blocks.append(Bullets(lines))
    margin_blocks, margin_table = margins_section(res, fig_dir)
    blocks += margin_blocks

    blocks.append(Heading(2, "Figures"))
    if figs:
        blocks.append(
            Para(
                f"Drawn for a paper: {COLUMN:g} in (one column) or {PAGE:g} in (two columns) wide, labels at "
                f"{LABEL_PT:g} pt and ticks and legends at {SMALL_PT:g} pt at that width; each figure's PDF and SVG "
                f"are beside its PNG in {FIG_DIR}/ (linked under it)."
            )
        )
        blocks += [FigureBlock(f.path, f.title, f.caption, f.formats) for f in figs]
    else:
        blocks.append(Para("No run in this folder wrote a time series, so there is nothing to draw."))

    say("the per-run table and the provenance")
    blocks.append(Heading(2, "Every metric, per run"))
    ok = runs[runs["status"] == "ok"]
    marginal = ok[ok["mu_req_max"].astype(float) > 1]
    text = (
        f"{len(runs)} run(s): runs.csv beside this report has every metric of every run (units: "
        "dualarm.METRICS, and the Parquet table's field metadata). EE: end-effector position error; squeeze: the "
        "mean normal force (F1 + F2)/2 against the desired one; 'after dist.': from the disturbance on (— when "
        "there is none); chattering: total variation of the torques per second; effort: ∫‖τ‖² dt."
    )
    if len(marginal):
        text += (
            f" μ_req max > 1 in {len(marginal)} of {len(ok)} run(s) that held the object: the grasp needs a "
            "friction coefficient above 1. A 5 N squeeze on a 1 kg object needs μ ≈ 1, a marginal grip "
            "(MODEL §3). Failed runs show μ_req = ∞ where the normal force reached zero."
        )
    if len(runs) > LISTED_RUNS:
        text += (
            f" With more than {LISTED_RUNS} runs the table has a row per kind of run (the seeds of one config): "
            "how many held the object, and the median of each metric over those that did (over every run of "
            "the kind if none did); runs.csv has every run."
        )
        kinds = TableBlock(metrics_kinds(res))
        blocks += [Para(text), Collapsed(f"The table of the {len(runs)} run(s), by kind", [kinds])]
    else:
        blocks += [Para(text), Collapsed(f"The table of the {len(runs)} run(s)", [TableBlock(metrics_table(res))])]

    blocks.append(Heading(2, "Provenance"))
    blocks.append(
        Para(
            f"Report built {now} with dualarm {_version()}. Every run, its choices, config hash, the dualarm "
            "version that wrote it and its command, and the full config of each distinct hash: provenance.json "
            "beside this report has them all."
        )
    )
    prov_blocks, prov = _provenance(res)
    blocks.append(Collapsed(f"Every run and its config ({len(runs)} run(s))", prov_blocks))
    extra = {
        "summary.csv": summary_frame,
        "montecarlo_summary.csv": mc_summary,
        "montecarlo_paired.csv": mc_paired,
        "margins.csv": margin_table,
        "comparison.csv": cmp_table,
        "scorecard.csv": score_table,
        "realistic.csv": hw_table,
        "population.csv": pop_table,
        "theory.csv": theory_table,
        "object_level.csv": obj_table,
        "runs.csv": _runs_frame(res),
    }
    files = {"provenance.json": _provenance_json(prov)}
    if cells:
        files["table2.tex"] = to_latex(
            t2,
            "Table 2 rebuilt: ISE of the joint errors, ours beside the paper's, in 10⁻³ rad²·s; the lower of SMC's "
            "and PD's in each scenario in bold",
            "tab:dualarm-table2",
            groups=[("", 3), *((t, 2) for t in THETA)],
            notes="Ours: the mean over the runs of a cell, 3 significant digits; the paper's as printed.",
        )
    if score_blocks:
        from dualarm.report.scorecard import claims, table

        files["scorecard.tex"] = to_latex(
            table(claims(res.runs)),
            "The paper's claims, judged on runs paired by seed (two-sided tests, Holm-adjusted across the card)",
            "tab:dualarm-scorecard",
            align="p{4.2cm}lp{3cm}rp{2.4cm}p{2.4cm}p{2.4cm}rrl",
        )
    return blocks, numbers, extra, files


def _provenance_json(prov: dict[str, Any]) -> str:
    """provenance.json: the report's record, then one line per run and one per config (the C encoder writes a
    line at once; an indented dump of a thousand configs takes most of a second)."""
    report = json.dumps(prov["report"], sort_keys=False)
    runs = ",\n".join(f"  {json.dumps(r)}" for r in prov["runs"])
    configs = ",\n".join(f"  {json.dumps(h)}: {json.dumps(c)}" for h, c in prov["configs"].items())
    return f'{{\n "report": {report},\n "runs": [\n{runs}\n ],\n "configs": {{\n{configs}\n }}\n}}\n'


def _table2_blocks(t2: Table, comps: list) -> list[Block]:
    """Table 2 rebuilt, its SMC/PD ratios and verdicts, and the test of the paper's unit."""
    blocks: list[Block] = [
        Heading(2, "Table 2 rebuilt"),
        Para(
            "ISE of the joint-angle error of arm i, joint j (the paper's θ_ij), in 10⁻³ rad²·s, ours (mean over "
            "the n runs of a cell) beside the paper's for each joint, in one notation: the paper's as printed, ours "
            "to 3 significant digits (— marks a gap; table2.csv has ours unscaled and the paper's as printed, units "
            "in its header; table2.tex is the table for a paper). In each scenario the lower of SMC's and PD's ISE "
            "on each joint is in bold, ours and the paper's apart, so that the orderings compare at a glance. The "
            "magnitudes cannot match (MODEL §9 item 8): compare orderings and SMC/PD ratios, not absolute values. "
            "The ratios belong to the 1 ms control period: halving it leaves PD's ISE as it is and divides sign "
            "SMC's by about 3 (MODEL §7, dualarm-study time_step)."
        ),
        Para(
            "The paper's noise row is labelled σ = 0.1 (its text says σ² = 0.005, σ ≈ 0.07 rad); it is shown "
            "beside each of our noise levels: encoder (σ = 1e-4 rad, where the comparison is made, MODEL §9 "
            "item 7), gaussian_paper (σ ≈ 0.07 rad) and gaussian_sigma01 (σ = 0.1 rad), as far as they were run. At "
            "the paper's own noise levels the object is expected to be dropped; such a cell shows the drop time "
            "instead of numbers. Our SMC row is the paper's SMC (switching sign); smc_sat and smc_tanh rows, "
            "where present, have no paper counterpart. The paper's scenarios run with another object follow the "
            "paper's rows, each in a row of its own."
        ),
        TableBlock(t2),
        Para("Source of the paper's values: " + " ".join(paper_notes())),
        Heading(3, "SMC/PD ratio per joint (below 1: SMC has the lower ISE)"),
        TableBlock(ratio_table(comps)),
        Bullets([verdict(c) for c in comps]),
    ]
    units_table, units_text = unit_readings(comps)
    if units_table is not None:
        blocks += [Heading(3, "Which unit did the paper use?"), TableBlock(units_table), Para(units_text)]
    return blocks


def _runs_frame(res: Results) -> pd.DataFrame:
    """Every run's metrics and choices (``runs.csv``): the table's columns but the configs' and the JSON."""
    runs = ordered_runs(res)
    drop = [c for c in runs.columns if c.startswith("cfg.") or c in ("config_json", "config")]
    return runs.drop(columns=drop)


def build_report(
    results_dir: str | Path | Sequence[str | Path],
    out_dir: str | Path | None = None,
    merge: bool = False,
    problems: list[str] | None = None,
    say: Any = None,
) -> Path:
    """Build the report of a study folder: ``report/report.md``, ``report.html``, ``table2.csv``, figures.

    With several seeds per cell also ``montecarlo_summary.csv`` and
    ``montecarlo_paired.csv`` (the statistics at full precision, unscaled units).

    The report is built in a new hidden folder beside the old one (``.report-<stamp>``),
    and ``report`` is then switched to it in one atomic step (a symbolic link replaced by
    ``rename``): a kill at any moment leaves the old report or the new one, whole.

    Parameters
    ----------
    results_dir : path or sequence of path
        A study folder, or several merged (each run counted once).
    out_dir : path, optional
        Where ``report/`` goes; the (first) study folder by default.
    merge : bool
        Allow a folder holding several studies (see :func:`dualarm.report.load.load`).
    problems : list, optional
        Receives one line per file that was skipped and per run left out (also listed in
        the report itself).
    say : callable, optional
        Called with a line as each part of the report is started (``dualarm-report`` prints them).

    Returns
    -------
    pathlib.Path
        The path of ``report/report.md``.

    Raises
    ------
    ReportError
        If the folder does not exist or holds no readable dualarm run.
    """
    say = say or (lambda _: None)
    res = load(results_dir, merge=merge)
    say(f"read {len(res.runs)} run(s) from {_sources(res)}")
    out = Path(out_dir) if out_dir is not None else res.root
    out.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now().strftime("%Y%m%dT%H%M%S%f")
    build = out / f".{REPORT}-{stamp}-{os.getpid()}"
    build.mkdir()
    try:
        fig_dir = build / FIG_DIR
        with figure_style():
            blocks, numbers, extra, files = _document(res, build, fig_dir, say)
        say("writing report.md, report.html and the tables beside them")
        (build / "report.md").write_text(to_markdown(blocks, build), encoding="utf-8")
        (build / "report.html").write_text(
            to_html(blocks, f"dualarm report: {res.root.resolve().name}"), encoding="utf-8"
        )
        if len(numbers.columns):  # a margins study has no Table 2
            numbers.to_csv(build / "table2.csv", index=False)
        for name, df in extra.items():
            if not df.empty:
                df.to_csv(build / name, index=False)
        for name, text in files.items():
            (build / name).write_text(text, encoding="utf-8")
        if MODEL_DOC.is_file():  # the "MODEL §n" the report cites, as this dualarm version simulates it
            shutil.copyfile(MODEL_DOC, build / MODEL_DOC.name)
        for path in build.rglob("*"):
            if path.is_file():
                os.chmod(path, 0o666 & ~_umask())
        _fsync_tree(build)
        _switch(out / REPORT, build)
        if problems is not None:
            problems.extend(res.problems)
    except BaseException:
        shutil.rmtree(build, ignore_errors=True)
        raise
    return out / REPORT / "report.md"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_tree(folder: Path) -> None:
    """Flush the new report's files to disk before it replaces the old one."""
    for path in folder.rglob("*"):
        if path.is_file():
            with open(path, "rb") as fh:
                os.fsync(fh.fileno())


def _switch(link: Path, target: Path) -> None:
    """Point ``link`` at ``target`` atomically (a new symlink renamed over the old), then drop old builds."""
    tmp = link.with_name(f".{link.name}-link-{os.getpid()}")
    tmp.unlink(missing_ok=True)
    os.symlink(target.name, tmp)
    if link.is_dir() and not link.is_symlink():  # a report folder of an older layout
        shutil.rmtree(link)
    os.replace(tmp, link)
    for old in link.parent.glob(f".{REPORT}-*"):
        if old.is_dir() and old.name != target.name and not _building(old):
            shutil.rmtree(old, ignore_errors=True)


def _building(folder: Path) -> bool:
    """Whether ``folder`` is a report another live process of this host is building."""
    pid = folder.name.rsplit("-", 1)[-1]
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    from dualarm.store.files import pid_alive

    return pid_alive(int(pid))
