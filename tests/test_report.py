"""The report step: Table 2 rebuilt from written runs, the paper's values, figures, errors.

A small fixture study is simulated once (0.5 s runs) and written by the engine
(:func:`dualarm.engine.run_configs`); the report must then rebuild everything from those files.
"""

from __future__ import annotations

import csv
import math
import re
import shutil
import struct
import subprocess
import sys
from importlib import resources
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest

import dualarm
from dualarm import Config
from dualarm.cli.report import main
from dualarm.engine import run_configs
from dualarm.report import build_report
from dualarm.report.summary import shifted_copies
from dualarm.report.tables import paper_table2, sig
from dualarm.schema import JOINTS
from dualarm.sim.metrics import ise
from dualarm.store import read_metrics, read_timeseries

DURATION = 0.5  # [s] long enough for transients, a payload step and a drop at the paper's noise
STEP_TIME = 0.25  # [s] payload step inside the short run

CONTROLLERS = {
    "smc": dict(kind="smc", name="smc", switching="sign"),
    "pd": dict(kind="pd", name="pd"),
    "smc_sat": dict(kind="smc", name="smc_sat", switching="sat"),
    "ctc": dict(kind="ctc", name="ctc"),
    "sta": dict(kind="sta", name="sta"),
}
NOISES = {
    "ideal": dict(name="ideal"),
    "encoder": dict(name="encoder", sigma=1e-4, velocity="filtered_difference"),
    "gaussian_paper": dict(name="gaussian_paper", sigma=0.07, velocity="filtered_difference"),
}


def make_config(path="circle", controller="smc", disturbance="none", noise="ideal", seed=0, **ctrl) -> Config:
    """One short run's configuration."""
    c = {**CONTROLLERS[controller], **ctrl}
    dist = (
        dict(kind="payload_step", payload_step_weight=1.0, payload_step_time=STEP_TIME)
        if disturbance == "payload_step"
        else dict(name="none")
    )
    return Config().replace(
        path=dict(name=path, kind=path),
        controller=c,
        disturbance=dist,
        sensor=NOISES[noise],
        sim=dict(duration=DURATION, seed=seed),
    )


def run_name(path="circle", controller="smc", disturbance="none", noise="ideal", seed=0, **ctrl) -> str:
    return f"{path},{controller},{disturbance},{noise},seed={seed}" + "".join(f",{k}={v}" for k, v in ctrl.items())


def make_runs(study: Path, specs: list[dict]) -> None:
    """Simulate the runs and write them into ``study`` through the engine."""
    run_configs([make_config(**sp) for sp in specs], study, names=[run_name(**sp) for sp in specs])


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    """A small paper-grid sweep: 4 scenarios x SMC, PD; 2 seeds under encoder noise; one dropped run; an eps sweep."""
    root = tmp_path_factory.mktemp("results") / "paper_table2"
    specs = []
    for ctrl in ("smc", "pd"):
        specs += [dict(path="circle", controller=ctrl), dict(path="square", controller=ctrl)]
        specs += [dict(path="circle", controller=ctrl, disturbance="payload_step")]
        specs += [dict(path="circle", controller=ctrl, noise="encoder", seed=seed) for seed in (0, 1)]
    specs.append(dict(path="circle", controller="pd", noise="gaussian_paper"))  # PD drops the object within ~10 ms
    specs += [dict(path="circle", controller="smc_sat", eps=eps) for eps in (0.02, 0.05, 0.2)]
    make_runs(root, specs)
    build_report(root)
    return root


REPORT = "report"  # <study>/report/: report.md, report.html, table2.csv, figures/


def md_tables(text: str, bold: bool = False) -> list[list[list[str]]]:
    """Every Markdown table of a document, as rows of cells (header first, separator dropped).

    A marked cell (``**x**``) reads as its text, or with ``bold`` as ``("x", True)``.
    """
    tables, current = [], []
    for line in text.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
            marked = [len(c) > 4 and c.startswith("**") and c.endswith("**") for c in cells]
            cells = [c[2:-2] if m else c for c, m in zip(cells, marked, strict=True)]
            if bold:
                cells = list(zip(cells, marked, strict=True))
            if not all(set(c) <= {"-"} for c in line.strip().strip("|").split("|")):
                current.append(cells)
        elif current:
            tables.append(current)
            current = []
    if current:
        tables.append(current)
    return tables


def table2_of(report: Path) -> list[dict[str, str]]:
    rows = md_tables(report.read_text(encoding="utf-8"))
    t2 = next(t for t in rows if t[0][:3] == ["Scenario", "Controller", "n"])
    return [dict(zip(t2[0], r, strict=True)) for r in t2[1:]]


def test_table2_rows_and_columns(sweep):
    rows = table2_of(sweep / REPORT / "report.md")
    header = list(rows[0])
    thetas = [f"θ{j}" for j in JOINTS]
    # ours beside the paper's for each joint, in one notation: positional decimals (the paper's, as printed;
    # ours to 3 significant digits)
    assert header == ["Scenario", "Controller", "n"] + [f"{t} {who}" for t in thetas for who in ("ours", "paper")]
    for r in rows:
        for k in [k for k in r if k.startswith("θ")]:
            ok = r[k] in ("—", "") or "dropped" in r[k] or re.fullmatch(r"\d+(\.\d+)?", r[k])
            assert ok and "e" not in r[k].replace("dropped", ""), (k, r[k])
            if k.endswith("ours") and re.fullmatch(r"\d+(\.\d+)?", r[k]):
                assert len(r[k].replace(".", "").lstrip("0")) <= 3, (k, r[k])  # 3 significant digits
    csv = pd.read_csv(sweep / REPORT / "table2.csv")
    assert "ise11 [rad^2 s]" in csv.columns and "paper theta11 [1e-3 rad^2 s]" in csv.columns  # units in the header
    got = [(r["Scenario"], r["Controller"], r["n"]) for r in rows]
    expected = [
        ("circle, nominal", "smc", "1"),
        ("circle, nominal", "pd", "1"),
        ("circle, nominal", "smc_sat (eps=0.02)", "1"),
        ("circle, nominal", "smc_sat (eps=0.05)", "1"),
        ("circle, nominal", "smc_sat (eps=0.2)", "1"),
        ("square, nominal", "smc", "1"),
        ("square, nominal", "pd", "1"),
        ("circle + payload step (1 N)", "smc", "1"),
        ("circle + payload step (1 N)", "pd", "1"),
        ("circle + noise encoder (σ = 0.0001 rad, filtered rate)", "smc", "2"),
        ("circle + noise encoder (σ = 0.0001 rad, filtered rate)", "pd", "2"),
        ("circle + noise gaussian_paper (σ = 0.07 rad, filtered rate)", "pd", "1"),
    ]
    assert got == expected
    # Every paper-grid cell was run: nothing is reported missing.
    assert "missing from the paper grid" not in (sweep / REPORT / "report.md").read_text(encoding="utf-8")


