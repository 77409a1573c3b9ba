"""Every figure of a report, rendered and measured: nothing covers data, nothing runs together, it fits a paper.

Three small studies are simulated (0.5 s runs) and reported: one of the paper's scenarios (SMC and PD,
the payload step, the paper's noise, seeds of encoder noise, a sweep of smc_sat's boundary layer),
one the paper never ran (computed torque, super-twisting and smc_sat on the square under encoder noise,
over seeds), and an object-level one (the adaptive and the fixed squeeze under a 10 N payload step).
Every figure the reports draw is kept (:func:`dualarm.report.figures.capture`) and checked
from matplotlib's own extents, in display coordinates after a draw:

- no two texts overlap (tick labels, axis labels, titles, panel letters, legends, offset texts), and
  every text lies inside the figure;
- no legend box covers plotted data: the vertices of every line, every bar, the points of every
  collection (error bars, shaded spans) inside an axes;
- no axes lies over another (an inset would hide the data below it); panels of a row whose y axis is
  labelled once share one y scale;
- every panel has its letter; every text is at least 7 pt; every figure is one column (3.5 in) or
  two (7.16 in) wide, and its PDF and SVG lie beside its PNG;
- labels are words: no ``group=option`` and no block name of the study in any text.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.collections import Collection
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.patches import Rectangle
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from dualarm import Config
from dualarm.engine import run_configs
from dualarm.report import build_report
from dualarm.report.figures import COLUMN, PAGE, capture, style

DURATION = 0.5  # [s] long enough for the payload step (at 0.25 s) and a drop at the paper's noise
PAD = 0.5  # [px] two boxes that only touch do not overlap: text extents are rounded to the pixel


def _cfg(path="circle", controller="smc", disturbance="none", noise="ideal", seed=0, **ctrl) -> Config:
    kinds = {"smc": dict(kind="smc", name="smc", switching="sign"), "pd": dict(kind="pd", name="pd"),
             "smc_sat": dict(kind="smc", name="smc_sat", switching="sat"), "ctc": dict(kind="ctc", name="ctc"),
             "sta": dict(kind="sta", name="sta"),
             "object_impedance": dict(kind="object_impedance", name="object_impedance"),
             "object_impedance_adaptive": dict(kind="object_impedance", name="object_impedance_adaptive",
                                               squeeze="adaptive")}  # fmt: skip
    noises = {"ideal": dict(name="ideal"), "encoder": dict(name="encoder", sigma=1e-4, velocity="filtered_difference"),
              "gaussian_paper": dict(name="gaussian_paper", sigma=0.07, velocity="filtered_difference")}  # fmt: skip
    weight = {"payload_step": 1.0, "payload_step_10N": 10.0}.get(disturbance)
    dist = (dict(kind="payload_step", payload_step_weight=weight, payload_step_time=0.25) if weight
            else dict(name="none"))  # fmt: skip
    return Config().replace(path=dict(name=path, kind=path), controller={**kinds[controller], **ctrl},
                            disturbance=dist, sensor=noises[noise], sim=dict(duration=DURATION, seed=seed))  # fmt: skip


def _study(root: Path, specs: list[tuple[str, dict]]) -> None:
    configs = [_cfg(**sp) for _, sp in specs]
    names = [",".join(f"{k}={v}" for k, v in sp.items()) or "default" for _, sp in specs]
    run_configs(configs, root, names=names, scenarios=[block for block, _ in specs])


@pytest.fixture(scope="module")
def drawn(tmp_path_factory) -> dict[str, tuple[list[Figure], list[str]]]:
    """The figures of both reports, with the block names of each study."""
    out = {}
    base = tmp_path_factory.mktemp("figs")
    paper = []
    for c in ("smc", "pd"):
        paper += [("nominal", dict(path=p, controller=c)) for p in ("circle", "square")]
        paper += [("payload_step", dict(controller=c, disturbance="payload_step"))]
        paper += [("paper_noise", dict(controller=c, noise="gaussian_paper"))]
        paper += [("seeds_circle", dict(controller=c, noise="encoder", seed=s)) for s in (0, 1, 2)]
    paper += [("chattering_eps", dict(controller="smc_sat", eps=e)) for e in (0.02, 0.05, 0.2)]
    other = [("seeds_square_ctc_sta", dict(path="square", controller=c, noise="encoder", seed=s))
             for c in ("ctc", "sta", "smc_sat") for s in (0, 1, 2)]  # fmt: skip
    squeeze = [("squeeze_with_load", dict(controller=c, disturbance="payload_step_10N", noise="encoder"))
               for c in ("object_impedance_adaptive", "object_impedance")]  # fmt: skip
    for name, specs in (("paper_table2", paper), ("own_study", other), ("object_level", squeeze)):
        root = base / name
        _study(root, specs)
        with capture() as figs:
            build_report(root)
        out[name] = (list(figs), sorted({b for b, _ in specs}))
    return out


def _renderer(fig: Figure):
    """Draw the figure on the Agg canvas, in the report's style (ticks are made as it draws), and give its renderer."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    with style():
        canvas.draw()
    return canvas.get_renderer()


