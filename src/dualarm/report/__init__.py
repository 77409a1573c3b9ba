"""The report: a results folder -> ``report.md`` and a self-contained ``report.html``.

It rebuilds the paper's Table 2 beside the published values, tabulates every other
metric, draws the paper's figures from the runs' time series, and records the
provenance of every run. When cells hold several seeds (a Monte Carlo study) it adds
their spread, confidence intervals and the paired SMC/PD comparison
(:mod:`dualarm.report.montecarlo`). It reads only what runs wrote (per-run Parquet
folders and batched datasets, with their embedded configs, see
:mod:`dualarm.report.load`) and never simulates.

Command line::

    dualarm-report RESULTS_DIR [MORE_DIRS ...] [--out OUT_DIR]

From Python::

    from dualarm.report import build_report
    path = build_report("results/paper_table2")   # -> results/paper_table2/report.md
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from dualarm.report.figures import all_figures
from dualarm.report.load import CHOICES, ReportError, Results, load
from dualarm.report.montecarlo import section as montecarlo_section
from dualarm.report.montecarlo import summary_sentence as mc_summary_sentence
from dualarm.report.render import Block, Bullets, Details, FigureBlock, Heading, Para, TableBlock, to_html, to_markdown
from dualarm.report.summary import summary
from dualarm.report.tables import (
    Table,
    comparisons,
    metrics_table,
    missing_cells,
    ordered_runs,
    paper_notes,
    ratio_table,
    table2,
    table2_cells,
    verdict,
)

__all__ = ["ReportError", "build_report", "main"]

FIG_DIR = "report_figures"


def _version() -> str:
    from dualarm import __version__

    return __version__


def _provenance(res: Results) -> list[Block]:
    runs = ordered_runs(res)
    table = Table(["Run folder", "Choices", "Seed", "Config hash", "Status", "dualarm", "Command"])
    for _, r in runs.iterrows():
        choices = ", ".join(f"{c}={r[c]}" for c in CHOICES)
        status = "ok" if r["status"] == "ok" else f"failed ({r['reason']})"
        table.rows.append(
            [str(r["run_dir"]), choices, str(r["seed"]), str(r["config_hash"]), status, str(r["version"]),
             str(r["command"]) or "—"]
        )  # fmt: skip
    blocks: list[Block] = [TableBlock(table)]
    # One full config per distinct config up to the seed: a Monte Carlo cell of 100 seeds
    # shows its config once, with its seeds, not 100 times.
    groups: dict[str, list[int]] = {}
    for i, d in enumerate(runs["run_dir"]):
        cfg = res.configs[str(d)]
        key = json.dumps({g: v for g, v in cfg.items() if g != "sim"}, sort_keys=True)
        key += json.dumps({k: v for k, v in cfg.get("sim", {}).items() if k != "seed"}, sort_keys=True)
        groups.setdefault(key, []).append(i)
    for idx in groups.values():
        first = runs.iloc[idx[0]]
        users = [str(d) for d in runs["run_dir"].iloc[idx]]
        more = f" (and {len(users) - 1} more run(s))" if len(users) > 1 else ""
        seeds = sorted({int(s) for s in runs["seed"].iloc[idx]})
        seed_text = f", seeds {_ranges(seeds)} (only sim.seed differs)" if len(seeds) > 1 else ""
        cfg = res.configs[users[0]]
        text = "{\n" + ",\n".join(f" {json.dumps(g)}: {json.dumps(v)}" for g, v in cfg.items()) + "\n}"
        blocks.append(Details(f"Config {first['config_hash']}: {users[0]}{more}{seed_text}", text, "json"))
    return blocks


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


def _document(res: Results, out_dir: Path, fig_dir: Path) -> tuple[list[Block], Table, dict]:
    runs = res.runs
    n_fail = int((runs["status"] != "ok").sum())
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    cells = table2_cells(res)
    comps = comparisons(cells)
    t2, numbers = table2(cells)
    figs = all_figures(res, cells, fig_dir)  # first: an unreadable time series lands in res.problems
    text = summary(res, comps)
    mc_blocks, mc_summary, mc_paired = montecarlo_section(res, fig_dir)
    mc_text = mc_summary_sentence(mc_paired)
    if mc_text:
        text += " " + mc_text
    sources = ", ".join(str(r) for r in res.roots) if res.roots else str(res.root)
    blocks: list[Block] = [
        Heading(1, f"dualarm report: {res.root.resolve().name}"),
        Para(
            f"Built {now} by dualarm {_version()} from {sources} — {len(runs)} run(s), {len(runs) - n_fail} ok, "
            f"{n_fail} failed. This report reads only what the runs wrote (their Parquet files and embedded "
            "configs); nothing was simulated again."
        ),
        Heading(2, "What agrees with the paper and what does not"),
        Para(text),
    ]
    failed = ordered_runs(res)
    failed = failed[failed["status"] != "ok"]
    missing = missing_cells(res) if cells else []
    if n_fail or missing or res.problems:
        blocks.append(Heading(2, "Failed, missing and skipped runs"))
        items = [f"failed: {r['run_dir']} — {r['reason']}" for _, r in failed.iterrows()]
        items += [f"missing from the paper grid: {m}" for m in missing]
        items += list(res.problems)
        blocks.append(Bullets(items))

    blocks.append(Heading(2, "1. Table 2 rebuilt"))
    if cells:
        blocks += [
            Para(
                "ISE of the joint-angle error of arm i, joint j (the paper's θ_ij), in 10⁻³ rad²·s: ours (mean over "
                "the n runs of a cell) beside the paper's values exactly as printed (— marks a gap). The magnitudes "
                "cannot match: the paper's values reach 7366.5×10⁻³ rad²·s, unreachable for a model that tracks to "
                "millimetres (MODEL §9 item 8). Compare orderings and SMC/PD ratios, not absolute values."
            ),
            Para(
                "The paper's noise row is labelled σ = 0.1 (its text says σ² = 0.005, σ ≈ 0.07 rad); it is shown "
                "beside each of our noise levels: encoder (σ = 1e-4 rad, where the comparison is made, MODEL §9 "
                "item 7), "
                "gaussian_paper (σ ≈ 0.07 rad) and gaussian_sigma01 (σ = 0.1 rad), as far as they were run. At the "
                "paper's own noise levels the object is expected to be dropped; such a cell shows the drop time "
                "instead of numbers. Our SMC row is the paper's SMC (switching sign); smc_sat and smc_tanh rows, "
                "where present, have no paper counterpart."
            ),
            TableBlock(t2),
            Para("Source of the paper's values: " + " ".join(paper_notes())),
            Heading(3, "SMC/PD ratio per joint (below 1: SMC has the lower ISE)"),
            TableBlock(ratio_table(comps)),
            Bullets([verdict(c) for c in comps]),
        ]
    else:
        blocks.append(Para("No run in this folder belongs to a scenario of the paper's Table 2."))

    blocks += mc_blocks
    blocks += [Heading(2, "2. Every metric, per run"), TableBlock(metrics_table(res))]
    ok = runs[runs["status"] == "ok"]
    marginal = ok[ok["mu_req_max"].astype(float) > 1]
    if len(marginal):
        blocks.append(
            Para(
                f"μ_req max > 1 in {len(marginal)} of {len(ok)} run(s) that held the object: the grasp needs a "
                "friction coefficient above 1. A 5 N squeeze on a 1 kg object needs μ ≈ 1, a marginal grip "
                "(MODEL §3, §10). Failed runs show μ_req = ∞ where the normal force reached zero."
            )
        )
    blocks.append(
        Para(
            "EE: end-effector position error; squeeze: the mean normal force (F1 + F2)/2 against the desired one; "
            "'after dist.': from the disturbance on (— when there is none); chattering: total variation of the "
            "torques per second; effort: ∫‖τ‖² dt."
        )
    )

    blocks.append(Heading(2, "3. Figures"))
    if figs:
        blocks += [FigureBlock(f.path, f.title, f.caption) for f in figs]
    else:
        blocks.append(Para("No run in this folder wrote a time series, so there is nothing to draw."))

    blocks.append(Heading(2, "4. Provenance"))
    blocks.append(
        Para(
            f"Report built {now} with dualarm {_version()}. Every run, its choices, config hash, the dualarm "
            "version that wrote it and its command; the full config of each distinct hash follows."
        )
    )
    blocks += _provenance(res)
    return blocks, numbers, {"montecarlo_summary.csv": mc_summary, "montecarlo_paired.csv": mc_paired}


def build_report(results_dir: str | Path | Sequence[str | Path], out_dir: str | Path | None = None) -> Path:
    """Build ``report.md``, ``report.html``, ``table2.csv`` and the figures of a results folder.

    With several seeds per cell also ``montecarlo_summary.csv`` and
    ``montecarlo_paired.csv`` (the statistics at full precision, unscaled units).

    Parameters
    ----------
    results_dir : path or sequence of path
        A study, a sweep or a single run folder (searched recursively for runs, per-run
        or batched); several folders are merged, each run counted once.
    out_dir : path, optional
        Where to write; ``results_dir`` (the first one) by default. Figures go to
        ``<out_dir>/report_figures``.

    Returns
    -------
    pathlib.Path
        The path of ``report.md``.

    Raises
    ------
    ReportError
        If the folder does not exist or holds no readable dualarm run.
    """
    res = load(results_dir)
    out = Path(out_dir) if out_dir is not None else res.root
    out.mkdir(parents=True, exist_ok=True)
    fig_dir = out / FIG_DIR
    if fig_dir.is_dir():
        for old in fig_dir.glob("*.png"):  # figures of an earlier report; only ours live here
            old.unlink()
    blocks, numbers, extra = _document(res, out, fig_dir)
    md = out / "report.md"
    md.write_text(to_markdown(blocks, out), encoding="utf-8")
    (out / "report.html").write_text(to_html(blocks, f"dualarm report: {res.root.resolve().name}"), encoding="utf-8")
    numbers.to_csv(out / "table2.csv", index=False)
    for name, df in extra.items():
        if df.empty:
            (out / name).unlink(missing_ok=True)  # from an earlier report of this folder
        else:
            df.to_csv(out / name, index=False)
    return md


def main(argv: Sequence[str] | None = None) -> int:
    """``dualarm-report RESULTS_DIR [MORE_DIRS ...] [--out OUT_DIR]``: exit 0 on success, 2 on an unusable folder."""
    parser = argparse.ArgumentParser(
        prog="dualarm-report",
        description="Build report.md and report.html (Table 2 beside the paper, metrics, figures) from a results "
        "folder: a study, a sweep or one run.",
    )
    parser.add_argument(
        "results_dir", metavar="RESULTS_DIR", nargs="+",
        help="folder written by dualarm runs (per-run or batched); several folders are merged, each run counted once",
    )  # fmt: skip
    parser.add_argument("--out", default=None, help="output folder (default: the first RESULTS_DIR)")
    args = parser.parse_args(argv)
    dirs = args.results_dir[0] if len(args.results_dir) == 1 else args.results_dir
    try:
        path = build_report(dirs, args.out)
    except ReportError as exc:
        print(f"dualarm-report: error: {exc}", file=sys.stderr)
        return 2
    print(f"report written: {path} (and {path.with_suffix('.html').name})")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