def _recomputed(sweep: Path, run_dirs: list[str]) -> np.ndarray:
    """Mean ISE per joint over runs, recomputed from their time series alone [rad^2 s]."""
    vals = []
    for d in run_dirs:
        df, _ = read_timeseries(sweep / d)
        t = df["t"].to_numpy()
        vals.append([ise(t, df[f"e{j}"].to_numpy()) for j in JOINTS])
    return np.mean(vals, axis=0)


def test_ise_equals_recomputed_from_timeseries(sweep):
    metrics, _ = read_metrics(sweep)
    metrics["eps"] = metrics["controller.eps"]
    numbers = pd.read_csv(sweep / REPORT / "table2.csv", keep_default_na=False, na_values=[""])
    md = {(r["Scenario"], r["Controller"]): r for r in table2_of(sweep / REPORT / "report.md")}
    checked = 0
    for _, row in numbers[numbers["status"] == "ok"].iterrows():
        label, variant = row["scenario"], row["variant"] if isinstance(row["variant"], str) else ""
        sel = metrics[
            (metrics["controller"] == row["controller"])
            & (metrics["path"] == ("square" if label.startswith("square") else "circle"))
            & (metrics["disturbance"] == ("payload_step" if "payload" in label else "none"))
            & (metrics["sensor"] == ("encoder" if "encoder" in label else "ideal"))
        ]
        if variant:
            sel = sel[np.isclose(sel["eps"], float(variant.split("=")[1]), rtol=1e-9)]
        assert len(sel) == row["n"] and (sel["status"] == "ok").all()
        expect = _recomputed(sweep, list(sel["run_dir"]))
        got = row[[f"ise{j} [rad^2 s]" for j in JOINTS]].to_numpy(dtype=float)
        # Same trapezoid sums over the same stored float64 samples: only the order of the
        # mean's additions can differ, a few ulp.
        np.testing.assert_allclose(got, expect, rtol=1e-12, atol=0)
        name = row["controller"] + (f" ({variant})" if variant else "")
        shown = np.array([float(md[(label, name)][f"θ{j} ours"]) for j in JOINTS])
        # The Markdown shows 3 significant digits: half a unit in the 3rd digit is at most 0.5 %.
        np.testing.assert_allclose(shown, 1e3 * expect, rtol=5e-3)
        checked += 1
    assert checked == 11  # every ok cell of the fixture (12 cells, one dropped)


def test_paper_values_shown_unchanged(sweep):
    text = resources.files("dualarm").joinpath("data", "paper_table2.csv").read_text(encoding="utf-8")
    body = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    printed = {(r["scenario"], r["controller"]): r for r in csv.DictReader(body)}
    assert len(printed) == 8
    assert printed[("square", "PD")]["theta22"] == ""  # the paper's gap is kept in the data file
    to_paper = {
        "circle, nominal": "circle",
        "square, nominal": "square",
        "circle + payload step (1 N)": "mass_disturbance_1N",
    }
    seen = 0
    for r in table2_of(sweep / REPORT / "report.md"):
        ctrl = {"smc": "SMC", "pd": "PD"}.get(r["Controller"])
        key = to_paper.get(r["Scenario"], "noise_sigma_0.1" if "noise" in r["Scenario"] else None)
        if ctrl is None:
            assert all(r[f"θ{j} paper"] == "—" for j in JOINTS)  # smc_sat has no paper row
            continue
        for j in JOINTS:
            want = printed[(key, ctrl)][f"theta{j}"]
            if not want:
                assert r[f"θ{j} paper"] == "—", (key, ctrl, j)  # the paper's gap stays a gap
                continue
            # shown to 3 significant digits: within half a unit of the 3rd digit of the printed value
            assert float(r[f"θ{j} paper"]) == pytest.approx(float(want), rel=5e-3), (key, ctrl, j)
        seen += 1
    assert seen == 9  # 4 scenarios x SMC, PD, plus PD at the paper noise level


def test_ratio_and_verdict_follow_the_numbers(sweep):
    text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    ratios = next(t for t in md_tables(text) if t[0][0] == "Scenario" and t[0][1] == "θ11 ours")
    rows = {r[0]: r for r in ratios[1:]}
    numbers = pd.read_csv(sweep / REPORT / "table2.csv")
    smc = numbers[(numbers["scenario"] == "circle, nominal") & (numbers["controller"] == "smc")].iloc[0]
    pd_ = numbers[(numbers["scenario"] == "circle, nominal") & (numbers["controller"] == "pd")].iloc[0]
    ratio = np.array([smc[f"ise{j} [rad^2 s]"] / pd_[f"ise{j} [rad^2 s]"] for j in JOINTS])
    shown = np.array([float(x) for x in rows["circle, nominal"][1:7]])
    np.testing.assert_allclose(shown, ratio, rtol=5e-3)  # 3 significant digits shown
    # Paper ratio of circle theta12: 0.053 / 0.0005 = 106, printed with 3 digits.
    assert rows["circle, nominal"][8] == "106"
    wins = int((ratio < 1).sum())
    line = next(ln for ln in text.splitlines() if ln.startswith("- circle, nominal: "))
    assert f"lower ISE on {wins} of 6 joints" in line
    assert "the paper's own values: SMC lower on 4 of 6 joints" in line  # 1.6<21.18, 0.053>0.0005, 0.782>0.001, ...