def _texts(fig: Figure, renderer) -> list[tuple[str, Bbox, Text]]:
    """Every visible, non-empty text of the figure with its extent; a legend counts as one box."""
    out: list[tuple[str, Bbox, Text]] = []

    def add(kind: str, t: Text) -> None:
        if t.get_visible() and t.get_text().strip():
            out.append((kind, t.get_window_extent(renderer), t))

    for t in fig.texts:
        add("figure text", t)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for title in (ax.title, ax._left_title, ax._right_title):
            add("title", title)
        axes3d = hasattr(ax, "zaxis")
        for axis in (ax.xaxis, ax.yaxis, *((ax.zaxis,) if axes3d else ())):
            add(f"{axis.axis_name} label", axis.label)
            add(f"{axis.axis_name} offset", axis.offsetText)
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks():
                loc = tick.get_loc()
                if lo - 1e-12 * abs(hi - lo) <= loc <= hi + 1e-12 * abs(hi - lo):
                    add(f"{axis.axis_name} tick", tick.label1)
        for t in ax.texts:
            add("axes text", t)
    return out


def _legends(fig: Figure) -> list[Legend]:
    return [lg for lg in [*fig.legends, *(ax.get_legend() for ax in fig.axes)] if lg is not None]


def _overlap(a: Bbox, b: Bbox) -> bool:
    return a.x0 + PAD < b.x1 and b.x0 + PAD < a.x1 and a.y0 + PAD < b.y1 and b.y0 + PAD < a.y1


def _data_points(ax: Axes) -> np.ndarray:
    """Display coordinates of what an axes plots: line vertices, bar corners, collection paths; inside the axes."""
    pts = []
    for line in ax.get_lines():
        if line.get_visible() and len(line.get_xydata()):
            pts.append(line.get_transform().transform(line.get_xydata()))
    for patch in ax.patches:
        if isinstance(patch, Rectangle) and patch.get_visible():
            pts.append(patch.get_transform().transform(patch.get_path().vertices))
    for coll in ax.collections:
        if not isinstance(coll, Collection) or not coll.get_visible():
            continue
        trans = coll.get_transform()
        for path in coll.get_paths():
            if len(path.vertices):
                pts.append(trans.transform(path.vertices))
        offsets = coll.get_offsets()
        if len(offsets):
            pts.append(coll.get_offset_transform().transform(offsets))
    if not pts:
        return np.zeros((0, 2))
    xy = np.concatenate(pts)
    box = ax.get_window_extent()
    inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
    return xy[inside & np.isfinite(xy).all(axis=1)]