def test_failed_run_shown_as_dropped(sweep):
    metrics, _ = read_metrics(sweep)
    failed = metrics[metrics["status"] != "ok"]
    assert list(failed["sensor"]) == ["gaussian_paper"] and list(failed["controller"]) == ["pd"]
    t_fail = float(failed["fail_time"].iloc[0])
    assert 0 < t_fail < DURATION
    row = next(r for r in table2_of(sweep / REPORT / "report.md") if "gaussian_paper" in r["Scenario"])
    assert row["θ11 ours"] == f"dropped at t = {sig(t_fail, 5)} s"
    text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    assert f"failed: {failed['run_dir'].iloc[0]}" in text
    per_run = next(t for t in md_tables(text) if t[0][0] == "Run")
    statuses = [r[1] for r in per_run[1:]]
    assert sum(s.startswith(("failed: object dropped", "failed: object slipped")) for s in statuses) == 1
    assert len(per_run) - 1 == len(metrics)  # every run has a row, the failed one included
    assert "lost the object" in text.split("## Table 2 rebuilt")[0]  # the summary says so
    html = (sweep / REPORT / "report.html").read_text(encoding="utf-8")
    assert f'<td class="dropped">dropped at t = {sig(t_fail, 5)} s</td>' in html


def test_figures_are_valid_pngs(sweep):
    figdir = sweep / REPORT / "figures"
    names = {p.stem for p in figdir.glob("*.png")}
    expected = {
        "paths_circle",
        "paths_square",
        "errors_circle",
        "errors_square",
        "forces_circle",
        "forces_payload_step",
        "noise_encoder",
        "noise_gaussian_paper",
        "sweep_controller_eps",
        "forces_square",
        "control_circle",  # torques and sliding variables with the switching zoom
        "ise_bars",  # ISE per joint beside the paper's, log scale
        "overlay_ee_error",  # SMC and PD on one shared scale
        "square_corners",  # the square's corners shaded (paper fig. 9)
        "paths_3d_circle",  # the paths in 3D and from the side
    }
    assert expected <= names
    # every figure's caption links its PDF and SVG, beside its PNG
    md_text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    for caption in (ln for ln in md_text.splitlines() if ln.startswith("*") and "Runs:" in ln):
        pdf, svg = re.findall(r"\[PDF\]\((figures/[^)]+)\) \[SVG\]\((figures/[^)]+)\)", caption)[0]
        assert (sweep / REPORT / pdf).is_file() and (sweep / REPORT / svg).is_file()
    for png in figdir.glob("*.png"):
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000  # a plot with axes and lines; an empty canvas is ~2-5 kB
        width, height = struct.unpack(">II", data[16:24])  # IHDR
        img = mpimg.imread(png)
        assert img.shape[:2] == (height, width)
        assert width >= 400 and height >= 300
        assert img[..., :3].std() > 0.01  # not a blank image
    md = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    html = (sweep / REPORT / "report.html").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)", md)
    assert len(links) == len(names) and all((sweep / REPORT / link).exists() for link in links)
    assert html.count("data:image/png;base64,") == len(links)  # self-contained: every figure embedded


def test_provenance(sweep):
    text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    metrics, _ = read_metrics(sweep)
    for _, r in metrics.iterrows():
        assert r["run_dir"] in text  # its folder
        assert str(r["config_hash"]) in text
    assert f"dualarm {dualarm.__version__}" in text
    assert re.search(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2} UTC", text)


def test_the_model_the_report_cites_is_beside_it(sweep):
    """'MODEL §n' in the text refers to docs/model.md: a copy goes into the report, linked from both renderings."""
    from dualarm.locations import MODEL_DOC

    copy = sweep / REPORT / "model.md"
    assert copy.read_text(encoding="utf-8") == MODEL_DOC.read_text(encoding="utf-8")
    assert "## 3. The object and the grasp" in copy.read_text(encoding="utf-8")  # the sections the report cites
    assert "[model.md](model.md)" in (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    assert '<a href="model.md">model.md</a>' in (sweep / REPORT / "report.html").read_text(encoding="utf-8")


def test_missing_and_skipped_are_listed(sweep, tmp_path):
    part = tmp_path / "paper_table2"
    shutil.copytree(sweep, part, symlinks=True)
    import pyarrow.parquet as pq

    from dualarm.store import write_table_atomic

    table = pq.read_table(part / "metrics.parquet").to_pandas()
    gone = run_name(path="square", controller="pd")
    write_table_atomic(table[table["run_dir"] != gone], part / "metrics.parquet")  # that run's row lost
    (part / ".parts").mkdir(exist_ok=True)
    (part / ".parts" / "garbage.parquet").write_bytes(b"not parquet at all")
    broken = part / run_name(path="square", controller="smc")
    (broken / "timeseries.parquet").write_bytes(b"truncated")  # its row stays readable
    assert main([str(part)]) == 0
    text = (part / REPORT / "report.md").read_text(encoding="utf-8")
    assert f"skipped the time series of paper_table2/{broken.name}" in text or f"{broken.name}" in text
    assert not (part / REPORT / "figures" / "paths_square.png").exists()  # nothing left to draw for the square
    assert "missing from the paper grid: path=square, disturbance=none, sensor=ideal, controller=pd" in text
    row = next(
        r for r in table2_of(part / REPORT / "report.md")
        if r["Scenario"] == "square, nominal" and r["Controller"] == "pd"
    )  # fmt: skip
    assert row["n"] == "0" and row["θ11 ours"] == "missing (not run)"
    assert row["θ11 paper"] == "2280" and row["θ22 paper"] == "—"  # the paper's values, as printed, and gap shown
    assert "skipped" in text and "garbage" in text
    # The run whose row was lost still has its folder: listed as an interrupted run.
    assert "interrupted" in text and gone in text


def test_single_run_folder(tmp_path):
    make_runs(tmp_path / "one", [dict(path="circle", controller="smc", noise="encoder")])
    md = build_report(tmp_path / "one")
    assert md == tmp_path / "one" / REPORT / "report.md" and md.with_suffix(".html").exists()
    rows = table2_of(md)
    assert [(r["Scenario"], r["Controller"]) for r in rows] == [
        ("circle + noise encoder (σ = 0.0001 rad, filtered rate)", "smc")
    ]
    assert (tmp_path / "one" / REPORT / "figures" / "noise_encoder.png").exists()


@pytest.mark.parametrize("kind", ["empty", "foreign", "absent"])
def test_unusable_folder_is_a_clear_error(tmp_path, capsys, kind):
    folder = tmp_path / "results"
    if kind != "absent":
        folder.mkdir()
    if kind == "foreign":
        pd.DataFrame({"a": [1, 2]}).to_parquet(folder / "metrics.parquet")
        (folder / "notes.txt").write_text("hello")
    code = main([str(folder)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert str(folder) in err
    expect = {"empty": "no dualarm runs", "foreign": "not a dualarm metrics table", "absent": "no such folder"}[kind]
    assert expect in err


def test_shifted_copy_detector():
    found = {(c, b, a) for c, b, a, _, _ in shifted_copies(paper_table2())}
    # Paper Table 2: SMC noise row = SMC mass row shifted left (0.0656, 0.86, 1.1, 0.0797, 1.2).
    assert ("SMC", "noise_sigma_0.1", "mass_disturbance_1N") in found
    cols = [f"theta{j}" for j in JOINTS]
    rng = np.random.default_rng(0)
    fake = pd.DataFrame(
        [["a", "X", *[str(v) for v in rng.uniform(1, 2, 6)]], ["b", "X", *[str(v) for v in rng.uniform(3, 4, 6)]]],
        columns=["scenario", "controller", *cols],
    )
    assert shifted_copies(fake) == []  # disjoint value ranges: no row can repeat the other
    fake.loc[1, cols[:5]] = fake.loc[0, cols[1:]].to_numpy()
    assert [(b, a) for _, b, a, _, _ in shifted_copies(fake)] == [("b", "a")]


def test_sig_is_positional():
    assert sig(3.2158e-4) == "0.000322"
    assert sig(1937.96) == "1940"
    assert sig(3.114e-10) == "3.11e-10"  # tiny ISE values in scientific notation
    assert sig(1.0e-6) == "1e-6" and sig(1.04e-6) == "1.04e-6"  # no dangling point ("1.e-6")
    assert sig(math.nan) == "—"
    from dualarm.report.tables import sci

    assert [sci(5e-4), sci(21.18), sci(3.2158e-4), sci(7366.5)] == ["5e-4", "2.12e+1", "3.22e-4", "7.37e+3"]


def test_hydra_callback_builds_the_report_in_the_study_folder(sweep, tmp_path):
    """The runs live in <out_root>/<study>; hydra.sweep.dir holds only Hydra's logs."""
    from omegaconf import OmegaConf

    from dualarm.cli.callbacks import ReportCallback

    study = tmp_path / "out" / "mystudy"
    logs = study / ".hydra-logs" / "multirun_x"
    logs.mkdir(parents=True)
    make_runs(study, [dict(path="circle", controller="pd")])
    cfg = OmegaConf.create(
        {"out_root": str(tmp_path / "out"), "study": "mystudy", "hydra": {"sweep": {"dir": str(logs)}}}
    )
    ReportCallback().on_multirun_end(cfg)
    assert (study / REPORT / "report.md").exists() and not (logs / REPORT).exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    ReportCallback().on_multirun_end(OmegaConf.create({"hydra": {"sweep": {"dir": str(empty)}}}))  # warns only
    assert not (empty / REPORT).exists()


def test_unit_readings_follow_from_the_table(sweep):
    """The 'which unit' table recomputed from table2.csv alone: the deg^2 s reading's median and share."""
    from dualarm.report.units import DEG2

    text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    table = next(t for t in md_tables(text) if t[0][0] == "Reading of the paper's unit")
    shown = {r[0]: r for r in table[1:]}
    numbers = pd.read_csv(sweep / REPORT / "table2.csv", keep_default_na=False, na_values=[""])
    # the rows with a paper counterpart: both controllers' cells of the paper's scenarios, not the
    # encoder-noise run (not the paper's noise level), not the smc_sat variants (no paper row)
    keep = numbers[(numbers["status"] == "ok") & numbers["controller"].isin(["smc", "pd"])
                   & ~numbers["scenario"].str.contains("encoder")]  # fmt: skip
    d = []
    for _, r in keep.iterrows():
        for j in JOINTS:
            p, o = r[f"paper theta{j} [1e-3 rad^2 s]"], r[f"ise{j} [rad^2 s]"]
            if np.isfinite(p) and p > 0:
                d.append(np.log10(p * 1e-3 / (o * DEG2)))
    assert int(shown["deg² s"][1]) == len(d) > 0
    assert float(shown["deg² s"][2]) == pytest.approx(np.median(d), abs=0.006)  # shown to 2 decimals
    assert shown["deg² s"][4] == f"{np.mean(np.abs(np.array(d)) <= 1):.0%}"
    printed = float(shown["rad² s as printed"][2])
    assert printed == pytest.approx(float(shown["deg² s"][2]) + np.log10(DEG2), abs=0.011)  # one factor apart


def test_a_sweep_changes_one_thing_at_a_time():
    """sensor=encoder changes the velocity estimator as well as sigma: the lines of a sigma sweep are split by it."""
    from types import SimpleNamespace

    from dualarm.report.figures import series_columns
    from dualarm.report.load import CHOICES

    rows = []
    for sigma, velocity, noise in ((0.0, "ideal", "none"), (1e-4, "filtered_difference", "encoder"),
                                   (1e-3, "filtered_difference", "encoder")):  # fmt: skip
        rows.append({**{c: "x" for c in CHOICES}, "noise": noise, "cfg.sensor.sigma": sigma,
                     "cfg.sensor.velocity": velocity, "cfg.sensor.name": noise})  # fmt: skip
    res = SimpleNamespace(runs=pd.DataFrame(rows))
    assert "cfg.sensor.velocity" in series_columns(res, "cfg.sensor.sigma", [])
    res.runs["cfg.sensor.velocity"] = "filtered_difference"  # nothing else changes: one line
    assert series_columns(res, "cfg.sensor.sigma", []) == []


def test_the_report_package_imports_light():
    """``dualarm-report --help`` answers at once: the package loads no pandas, scipy or matplotlib until a report
    is built (checked by what is imported, not by a timing)."""
    code = (
        "import sys, dualarm.report, dualarm.cli.report; "
        "print(sorted(m for m in ('pandas', 'scipy', 'matplotlib', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr


def test_the_corner_shading_finds_the_four_arcs_of_the_square():
    """``_on_arc`` flags the steps where the object's reference runs on a rounded corner: every flagged point lies
    on one of the four arcs (0.03 m from its centre, to 0.5 mm: the finite differences at the arc's ends), and
    there are four such stretches in the lap."""
    from dualarm import Config, simulate
    from dualarm.report.figures import _on_arc

    cfg = Config().replace(path="square")
    df = simulate(cfg).to_pandas()
    arc = _on_arc(df)
    p = df[["obj_x_ref", "obj_y_ref"]].to_numpy()[arc]
    c = np.array(cfg.path.center[:2])
    off = 0.5 * cfg.path.side - cfg.path.corner_radius
    centres = np.array([c + (sx * off, sy * off) for sx in (-1, 1) for sy in (-1, 1)])
    dist = np.min(np.linalg.norm(p[:, None, :] - centres[None], axis=2), axis=1)
    np.testing.assert_allclose(dist, cfg.path.corner_radius, atol=5e-4)
    assert int(np.sum(np.diff(arc.astype(int)) == 1)) == 4


def test_an_output_folder_that_cannot_be_written_is_one_line_before_reading(sweep, tmp_path, capsys):
    """--out that is a file, under /proc, or a name too long: status 2 and one line, no report."""
    (tmp_path / "a-file").write_text("")
    for out in (tmp_path / "a-file", Path("/proc/dualarm-report"), tmp_path / ("x" * 300)):
        code = main([str(sweep), "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "--out: cannot write to" in err, (out, err)
    assert not (tmp_path / "report").exists()


def test_a_folder_with_no_study_below_it_is_searched_in_bounded_time(tmp_path, capsys):
    """/proc (and any folder) is searched without following links, entering hidden folders, leaving
    its file system or going deeper than STUDY_DEPTH: one line, status 2, in seconds."""
    import time as _time

    from dualarm.store.table import STUDY_DEPTH, study_dirs

    t0 = _time.monotonic()
    code = main(["/proc"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "no dualarm runs" in err, err
    assert _time.monotonic() - t0 < 60  # the search is bounded; a walk of all of /proc's tasks is not
    # A study deeper than STUDY_DEPTH, one behind a link (a loop), one in a hidden folder: none found.
    deep = tmp_path.joinpath(*[f"d{k}" for k in range(STUDY_DEPTH + 1)])
    deep.mkdir(parents=True)
    (deep / "metrics.parquet").write_bytes(b"")
    (tmp_path / "loop").symlink_to(tmp_path, target_is_directory=True)
    (tmp_path / ".hidden" / "s").mkdir(parents=True)
    (tmp_path / ".hidden" / "s" / "metrics.parquet").write_bytes(b"")
    (tmp_path / "a" / "s").mkdir(parents=True)
    (tmp_path / "a" / "s" / "metrics.parquet").write_bytes(b"")
    assert study_dirs(tmp_path) == [tmp_path / "a" / "s"]


HOSTILE = [
    "<script>alert(1)</script>",
    '<img src=x onerror="alert(2)">',
    "[click](javascript:alert(3))",
    "![tracker](http://example.invalid/t.png)",
    "`code` **bold** | a cell | ~~struck~~ &amp;",
    "# a heading\n- a list\n<iframe src=x>",
]


def test_someone_elses_results_folder_cannot_inject_markup_or_paths(sweep, tmp_path):
    """A table edited by someone else: markup in every text column reaches report.md escaped and
    report.html as text; a row whose run_dir leaves the study, and a run folder that is a symbolic
    link, are skipped and said to be, never read."""
    import random

    import pyarrow as pa
    import pyarrow.parquet as pq

    study = tmp_path / "study"
    shutil.copytree(sweep, study, symlinks=True)
    shutil.rmtree(study / REPORT, ignore_errors=True)
    for old in study.glob(".report-*"):
        shutil.rmtree(old)
    table = pq.read_table(study / "metrics.parquet")
    rng = random.Random(11)
    n = table.num_rows
    for column in ("command", "reason", "scenario", "controller", "path", "version"):
        values = [rng.choice(HOSTILE) if column in ("command", "reason", "version") or k % 3 == 0 else v
                  for k, v in enumerate(table.column(column).to_pylist())]  # fmt: skip
        table = table.set_column(table.column_names.index(column), column, pa.array(values))
    # one row names a folder outside the study, where a readable time series waits
    dirs = table.column("run_dir").to_pylist()
    outside, linked = rng.sample([k for k, d in enumerate(dirs) if d], 2)
    secret = tmp_path / "secret"
    shutil.copytree(study / dirs[outside], secret)
    dirs[outside] = "../../secret"
    table = table.set_column(table.column_names.index("run_dir"), "run_dir", pa.array(dirs))
    pq.write_table(table, study / "metrics.parquet")
    # one run folder replaced by a link to a copy of itself elsewhere (the very file its row records)
    copy = tmp_path / "elsewhere"
    shutil.copytree(study / dirs[linked], copy)
    shutil.rmtree(study / dirs[linked])
    (study / dirs[linked]).symlink_to(copy, target_is_directory=True)

    problems: list[str] = []
    md_path = build_report(study, problems=problems)
    md, page = md_path.read_text(encoding="utf-8"), md_path.with_suffix(".html").read_text(encoding="utf-8")
    for tag in ("<script", "<img src=x", "<iframe"):  # (the report's own figures are <img src="data:...">)
        assert tag not in page and tag not in md.replace(f"\\{tag}", ""), tag  # only as escaped text
    assert "](javascript:" not in md and "](http://example.invalid" not in md
    assert "\n# a heading" not in md and "\n- a list" not in md
    assert "&lt;script&gt;" in page  # shown, as text
    assert any("../../secret" in p and "not one folder inside the study" in p for p in problems), problems
    assert any(dirs[linked] in p and "symbolic link" in p for p in problems), problems
    assert n > 2


# ------------------------------------------------------------------ a study of the user's own


@pytest.fixture(scope="module")
def own(tmp_path_factory) -> Path:
    """A study the paper never ran: CTC, STA and smc_sat on the square under encoder noise, alone and under the
    payload step, three seeds each (common random numbers)."""
    root = tmp_path_factory.mktemp("own") / "my_comparison"
    specs = [dict(path="square", controller=c, noise="encoder", disturbance=d, seed=s)
             for c in ("ctc", "sta", "smc_sat") for d in ("none", "payload_step") for s in (0, 1, 2)]  # fmt: skip
    blocks = ["square_ctc_sta" if sp["disturbance"] == "none" else "square_ctc_sta_step" for sp in specs]
    run_configs([make_config(**sp) for sp in specs], root, names=[run_name(**sp) for sp in specs], scenarios=blocks)
    build_report(root)
    return root


def _headings(text: str) -> list[str]:
    return [ln[3:] for ln in text.splitlines() if ln.startswith("## ")]


def test_a_study_of_its_own_gets_its_own_report(own):
    """No paper's section where none of its scenarios ran; a summary of every controller, every pair compared,
    and a time-series figure with every controller."""
    text = (own / REPORT / "report.md").read_text(encoding="utf-8")
    heads = _headings(text)
    for paper in ("The paper's claims, judged", "What agrees with the paper and what does not", "Table 2 rebuilt"):
        assert paper not in heads, heads
    assert "0 of 0" not in text and "No run in this folder belongs" not in text
    assert heads[0] == "Summary: every controller in every condition"
    summary = next(t for t in md_tables(text) if t[0][:4] == ["Condition", "Controller", "Runs", "Lost"])
    assert "total ISE [rad²·s]" in summary[0] and "chattering [N·m/s]" in summary[0]  # units in the header
    assert {(r[0], r[1]) for r in summary[1:]} == {
        (cond, ctrl)
        for cond in ("square, encoder noise", "square, payload step, encoder noise")
        for ctrl in ("CTC", "STA", "SMC (sat)")
    }
    pairs = next(t for t in md_tables(text) if t[0][:4] == ["Condition", "A", "B", "Metric"])
    got = {(r[0], frozenset((r[1], r[2]))) for r in pairs[1:] if r[3] == "total ISE"}
    assert got == {(cond, frozenset(p)) for cond in ("square, encoder noise", "square, payload step, encoder noise")
                   for p in (("CTC", "STA"), ("CTC", "SMC (sat)"), ("STA", "SMC (sat)"))}  # fmt: skip
    # every controller drawn against t, one column each: the figure's caption names a run of each
    caption = next(ln for ln in text.splitlines() if ln.startswith("*Tracking error, square, encoder noise.*"))
    for ctrl in ("ctc", "sta", "smc_sat"):
        assert f"square,{ctrl},none,encoder," in caption, caption  # make_runs' run names


def _t_mean_ci(x: np.ndarray) -> tuple[float, float, float]:
    """Mean and two-sided 95 % Student-t interval, written out here."""
    from scipy import stats as sps

    m, half = float(np.mean(x)), float(sps.t.ppf(0.975, x.size - 1) * np.std(x, ddof=1) / math.sqrt(x.size))
    return m, m - half, m + half


def test_the_summary_and_the_comparison_follow_the_runs(own):
    """summary.csv's means and intervals, and comparison.csv's pairs, recomputed from the metrics rows; the
    disturbance's overshoot and settling only where there is a disturbance."""
    metrics, _ = read_metrics(own)
    metrics["ise_sum"] = metrics[[f"ise{j}" for j in JOINTS]].sum(axis=1)
    summary = pd.read_csv(own / REPORT / "summary.csv")
    labels = {"ctc": "CTC", "sta": "STA", "smc_sat": "SMC (sat)"}
    for (ctrl, dist), cell in metrics.groupby(["controller", "disturbance"]):
        cond = "square, payload step, encoder noise" if dist == "payload_step" else "square, encoder noise"
        row = summary[(summary["condition"] == cond) & (summary["entity"] == labels[ctrl])].iloc[0]
        assert row["n"] == 3 and row["n_lost"] == int((cell["status"] != "ok").sum())
        ok = cell[cell["status"] == "ok"]
        for metric in ("ise_sum", "chattering", "dist_overshoot_mm", "dist_settling_s"):
            values = ok[metric].to_numpy(float)
            if dist == "none" and metric.startswith("dist_"):
                assert np.isnan(values).all() and np.isnan(row[f"{metric}_mean"])  # no disturbance, no response
                continue
            m, lo, hi = _t_mean_ci(values)
            # read back from a CSV written at repr precision: only the order of the additions differs
            np.testing.assert_allclose([row[f"{metric}_mean"], row[f"{metric}_low"], row[f"{metric}_high"]],
                                       [m, lo, hi], rtol=1e-12)  # fmt: skip
    pairs = pd.read_csv(own / REPORT / "comparison.csv")
    assert set(pairs.loc[pairs["condition"] == "square, encoder noise", "metric"]) == {"ise_sum", "chattering"}
    stepped = pairs[pairs["condition"] == "square, payload step, encoder noise"]
    assert {"dist_overshoot_mm", "dist_settling_s"} <= set(stepped["metric"])
    r = stepped[(stepped["a_controller"] == "ctc") & (stepped["b_controller"] == "sta")
                & (stepped["metric"] == "dist_overshoot_mm")].iloc[0]  # fmt: skip
    step = metrics[metrics["disturbance"] == "payload_step"].pivot(index="seed", columns="controller",
                                                                    values="dist_overshoot_mm")  # fmt: skip
    d = (step["ctc"] - step["sta"]).to_numpy()
    assert r["n_pairs"] == 3 and r["win_frac"] == pytest.approx(np.mean(d < 0))
    np.testing.assert_allclose([r["mean_diff"], r["ci_low"], r["ci_high"]], list(_t_mean_ci(d)), rtol=1e-12)
    # the trade-off of tracking and chattering: one point per controller and condition
    text = (own / REPORT / "report.md").read_text(encoding="utf-8")
    assert "figures/tradeoff_ise_chattering.png" in text


def test_an_smc_pd_study_at_encoder_noise_claims_no_agreement_it_cannot_count(tmp_path):
    """The paper's noise row is not run at the encoder level: no 'agrees on 0 of 0 joints' sentence."""
    make_runs(tmp_path / "mc", [dict(controller=c, noise="encoder", seed=s) for c in ("smc", "pd") for s in (0, 1)])
    text = build_report(tmp_path / "mc").read_text(encoding="utf-8")
    assert "of 0 joints" not in text and "0 of 0" not in text


def test_the_scorecard_and_table_2_are_numbers_and_latex_tables(sweep):
    """scorecard.csv holds the interval's ends as numbers with their unit; table2.tex and scorecard.tex are
    booktabs tables whose rows match the report's."""
    card = pd.read_csv(sweep / REPORT / "scorecard.csv")
    assert {"ci_low", "ci_high", "ci_unit", "estimate_value", "estimate_unit", "effect_value", "effect_unit"} <= set(
        card.columns
    )
    assert card["ci_low"].dtype.kind == "f" and card["ci_high"].dtype.kind == "f"
    finite = card.dropna(subset=["ci_low", "ci_high"])
    assert len(finite) and (finite["ci_low"] <= finite["ci_high"]).all() and finite["ci_unit"].notna().all()
    text = (sweep / REPORT / "report.md").read_text(encoding="utf-8")
    for name, first in (("table2.tex", ["Scenario", "Controller", "n"]), ("scorecard.tex", ["Claim (the paper's)"])):
        tex = (sweep / REPORT / name).read_text(encoding="utf-8")
        md = next(t for t in md_tables(text) if t[0][: len(first)] == first)
        assert tex.count(r"\toprule") == tex.count(r"\midrule") == tex.count(r"\bottomrule") == 1
        body = tex.split(r"\midrule", 1)[1].split(r"\bottomrule", 1)[0].strip().splitlines()
        assert len(body) == len(md) - 1  # one LaTeX row per row of the report's table
        cols = len(md[0])
        for line in body:
            assert line.endswith(r"\\") and _cells(line) == cols, line
        plain = re.sub(r"\\[a-zA-Z]+|\\[_&%$#{}]|\$[^$]*\$", "", tex)  # commands, escapes and maths removed
        assert not re.search(r"[_&%#^~]", plain.replace("&", "")), name  # every special character escaped
        assert r"\begin{tabular}" in tex and tex.count("{") == tex.count("}")


def _cells(line: str) -> int:
    """Cells of a LaTeX table row: its unescaped & separators, plus one."""
    return len(re.findall(r"(?<!\\)&", line)) + 1


def test_table2_marks_the_better_controller_and_lists_other_objects_below(tmp_path):
    """The lower of SMC's and PD's ISE in bold per scenario and joint (ours from table2.csv, the paper's from its
    values), the other objects' rows below the paper's, and the magnitude gap stated once, in one way."""
    root = tmp_path / "paper_table2"
    cfgs, names = [], []
    for obj in ("default", "high_friction"):
        for path in ("circle", "square"):
            for ctrl in ("smc", "pd"):
                cfgs.append(make_config(path=path, controller=ctrl).replace(object=obj))
                names.append(f"{path},{ctrl},{obj}")
    run_configs(cfgs, root, names=names)
    build_report(root)
    text = (root / REPORT / "report.md").read_text(encoding="utf-8")
    table = next(t for t in md_tables(text, bold=True) if [c for c, _ in t[0][:3]] == ["Scenario", "Controller", "n"])
    header = [c for c, _ in table[0]]
    rows = [dict(zip(header, r, strict=True)) for r in table[1:]]
    rows = [r for r in rows if r["n"][0] != "0"]  # the paper's grid cells this study did not run: "missing"
    scenarios = [r["Scenario"][0] for r in rows]
    first_other = next(i for i, sc in enumerate(scenarios) if "(object" in sc)
    assert all("(object" not in sc for sc in scenarios[:first_other])
    assert all("(object" in sc for sc in scenarios[first_other:])  # the other object below, in rows of its own
    numbers = pd.read_csv(root / REPORT / "table2.csv", keep_default_na=False, na_values=[""])
    for sc in dict.fromkeys(scenarios):
        smc, pd_ = (next(r for r in rows if r["Scenario"][0] == sc and r["Controller"][0] == c) for c in ("smc", "pd"))
        ns, npd = (numbers[(numbers["scenario"] == sc) & (numbers["controller"] == c)].iloc[0] for c in ("smc", "pd"))
        for j in JOINTS:
            ours_smc_lower = ns[f"ise{j} [rad^2 s]"] < npd[f"ise{j} [rad^2 s]"]
            assert smc[f"θ{j} ours"][1] == ours_smc_lower and pd_[f"θ{j} ours"][1] == (not ours_smc_lower), (sc, j)
            ps, pp = ns[f"paper theta{j} [1e-3 rad^2 s]"], npd[f"paper theta{j} [1e-3 rad^2 s]"]
            if np.isfinite(ps) and np.isfinite(pp):
                assert smc[f"θ{j} paper"][1] == (ps < pp) and pd_[f"θ{j} paper"][1] == (pp < ps), (sc, j)
            else:
                assert not smc[f"θ{j} paper"][1] and not pd_[f"θ{j} paper"][1]  # a gap: nothing to compare
    # the magnitude gap: once, as the median of log10(paper / ours), nowhere else in other words
    assert len(re.findall(r"sit [+-]?\d+(\.\d+)? decades", text)) == 1
    assert "orders of magnitude" not in text and "three to four decades" not in text


def test_the_page_has_contents_a_viewport_and_closed_long_parts(sweep):
    """report.html: a viewport for phones, a table of contents whose links all land, the per-run table and the
    provenance closed (their full content in runs.csv and provenance.json beside the report)."""
    html = (sweep / REPORT / "report.html").read_text(encoding="utf-8")
    assert '<meta name="viewport" content="width=device-width, initial-scale=1">' in html
    ids = set(re.findall(r'<h[1-6] id="([^"]+)"', html))
    toc = re.search(r'<nav class="toc">(.*?)</nav>', html, re.S).group(1)
    links = re.findall(r'href="#([^"]+)"', toc)
    assert len(links) == html.count("<h2 ") and set(links) <= ids
    for part in ("The table of the", "Every run and its config"):
        i = html.index(f"<summary>{part}")
        assert html[:i].rstrip().endswith("<details>")  # closed: no 'open' attribute
    metrics, _ = read_metrics(sweep)
    runs = pd.read_csv(sweep / REPORT / "runs.csv")
    assert sorted(runs["run_dir"]) == sorted(metrics["run_dir"])  # one row per run
    assert {"ise11", "chattering", "status"} <= set(runs.columns)
    import json

    prov = json.loads((sweep / REPORT / "provenance.json").read_text(encoding="utf-8"))
    assert len(prov["runs"]) == len(metrics) and set(prov["configs"]) == set(metrics["config_hash"])


def test_a_claim_that_fails_is_marked():
    from dualarm.report.render import TableBlock, to_html
    from dualarm.report.scorecard import Claim, table

    card = [Claim("holds here", "circle", 30, "", "", "", 1e-9, 1, verdict="holds"),
            Claim("fails here", "circle", 5, "", "", "", 1e-3, -1, verdict="fails")]  # fmt: skip
    t = table(card)
    assert t.row_class == {1: "fail"} and t.rows[1][-1] == "✗ fails"
    html = to_html([TableBlock(t)], "x")
    assert '<tr class="fail"><td>fails here</td>' in html and "<tr><td>holds here</td>" in html


def test_the_report_command_says_what_it_is_doing(sweep, tmp_path, capsys):
    """A progress line per part of the report, on stderr, before the 'report written' line."""
    copy = tmp_path / "paper_table2"
    shutil.copytree(sweep, copy, symlinks=True)
    assert main([str(copy)]) == 0
    out = capsys.readouterr()
    lines = [ln for ln in out.err.splitlines() if ln.startswith("dualarm-report: ")]
    metrics, _ = read_metrics(copy)
    assert lines[0] == f"dualarm-report: read {len(metrics)} run(s) from {copy}"
    for part in ("figures of", "summary, comparisons and the paper's claims", "the per-run table and the provenance",
                 "writing report.md"):  # fmt: skip
        assert any(part in ln for ln in lines), (part, lines)
    assert out.out.startswith("report written: ")


def test_a_large_study_is_summarised_by_kind(sweep, tmp_path, monkeypatch):
    """Above LISTED_RUNS runs the page has a row per kind of run (its seeds), each metric the median over the
    kind's runs that held the object, and the provenance a row per config; runs.csv and provenance.json still
    have every run. The fixture's 2-seed encoder-noise cells stand for a large study (LISTED_RUNS lowered)."""
    import json

    from dualarm.report import build as build_module
    from dualarm.report.load import load
    from dualarm.report.tables import metrics_kinds, ordered_runs, sig

    monkeypatch.setattr(build_module, "LISTED_RUNS", 3)
    copy = tmp_path / "paper_table2"
    shutil.copytree(sweep, copy, symlinks=True)
    build_report(copy)
    md = (copy / REPORT / "report.md").read_text(encoding="utf-8")
    metrics, _ = read_metrics(copy)
    assert "by kind" in md and "Runs (seeds)" in md and "Run folders" in md
    assert f"seed {metrics['seed'].max()}" not in md  # no run is listed by its seed
    assert len(pd.read_csv(copy / REPORT / "runs.csv")) == len(metrics)
    prov = json.loads((copy / REPORT / "provenance.json").read_text(encoding="utf-8"))
    assert len(prov["runs"]) == len(metrics) and set(prov["configs"]) == set(metrics["config_hash"])
    res = load(copy)
    table = metrics_kinds(res)
    noise = [r for r in table.rows if "sensor=encoder" in r[0] and "· pd" in r[0]]
    assert len(noise) == 1 and noise[0][0].endswith("(2 seeds)") and noise[0][1] == "all 2 ok"
    runs = ordered_runs(res)
    cell = runs[(runs["sensor"] == "encoder") & (runs["controller"] == "pd")]
    assert noise[0][7] == sig(float(cell["chattering"].astype(float).median()))  # the median of its two seeds
    dropped = [r for r in table.rows if "gaussian_paper" in r[0]]
    assert dropped[0][1] == "0 of 1 ok" and dropped[0][-1] == "1 of 1"  # a lost run is counted, not hidden