def problems(fig: Figure, names: list[str] = ()) -> list[str]:
    """What a reader would trip over in one figure (empty: nothing)."""
    renderer = _renderer(fig)
    found = []
    width = fig.get_size_inches()[0]
    if not (np.isclose(width, COLUMN) or np.isclose(width, PAGE)):
        found.append(f"width {width:.2f} in: neither one column ({COLUMN} in) nor two ({PAGE} in)")
    canvas = fig.bbox
    texts = _texts(fig, renderer)
    legends = _legends(fig)
    boxes = texts + [("legend", lg.get_window_extent(renderer), lg) for lg in legends]
    for kind, box, t in boxes:
        if box.x0 < canvas.x0 - 1 or box.y0 < canvas.y0 - 1 or box.x1 > canvas.x1 + 1 or box.y1 > canvas.y1 + 1:
            found.append(f"{kind} {_label(t)!r} runs off the figure")
    for i, (ka, a, ta) in enumerate(boxes):
        for kb, b, tb in boxes[i + 1 :]:
            if _overlap(a, b):
                found.append(f"{ka} {_label(ta)!r} overlaps {kb} {_label(tb)!r}")
    for _, _, t in texts:
        if t.get_fontsize() < 7 - 1e-9:
            found.append(f"{_label(t)!r} is {t.get_fontsize():g} pt, under 7 pt")
    for lg in legends:
        for txt in lg.get_texts():
            if txt.get_fontsize() < 7 - 1e-9:
                found.append(f"legend entry {txt.get_text()!r} is {txt.get_fontsize():g} pt, under 7 pt")
        box = lg.get_window_extent(renderer)
        for ax in fig.axes:
            xy = _data_points(ax)
            inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
            if inside.any():
                found.append(f"a legend covers {int(inside.sum())} plotted points of {_label(ax.title) or 'an axes'!r}")
    visible = [ax for ax in fig.axes if ax.get_visible()]
    for i, a in enumerate(visible):
        for b in visible[i + 1 :]:
            if _overlap(a.get_window_extent(), b.get_window_extent()):
                found.append(f"axes {_title(a)!r} lies over axes {_title(b)!r}")
        if not re.match(r"^\([a-z]\)", _title(a)):
            found.append(f"a panel without its letter: {_title(a)!r}")
    rows: dict[tuple[float, float], list[Axes]] = {}
    for ax in visible:
        if not hasattr(ax, "zaxis") and ax.get_yscale() == "linear":
            box = ax.get_position()
            rows.setdefault((round(box.y0, 3), round(box.y1, 3)), []).append(ax)
    for row in rows.values():
        labelled = [ax for ax in row if ax.get_ylabel()]
        if len(row) > 1 and len(labelled) < len(row):
            limits = {tuple(np.round(ax.get_ylim(), 12)) for ax in row}
            if len(limits) > 1:
                found.append(f"a row of {len(row)} panels under one y label on {len(limits)} y scales")
    words = (
        " ".join(t.get_text() for _, _, t in texts)
        + " "
        + " ".join(txt.get_text() for lg in legends for txt in lg.get_texts())
    )
    for hit in sorted(set(re.findall(r"\b[a-z_]+=[\w.]+", words))):
        found.append(f"an option written as a command line's {hit!r}")
    for name in names:
        if "_" in name and name in words:
            found.append(f"the study's block name {name!r} in a label")
    return found


def _label(artist) -> str:
    if isinstance(artist, Legend):
        return "legend: " + ", ".join(t.get_text() for t in artist.get_texts())[:60]
    if isinstance(artist, Text):
        return artist.get_text()[:60]
    return str(artist)[:60]


def _title(ax: Axes) -> str:
    return ax._left_title.get_text() or ax.title.get_text()


@pytest.mark.parametrize("study", ["paper_table2", "own_study", "object_level"])
def test_no_figure_covers_its_data_or_runs_its_texts_together(drawn, study):
    figs, names = drawn[study]
    assert len(figs) >= (10 if study == "paper_table2" else 3 if study == "own_study" else 1)  # all kept
    if study == "object_level":  # the squeeze rising with the load is among them
        assert any(_title(fig.axes[0]).startswith("(a) the load") for fig in figs)
    found = {}
    for fig in figs:
        got = problems(fig, names)
        if got:
            found[fig._suptitle.get_text() if fig._suptitle else _title(fig.axes[0])] = got
    assert not found, found


def test_the_checks_catch_a_legend_over_data_texts_together_and_a_command_line_label():
    """The same checks on a figure made wrong on purpose: each kind of fault is found."""
    fig = Figure(figsize=(PAGE, 2.5))
    left, right = fig.subplots(1, 2)
    t = np.linspace(0, 1, 200)
    left.plot(t, t, label="path=circle · controller=pd")
    left.legend(loc="upper left")  # over the line's start
    left.set_title("(a)", loc="left")
    right.set_title("no letter here")
    right.set_xticks(np.linspace(0, 1, 40))  # forty tick labels in one panel: they run together
    right.set_ylim(0, 5)
    left.set_ylabel("error [mrad]")  # one label for two panels on different scales
    found = " | ".join(problems(fig, ["seeds_circle"]))
    assert "a legend covers" in found
    assert re.search(r"x tick '[\d.]+' overlaps x tick", found)
    assert "a panel without its letter: 'no letter here'" in found
    assert "an option written as a command line's 'path=circle'" in found
    assert "y scales" in found


def test_every_figure_has_its_pdf_and_svg_beside_its_png(tmp_path):
    root = tmp_path / "one"
    _study(root, [("nominal", dict(controller=c)) for c in ("smc", "pd")])
    build_report(root)
    folder = root / "report" / "figures"
    pngs = sorted(folder.glob("*.png"))
    assert pngs
    for png in pngs:
        for fmt in ("pdf", "svg"):
            other = png.with_suffix(f".{fmt}")
            assert other.is_file() and other.stat().st_size > 1000, other
        assert png.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"
        assert b"<svg" in png.with_suffix(".svg").read_bytes()[:2000]
