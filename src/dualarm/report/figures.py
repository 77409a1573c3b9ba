"""The report's figures (matplotlib, Agg canvas): a PNG for the page, a PDF and an SVG beside it for a paper.

Figures are built as :class:`matplotlib.figure.Figure` objects, not through pyplot: they
render headless and never change the user's matplotlib backend.

**Style** (:func:`style`, :data:`STYLE`): every figure is drawn at the width of one column of a
two-column paper (:data:`COLUMN`, 3.5 in) or of the whole page (:data:`PAGE`, 7.16 in), the
widths of IEEE's templates, with labels and titles at 8 pt and ticks and legends at 7 pt at
that width, so that the PDF goes into a paper at 100 %. The PDF embeds its fonts as TrueType
and the SVG keeps its text as text, so that both stay editable. Every panel has a letter
((a), (b) ...) at the start of its title. Legends sit above the panels, outside them, so that
they cover no data; the panels of a row that show the same quantity share their y scale. The
layout is fixed in inches (:func:`_grid`), not computed per figure.

Labels are words (:mod:`dualarm.report.labels`): ``SMC (sign)``, ``circle, payload step``.

Each function draws from the runs' time series or metrics only and returns the
:class:`Figure` it wrote, or None when the folder holds nothing to draw. Which run stands
for a cell of runs: its lowest seed.
"""

from __future__ import annotations

import contextlib
import functools
import math
import numbers
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure as MplFigure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from dualarm.report.labels import CONDITION, ENTITY, controller_label, group_runs, key_label, value_text
from dualarm.report.load import CFG, CHOICES, Results
from dualarm.report.tables import ISE_COLS, Cell, controller_order, sig

COLUMN = 3.5  # [in] one column of a two-column paper (IEEE)
PAGE = 7.16  # [in] both columns
PNG_DPI = 150  # the page's PNG: a PAGE-wide figure is 1074 px, sharp at the page's width
FORMATS = ("png", "pdf", "svg")
#: Font sizes [pt] at the figure's own width: labels and titles, and ticks and legends.
LABEL_PT = 8.0
SMALL_PT = 7.0
STYLE = {
    "font.size": LABEL_PT,
    "axes.titlesize": LABEL_PT,
    "axes.labelsize": LABEL_PT,
    "xtick.labelsize": SMALL_PT,
    "ytick.labelsize": SMALL_PT,
    "legend.fontsize": SMALL_PT,
    "legend.title_fontsize": SMALL_PT,
    "figure.titlesize": LABEL_PT,
    "lines.linewidth": 0.8,
    "axes.linewidth": 0.6,
    "grid.linewidth": 0.4,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "axes.titlepad": 3.0,
    "axes.labelpad": 2.0,
    "legend.frameon": False,
    "legend.handlelength": 1.6,
    "legend.columnspacing": 1.2,
    "pdf.fonttype": 42,  # TrueType in the PDF: its text can be edited and searched
    "svg.fonttype": "none",  # text stays text in the SVG
    # tick labels are the values themselves, never an offset or a multiplier written above the axes (where
    # the panel's letter is): positional from 1e-5 to 1e6, an exponent in each label beyond
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-5, 6),
}
ARM_COLORS = {1: "black", 2: "tab:gray"}
ARM_STYLES = {1: "-", 2: "--"}
JOINT_COLORS = ["tab:blue", "tab:orange", "tab:green"]
LOST = dict(color="tab:red", ls=":", lw=1.0)  # the line that marks where a run lost the object
CONTROLLER_COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink",
                     "tab:olive", "tab:cyan", "tab:gray"]  # fmt: skip
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<", ">", "*", "h", "p"]
LETTERS = "abcdefghijklmnopqrstuvwxyz"


@dataclass
class Figure:
    """A figure the report shows: its PNG (``path``), with the PDF and SVG beside it."""

    path: Path
    title: str
    caption: str
    formats: list[Path] = field(default_factory=list)


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The report's figure style (:data:`STYLE`), for drawing and saving (matplotlib reads it as it draws).

    Its text is set in :func:`paper_font` where it can be made, DejaVu Sans otherwise (and for
    any character the subset lacks).
    """
    import matplotlib as mpl

    family = paper_font()
    with mpl.rc_context({**STYLE, "font.family": [family, "DejaVu Sans"] if family else ["DejaVu Sans"]}):
        yield


#: The characters of :func:`paper_font`: Latin with its accents, Greek, punctuation, super- and subscripts,
#: arrows and the mathematical operators (the report writes θ_ij, σ, μ, λ, ε, −, ×, ², ⁻³, ·, …, ≤).
FONT_RANGES = ((0x20, 0x7F), (0xA0, 0x180), (0x370, 0x400), (0x2000, 0x20A0), (0x2190, 0x2300))
FONT_FAMILY = "dualarm DejaVu Sans"


@functools.cache
def paper_font() -> str | None:
    """A subset of matplotlib's DejaVu Sans with :data:`FONT_RANGES` only, registered as :data:`FONT_FAMILY`.

    Every PDF embeds its fonts as TrueType (``pdf.fonttype`` 42: editable text, and what
    publishers ask for, not Type 3), and matplotlib subsets the font for each file with
    fontTools; from DejaVu Sans's 750 kB, with its tables of OpenType layout, that subsetting was
    most of a figure's PDF. From this 120 kB subset (made once per process, in a temporary
    folder) it costs a fraction. The glyphs and their metrics are DejaVu Sans's; its layout
    tables, which matplotlib does not use, are left out, and the family is renamed, as the
    font's licence asks of a modified copy. None if it cannot be made (DejaVu Sans is used).
    """
    try:
        import atexit
        import shutil
        import tempfile

        from fontTools import subset
        from matplotlib import font_manager

        source = font_manager.findfont("DejaVu Sans", fallback_to_default=False)
        options = subset.Options()
        options.layout_features = []
        options.drop_tables += ["GSUB", "GPOS", "GDEF", "FFTM"]
        options.name_IDs = ["*"]
        options.notdef_outline = True
        options.glyph_names = True
        font = subset.load_font(source, options)
        subsetter = subset.Subsetter(options)
        subsetter.populate(unicodes=[c for lo, hi in FONT_RANGES for c in range(lo, hi)])
        subsetter.subset(font)
        for record in font["name"].names:
            if record.nameID in (1, 4, 16):
                record.string = FONT_FAMILY
            elif record.nameID == 6:
                record.string = FONT_FAMILY.replace(" ", "")
        folder = tempfile.mkdtemp(prefix="dualarm-font-")
        atexit.register(shutil.rmtree, folder, True)
        path = f"{folder}/dualarm-dejavu-sans.ttf"
        font.save(path)
        font_manager.fontManager.addfont(path)
        return FONT_FAMILY
    except Exception:  # no fontTools, no DejaVu Sans: the default font, subset per file as before
        return None


_captured: list[MplFigure] | None = None


@contextlib.contextmanager
def capture() -> Iterator[list[MplFigure]]:
    """Keep every figure :func:`_save` writes in the list yielded (to inspect what was drawn)."""
    global _captured
    before, _captured = _captured, []
    try:
        yield _captured
    finally:
        _captured = before


def _figure(width: float, height: float) -> MplFigure:
    """A figure on matplotlib's Agg canvas, without pyplot, ``width`` x ``height`` [in]."""
    return MplFigure(figsize=(width, height))


def _grid(
    fig: MplFigure,
    nrows: int,
    ncols: int,
    *,
    left: float = 0.62,
    right: float = 0.1,
    bottom: float = 0.42,
    top: float = 0.45,
    wspace: float = 0.3,
    hspace: float = 0.42,
    **kw: Any,
) -> np.ndarray:
    """Panels in a fixed layout: margins and gaps in inches (room for tick labels, axis labels, titles)."""
    w, h = fig.get_size_inches()
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    aw = (w - left - right - (ncols - 1) * wspace) / ncols
    ah = (h - top - bottom - (nrows - 1) * hspace) / nrows
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        wspace=wspace / aw, hspace=hspace / ah)  # fmt: skip
    for ax in axes.flat:
        ax.xaxis.set_major_locator(MaxNLocator(5))
        if ax.get_yscale() == "linear":
            ax.yaxis.set_major_locator(MaxNLocator(5))
    return axes


def _letter(ax: Axes, k: int, title: str = "") -> None:
    """Panel ``k``'s letter, with its title: ``(a) SMC (sign)``.

    Placed at the top of the axes (``y=1``) rather than above whatever sticks out of it: the
    panels have no ticks on top, and matplotlib's search for that position costs a fifth of a
    figure's drawing.
    """
    ax.set_title(f"({LETTERS[k]}) {title}".rstrip(), loc="left", y=1.0)


def _letters(axes: Sequence[Axes], titles: Sequence[str] = ()) -> None:
    for k, ax in enumerate(axes):
        _letter(ax, k, titles[k] if k < len(titles) else "")


def _legend_above(fig: MplFigure, handles: list[Any], labels: list[str], ncol: int | None = None) -> None:
    """One legend for the figure, above its panels (the top margin holds it)."""
    if not handles:
        return
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0), ncol=ncol or len(handles),
               borderaxespad=0.2)  # fmt: skip


def _legend_rows(n: int, ncol: int) -> float:
    """The height [in] a legend of ``n`` entries in ``ncol`` columns takes above the panels."""
    return 0.17 * math.ceil(n / max(1, ncol)) + 0.05


def _legend_columns(labels: Sequence[str], width: float) -> int:
    """How many legend columns of these labels fit across ``width`` [in] at :data:`SMALL_PT`.

    An entry takes its handle and gap (0.45 in) and its text, about 0.55 em a character.
    """
    entry = 0.45 + 0.55 * SMALL_PT / 72 * max((len(t) for t in labels), default=1)
    return max(1, min(len(labels), int((width - 0.2) // entry)))


def _save(fig: MplFigure, path: Path) -> list[Path]:
    """Write ``path`` (PNG) and the PDF and SVG beside it; returns the three paths."""
    path.parent.mkdir(parents=True, exist_ok=True)
    out = [path.with_suffix(f".{fmt}") for fmt in FORMATS]
    for target in out:
        fig.savefig(target, dpi=PNG_DPI, metadata=None if target.suffix == ".png" else {"Creator": "dualarm"})
    if _captured is not None:
        _captured.append(fig)
    return out


def _done(fig: MplFigure, path: Path, title: str, caption: str) -> Figure:
    return Figure(path, title, caption, _save(fig, path))


#: [1/in] The resolution a time series is drawn at: two points (the smallest and the largest sample) per
#: 1/300 in of the figure's width, a print's resolution, so that the drawing is the data's envelope where
#: there are more samples than that (a 5 s run has 5001), and every sample where there are fewer.
ENVELOPE_PER_IN = 300


def _envelope(t: np.ndarray, y: np.ndarray, width_in: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples that draw ``y(t)`` at :data:`ENVELOPE_PER_IN` across ``width_in`` inches: in each bin of
    time its smallest and its largest sample, in time order, and the series' first and last (all of them when
    there are fewer than three a bin)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    bins = max(1, int(width_in * ENVELOPE_PER_IN))
    if t.size <= 3 * bins or not np.isfinite(y).all():
        return t, y
    edges = np.linspace(0, t.size, bins + 1).astype(int)
    keep = np.zeros(t.size, dtype=bool)
    starts, ends = edges[:-1], edges[1:]
    keep[[0, -1]] = True
    lo = np.minimum.reduceat(y, starts)
    hi = np.maximum.reduceat(y, starts)
    idx = np.arange(t.size)
    for extreme in (lo, hi):  # the first sample of each bin that takes its extreme
        hit = y == np.repeat(extreme, ends - starts)
        first = np.minimum.reduceat(np.where(hit, idx, t.size), starts)
        keep[first[first < t.size]] = True
    return t[keep], y[keep]


def _series(ax: Axes, t: np.ndarray, y: Any, **kw: Any) -> None:
    """Plot a time series on ``ax`` through :func:`_envelope` at the axes' width."""
    width = ax.get_position().width * ax.figure.get_size_inches()[0]
    ax.plot(*_envelope(t, np.asarray(y, dtype=float), width), **kw)


def _pick(cell: Cell) -> str:
    """The run_dir that stands for a cell: the lowest seed, then the first folder."""
    runs = cell.runs.sort_values(["seed", "run_dir"])
    return str(runs["run_dir"].iloc[0])


def _names(res: Results, run_dirs: list[str]) -> str:
    """The plotted runs by their folders, with their seeds (for the caption: where the data is)."""
    rows = res.runs.set_index("run_dir")
    return "; ".join(f"{d} (seed {rows.loc[d, 'seed']})" for d in run_dirs)


def _cells_with_ts(res: Results, cells: list[Cell], paper_row: str, label_prefix: str = "") -> list[Cell]:
    out = [
        c
        for c in cells
        if c.scenario.paper_row == paper_row
        and not c.variant
        and not c.missing
        and c.scenario.label.startswith(label_prefix)
        and "(object " not in c.scenario.label  # the paper's figures show the default object
        and res.has_timeseries(_pick(c))
    ]
    return sorted(out, key=lambda c: controller_order(c.controller))


def _ee_error_mm(df: pd.DataFrame, arm: int) -> np.ndarray:
    """End-effector position error of one arm against its command [mm], per control step."""
    d = df[[f"ee{arm}_{c}" for c in "xyz"]].to_numpy() - df[[f"ee{arm}_{c}_ref" for c in "xyz"]].to_numpy()
    return 1e3 * np.linalg.norm(d, axis=1)


def _fail_time(res: Results, run_dir: str) -> float:
    """When a run lost the object [s]; NaN for a run that held it."""
    row = res.runs[res.runs["run_dir"] == run_dir].iloc[0]
    return float(row["fail_time"]) if row["status"] != "ok" else math.nan


def _mark_failure(ax: Axes, t_fail: float) -> bool:
    """A dotted red line where the run lost the object (its legend entry is the figure's)."""
    if math.isnan(t_fail):
        return False
    ax.axvline(t_fail, **LOST)
    return True


def _lost_handle() -> tuple[Line2D, str]:
    return Line2D([], [], **LOST), "object lost"


def _joint_handles() -> tuple[list[Any], list[str]]:
    return [Line2D([], [], color=c) for c in JOINT_COLORS], [f"joint {j}" for j in (1, 2, 3)]


def _arm_handles() -> tuple[list[Any], list[str]]:
    return [Line2D([], [], color=ARM_COLORS[i], ls=ARM_STYLES[i]) for i in (1, 2)], ["arm 1", "arm 2"]


# ---------------------------------------------------------------------------------- the paper's figures


def paths_figure(res: Results, cells: list[Cell], path: str, out: Path, fig_no: str) -> Figure | None:
    """Desired and followed end-effector paths of both arms, top view (paper figs 3 and 6)."""
    chosen = _cells_with_ts(res, cells, path)[:4]
    if not chosen:
        return None
    n = len(chosen)
    width = COLUMN if n == 1 else PAGE
    fig = _figure(width, 2.9 if n <= 2 else 2.3)
    axes = _grid(fig, 1, n, top=0.55, wspace=0.55, left=0.6)[0]
    for ax, cell in zip(axes, chosen, strict=True):
        df = res.timeseries(_pick(cell))
        for i in (1, 2):
            ax.plot(df[f"ee{i}_x_ref"], df[f"ee{i}_y_ref"], ":", color="tab:blue", lw=1.2)
            ax.plot(df[f"ee{i}_x"], df[f"ee{i}_y"], color=ARM_COLORS[i], ls=ARM_STYLES[i])
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    _letters(axes, [controller_label(c.controller) for c in chosen])
    handles, labels = _arm_handles()
    _legend_above(fig, [Line2D([], [], ls=":", color="tab:blue", lw=1.2), *handles],
                  ["desired", "arm 1 followed", "arm 2 followed"])  # fmt: skip
    name = out / f"paths_{path}.png"
    runs = _names(res, [_pick(c) for c in chosen])
    return _done(
        fig,
        name,
        f"Desired and followed paths, {path} (paper fig. {fig_no})",
        "Top view of both end-effectors (x-y). Errors are a few millimetres at most, barely visible at this "
        f"scale: the error figures show them. Runs: {runs}.",
    )


def error_figure(res: Results, chosen: list[Cell], name: str, title: str, note: str, out: Path) -> Figure | None:
    """Joint errors of arm 1 and arm 2 [mrad] and end-effector errors [mm] against t, one column per cell.

    The panels of a row share their y scale, so that the controllers compare at a glance.
    """
    chosen = chosen[:4]
    if not chosen:
        return None
    items = [(_pick(c), controller_label(c.controller)) for c in chosen]
    return _errors(res, items, name, title, note, out)


def _errors(res: Results, items: list[tuple[str, str]], name: str, title: str, note: str, out: Path) -> Figure:
    """The error figure of runs (run_dir, column title): 3 rows, one column per run, rows on one y scale."""
    n = len(items)
    fig = _figure(COLUMN if n == 1 else PAGE, 5.2)
    axes = _grid(fig, 3, n, sharex="col", sharey="row", top=0.52, wspace=0.15, hspace=0.28)
    lost = False
    for col, (run_dir, _) in enumerate(items):
        df = res.timeseries(run_dir)
        t = df["t"].to_numpy()
        t_fail = _fail_time(res, run_dir)
        ms = len(t) > 1 and t[-1] < 0.1  # a run that lasted milliseconds (lost the object): its time in ms
        t, t_fail = (1e3 * t, 1e3 * t_fail) if ms else (t, t_fail)
        for arm in (1, 2):
            ax = axes[arm - 1, col]
            for j in (1, 2, 3):
                _series(ax, t, 1e3 * df[f"e{arm}{j}"], color=JOINT_COLORS[j - 1])
        for i in (1, 2):
            _series(axes[2, col], t, _ee_error_mm(df, i), color=ARM_COLORS[i], ls=ARM_STYLES[i])
        axes[2, col].set_xlabel("t [ms]" if ms else "t [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            lost |= _mark_failure(ax, t_fail)
    axes[0, 0].set_ylabel("arm 1 joint error [mrad]")
    axes[1, 0].set_ylabel("arm 2 joint error [mrad]")
    axes[2, 0].set_ylabel("end-effector error [mm]")
    _letters(list(axes.flat), [t for _, t in items])
    jh, jl = _joint_handles()
    ah, al = _arm_handles()
    handles, labels = [*jh, *ah], [*jl, *al]
    if lost:
        h, lb = _lost_handle()
        handles, labels = [*handles, h], [*labels, lb]
    _legend_above(fig, handles, labels)
    runs = _names(res, [d for d, _ in items])
    return _done(fig, out / f"{name}.png", title, f"{note} Runs: {runs}.")


def force_figure(
    res: Results, chosen: list[Cell], name: str, title: str, out: Path, mark_step: bool = False
) -> Figure | None:
    """Normal contact forces f1_n, f2_n against the desired squeeze (paper figs 10 and 11)."""
    chosen = chosen[:4]
    if not chosen:
        return None
    rows = 2 if mark_step else 1  # under the payload step the tangential (vertical) forces carry it
    n = len(chosen)
    fig = _figure(COLUMN if n == 1 else PAGE, 2.2 + 1.7 * (rows - 1))
    axes = _grid(fig, rows, n, sharey="row", sharex="col", top=0.5, wspace=0.15, hspace=0.3)
    notes = []
    lost = False
    for col, cell in enumerate(chosen):
        run_dir = _pick(cell)
        df = res.timeseries(run_dir)
        cfg = res.configs[run_dir]
        fd = float(cfg["object"]["squeeze_force"])
        ax = axes[0, col]
        _series(ax, df["t"], df["f1_n"], color=ARM_COLORS[1], ls=ARM_STYLES[1])
        _series(ax, df["t"], df["f2_n"], color=ARM_COLORS[2], ls=ARM_STYLES[2])
        ax.axhline(fd, color="tab:blue", ls=":", lw=1.2)
        panels = list(axes[:, col])
        if mark_step:
            ts = float(cfg["disturbance"]["payload_step_time"])
            w = float(cfg["disturbance"]["payload_step_weight"])
            notes.append(f"step of {sig(w)} N at t = {sig(ts)} s")
            tx = axes[1, col]
            _series(tx, df["t"], df["f1_tz"], color=ARM_COLORS[1], ls=ARM_STYLES[1])
            _series(tx, df["t"], df["f2_tz"], color=ARM_COLORS[2], ls=ARM_STYLES[2])
            for a in panels:
                a.axvline(ts, color="tab:purple", ls="-.", lw=1.0)
        for a in panels:
            a.grid(alpha=0.3)
            lost |= _mark_failure(a, _fail_time(res, run_dir))
        panels[-1].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("normal force [N]")
    if mark_step:
        axes[1, 0].set_ylabel("tangential force, z [N]")
    _letters(list(axes.flat), [controller_label(c.controller) for c in chosen])
    fd_all = {float(res.configs[_pick(c)]["object"]["squeeze_force"]) for c in chosen}
    handles = [Line2D([], [], color=ARM_COLORS[1], ls=ARM_STYLES[1]), Line2D([], [], color=ARM_COLORS[2],
               ls=ARM_STYLES[2]), Line2D([], [], color="tab:blue", ls=":", lw=1.2)]  # fmt: skip
    labels = ["contact 1 (arm 1)", "contact 2 (arm 2)", f"desired {'/'.join(sig(f) for f in sorted(fd_all))} N"]
    if mark_step:
        handles.append(Line2D([], [], color="tab:purple", ls="-.", lw=1.0))
        labels.append("payload step")
    if lost:
        h, lb = _lost_handle()
        handles, labels = [*handles, h], [*labels, lb]
    _legend_above(fig, handles, labels)
    runs = _names(res, [_pick(c) for c in chosen])
    extra = f" The {notes[0]} is marked." if notes else ""
    if mark_step:
        extra += (
            " Below, the vertical tangential forces: through friction the two contacts carry the object's weight "
            "together (9.81 N, then 10.81 N after the step); how they share it depends on their stick-slip history."
        )
    return _done(
        fig,
        out / f"{name}.png",
        title,
        "Each contact's force differs from the other by m_o a_x (MODEL §8), so F1 and F2 swing in opposite "
        f"directions around the mean squeeze.{extra} Runs: {runs}.",
    )


ZOOM = (2.0, 2.04)  # [s] the window of the switching panels: 40 control steps mid-lap


def control_figure(res: Results, chosen: list[Cell], out: Path) -> Figure | None:
    """Arm 1's torques, the same over :data:`ZOOM` (held at the control rate), and its sliding variables."""
    chosen = chosen[:4]
    if not chosen:
        return None
    n = len(chosen)
    frames = [res.timeseries(_pick(c)) for c in chosen]
    zoom = any(((df["t"] >= ZOOM[0]) & (df["t"] <= ZOOM[1])).any() for df in frames)  # runs that reach the window
    rows = [("tau1", "arm 1 torque [N·m]"), *([("zoom", "torque, zoomed [N·m]")] if zoom else []),
            ("s1", "sliding variable [rad/s]")]  # fmt: skip
    fig = _figure(COLUMN if n == 1 else PAGE, 0.52 + 1.63 * len(rows))
    axes = _grid(fig, len(rows), n, sharey="row", top=0.52, wspace=0.2, hspace=0.5)
    for col, df in enumerate(frames):
        t = df["t"].to_numpy()
        win = (t >= ZOOM[0]) & (t <= ZOOM[1])
        for row, (what, _) in enumerate(rows):
            ax = axes[row, col]
            for j in (1, 2, 3):
                if what != "zoom":
                    _series(ax, t, df[f"{what}{j}"], color=JOINT_COLORS[j - 1])
                elif win.any():  # a run that ended earlier (lost the object) has no zoom
                    ax.step(1e3 * (t[win] - ZOOM[0]), df[f"tau1{j}"].to_numpy()[win], where="post",
                            color=JOINT_COLORS[j - 1])  # fmt: skip
            ax.set_xlabel(f"t − {ZOOM[0]:g} s [ms]" if what == "zoom" else "t [s]")
            ax.grid(alpha=0.3)
    for row, (_, label) in enumerate(rows):
        axes[row, 0].set_ylabel(label)
    _letters(list(axes.flat), [controller_label(c.controller) for c in chosen])
    _legend_above(fig, *_joint_handles())
    chat = "; ".join(
        f"{controller_label(c.controller)} {sig(float(c.runs['chattering'].astype(float).mean()))} N·m/s"
        for c in chosen
    )
    return _done(
        fig,
        out / "control_circle.png",
        "Torques and sliding variables, circle",
        "Arm 1's joint torques (top), "
        + (
            f"the same over {1e3 * (ZOOM[1] - ZOOM[0]):.0f} ms from t = {ZOOM[0]:g} s held at the 1 ms control rate "
            "(steps, middle), "
            if zoom
            else ""
        )
        + "and the sliding variables s = λe + ė (PD: its composite error, bottom): the sign SMC switches its torque "
        f"every step, which is its chattering (total variation of the torques per second: {chat}). Runs: "
        f"{_names(res, [_pick(c) for c in chosen])}.",
    )


def overlay_figure(res: Results, chosen: list[Cell], out: Path) -> Figure | None:
    """The controllers on one shared (log) scale: end-effector error of arm 1 per path, the difference is the point."""
    paths: dict[str, list[Cell]] = {}
    for c in chosen:
        paths.setdefault(c.scenario.label, []).append(c)
    paths = {k: v for k, v in paths.items() if {"smc", "pd"} <= {c.controller for c in v}}
    if not paths:
        return None
    n = len(paths)
    fig = _figure(COLUMN if n == 1 else PAGE, 2.4)
    axes = _grid(fig, 1, n, sharey=True, top=0.5, wspace=0.15)[0]
    ctrls = sorted({c.controller for cs in paths.values() for c in cs}, key=controller_order)
    colors = {c: CONTROLLER_COLORS[k % len(CONTROLLER_COLORS)] for k, c in enumerate(ctrls)}
    for ax, (_, cs) in zip(axes, paths.items(), strict=True):
        for c in sorted(cs, key=lambda c: controller_order(c.controller)):
            df = res.timeseries(_pick(c))
            _series(ax, df["t"], np.maximum(_ee_error_mm(df, 1), 1e-4), color=colors[c.controller])
            ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3, which="major")
    axes[0].set_ylabel("arm 1 end-effector error [mm]")
    _letters(axes, list(paths))
    _legend_above(fig, [Line2D([], [], color=colors[c]) for c in ctrls], [controller_label(c) for c in ctrls])
    return _done(
        fig,
        out / "overlay_ee_error.png",
        "The controllers on one scale: end-effector error of arm 1",
        "The controllers on the same logarithmic axis, so that their gap reads directly: PD sags under the "
        "load (millimetres, steady), SMC tracks to a fraction of that. Runs: "
        f"{_names(res, [_pick(c) for cs in paths.values() for c in cs])}.",
    )


def _on_arc(df: pd.DataFrame) -> np.ndarray:
    """Control steps where the object's reference is on a rounded corner (curvature above half the arc's)."""
    t = df["t"].to_numpy()
    p = df[["obj_x_ref", "obj_y_ref"]].to_numpy()
    v = np.gradient(p, t, axis=0)
    a = np.gradient(v, t, axis=0)
    speed = np.linalg.norm(v, axis=1)
    cross = np.abs(v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(speed > 1e-3, cross / speed**3, 0.0)
    return kappa > 0.5 / 0.03  # the corners' radius is 0.03 m: curvature 33 1/m on them, 0 on the straights


def corner_figure(res: Results, chosen: list[Cell], out: Path) -> Figure | None:
    """The square's corners (paper fig. 9): the object's error against t with the corner arcs shaded."""
    chosen = chosen[:4]
    if not chosen:
        return None
    n = len(chosen)
    fig = _figure(COLUMN if n == 1 else PAGE, 2.4)
    axes = _grid(fig, 1, n, sharey=True, top=0.5, wspace=0.15)[0]
    for ax, cell in zip(axes, chosen, strict=True):
        df = res.timeseries(_pick(cell))
        t = df["t"].to_numpy()
        err = 1e3 * np.linalg.norm(
            df[["obj_x", "obj_y", "obj_z"]].to_numpy() - df[["obj_x_ref", "obj_y_ref", "obj_z_ref"]].to_numpy(), axis=1
        )
        ax.fill_between(t, 0, 1, where=_on_arc(df), color="orange", alpha=0.25, transform=ax.get_xaxis_transform(),
                        lw=0)  # fmt: skip
        _series(ax, t, err, color="black")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("object position error [mm]")
    _letters(axes, [controller_label(c.controller) for c in chosen])
    _legend_above(fig, [Line2D([], [], color="black"), Patch(color="orange", alpha=0.25)],
                  ["object position error", "reference on a corner arc"])  # fmt: skip
    return _done(
        fig,
        out / "square_corners.png",
        "The square's corners (paper fig. 9)",
        "The object's position error, with the intervals where its reference runs on a rounded corner shaded "
        "(curvature above 17 1/m; the arcs have 33 1/m). Where a straight meets an arc the reference acceleration "
        f"steps, and the error jumps there: the paper's deviation at the corners. Runs: "
        f"{_names(res, [_pick(c) for c in chosen])}.",
    )


def paths_3d_figure(res: Results, chosen: list[Cell], out: Path) -> Figure | None:
    """Desired and followed end-effector paths in 3D and from the side (x-z), beside the top view."""
    if not chosen:
        return None
    cell = chosen[0]
    df = res.timeseries(_pick(cell))
    fig = _figure(PAGE, 3.0)
    ax3 = fig.add_axes((0.05, 0.14, 0.36, 0.68), projection="3d")
    side = fig.add_axes((0.58, 0.15, 0.40, 0.67))
    for i in (1, 2):
        ax3.plot(df[f"ee{i}_x_ref"], df[f"ee{i}_y_ref"], df[f"ee{i}_z_ref"], ":", color="tab:blue", lw=1.0)
        ax3.plot(df[f"ee{i}_x"], df[f"ee{i}_y"], df[f"ee{i}_z"], color=ARM_COLORS[i], ls=ARM_STYLES[i])
        side.plot(df[f"ee{i}_x"], 1e3 * (df[f"ee{i}_z"] - df[f"ee{i}_z_ref"]), color=ARM_COLORS[i], ls=ARM_STYLES[i])
    # true proportions in 3D (the same span on every axis): the plane of the path, not its sub-mm ripple
    xs = np.concatenate([df[f"ee{i}_{c}_ref"].to_numpy() for i in (1, 2) for c in "xy"])
    half = 0.5 * (xs.max() - xs.min())
    zc = float(df["ee1_z_ref"].mean())
    ax3.set_zlim(zc - half, zc + half)
    ax3.set_box_aspect((1, 1, 1))
    for setter, label in ((ax3.set_xlabel, "x [m]"), (ax3.set_ylabel, "y [m]"), (ax3.set_zlabel, "z [m]")):
        setter(label, labelpad=6)
    ax3.tick_params(pad=0)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.set_major_locator(MaxNLocator(3))
    side.axhline(0, color="tab:blue", ls=":", lw=1.0)
    side.set_xlabel("x [m]")
    side.set_ylabel("height error z − z_desired [mm]")
    side.xaxis.set_major_locator(MaxNLocator(5))
    side.grid(alpha=0.3)
    ax3.set_title("(a) 3D, true proportions", loc="left", y=1.0)
    _letter(side, 1, "side view: height error against x")
    handles, labels = _arm_handles()
    _legend_above(fig, [Line2D([], [], ls=":", color="tab:blue"), *handles], ["desired", *labels])
    return _done(
        fig,
        out / "paths_3d_circle.png",
        f"Paths in 3D and from the side, {cell.scenario.label}: {controller_label(cell.controller)}",
        "Left, the horizontal circle in true proportions (dotted: desired). Right, seen from the side: the "
        "end-effectors' height error against x, in mm, which the 3D view cannot show: they stay in their plane to "
        "a fraction of a millimetre (the weight's sag is pre-compensated in the commands). Run: "
        f"{_names(res, [_pick(cell)])}.",
    )


def ise_bars_figure(cells: list[Cell], out: Path) -> Figure | None:
    """ISE per joint, log scale: our SMC and PD beside the paper's, per scenario of the paper."""
    from dualarm.report.tables import THETA, _paper_values, paper_table2

    paper = paper_table2()
    groups: dict[str, list[Cell]] = {}
    for c in cells:
        if (c.ok and not c.variant and c.controller in ("smc", "pd") and "(object" not in c.scenario.label
                and "gaussian" not in c.scenario.label):  # fmt: skip
            groups.setdefault(c.scenario.label, []).append(c)
    if not groups:
        return None
    n = len(groups)
    ncols = min(n, 2)
    nrows = math.ceil(n / ncols)
    fig = _figure(COLUMN if n == 1 else PAGE, 0.55 + 2.1 * nrows)
    grid = _grid(fig, nrows, ncols, sharey=True, top=0.55, wspace=0.2, bottom=0.35, hspace=0.45)
    for ax in grid.flat[n:]:
        ax.set_visible(False)
    axes = list(grid.flat[:n])
    x = np.arange(len(THETA))
    series = [("smc", "ours"), ("pd", "ours"), ("smc", "paper"), ("pd", "paper")]
    colors = {"smc": "tab:blue", "pd": "tab:red"}
    w = 0.8 / len(series)
    for ax, (_, cs) in zip(axes, groups.items(), strict=True):
        by = {c.controller: c for c in cs}
        for k, (ctrl, who) in enumerate(series):
            if ctrl not in by:
                continue
            c = by[ctrl]
            if who == "ours":
                vals = np.asarray(c.ise, float)
            else:
                raw = _paper_values(paper, c.scenario.paper_row, ctrl)
                vals = np.array([float(v) * 1e-3 if v != "—" else np.nan for v in raw])
            ours = who == "ours"
            ax.bar(x + (k - (len(series) - 1) / 2) * w, vals, w, color=colors[ctrl], alpha=0.9 if ours else 0.4,
                   hatch=None if ours else "////", edgecolor=colors[ctrl], lw=0.4)  # fmt: skip
        ax.set_yscale("log")
        ax.set_xticks(x, THETA)
        ax.grid(alpha=0.3, axis="y")
    for ax in grid[:, 0]:
        ax.set_ylabel("ISE [rad²·s]")
    _letters(axes, list(groups))
    handles = [Patch(facecolor=colors[c], alpha=0.9 if who == "ours" else 0.4, hatch="////" if who == "paper" else None,
                     edgecolor=colors[c], lw=0.4) for c, who in series]  # fmt: skip
    labels = [f"{who} {controller_label(c)}" + (" (as printed, ×10⁻³)" if who == "paper" else "") for c, who in series]
    _legend_above(fig, handles, labels)
    return _done(
        fig,
        out / "ise_bars.png",
        "ISE per joint, ours beside the paper's",
        "Log scale, both in rad²·s (the paper's values as printed, times 10⁻³; hatched). The gap between the two "
        "is stated, and the readings of the paper's unit that could explain it are tested, in 'Which unit did the "
        "paper use?'. The orderings within a scenario are what compare.",
    )


# ---------------------------------------------------------------------------------- any study


def series_columns(res: Results, param: str, swept: list[str]) -> list[str]:
    """Columns that tell the lines of a sweep plot apart: varying choices, other swept keys.

    A parameter fixed by its group's option (``payload.mass`` by ``payload=heavy``) does not
    split its own lines by that option; a swept one (``controller.eps``) does.
    """
    group = param[len(CFG) :].split(".")[0]
    cols = [c for c in CHOICES if res.runs[c].nunique() > 1 and (param in swept or c != group)]
    # one thing at a time: another key of the same group that changes with the option (noise=encoder
    # switches noise.velocity to the filtered difference as well as sigma) splits the lines too
    runs = res.runs
    same_group = [
        c for c in runs.columns
        if c.startswith(f"{CFG}{group}.") and c != param and not c.endswith(".name")
        and runs[c].astype(str).nunique() > 1
    ]  # fmt: skip
    return cols + [c for c in swept if c != param] + [c for c in same_group if c not in swept]


def sweep_params(res: Results) -> list[str]:
    """Scalar numeric config keys a study varied over at least 3 values within one series."""
    runs = res.runs
    swept = res.swept()
    out = []
    for col in sorted(c for c in runs.columns if c.startswith(CFG)):
        if col in ("cfg.sim.seed",):
            continue
        # A gain of one controller kind is empty (NaN) in the rows of the others: only the
        # rows that have the key count.
        have = runs[runs[col].notna()]
        values = have[col]
        if values.nunique() < 3:  # first: the cheaper test, and most columns fail it
            continue
        if not all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in values):
            continue
        keys = series_columns(res, col, swept)
        counts = have.groupby(keys)[col].nunique() if keys else pd.Series([values.nunique()])
        if (counts >= 3).any():
            out.append(col)
    return out


def series_label(columns: Sequence[str], values: Sequence[Any]) -> str:
    """A sweep line's label in words: ``SMC (sign), square, μ = 1.5`` (never ``group=option``)."""
    from dualarm.report.labels import OPTIONS

    parts = []
    for c, v in zip(columns, values, strict=True):
        if c == "controller":
            parts.append(controller_label(str(v)))
        elif c == "path":
            parts.append(str(v))
        elif c in OPTIONS:  # a plain option (no disturbance, no noise) is said only when nothing else is
            text = OPTIONS[c].get(str(v), f"{c} {v}")
            if text:
                parts.append(text)
        elif c == "seed":
            parts.append(f"seed {v}")
        else:
            parts.append(f"{key_label(c)} = {value_text(v)}")
    if columns and len(parts) == sum(c in ("controller", "path") for c in columns):
        parts.append("nominal")
    return ", ".join(parts) or "all runs"


def sweep_figure(res: Results, param: str, out: Path) -> Figure | None:
    """ISE sum, chattering, max end-effector error and max mu_req against a swept parameter."""
    runs = res.runs[res.runs[param].notna()].copy()  # the runs of the controller kinds that have this key
    swept = res.swept()
    keys = series_columns(res, param, swept)
    runs["ise_sum"] = runs[ISE_COLS].astype(float).sum(axis=1)
    panels = [
        ("ise_sum", "total ISE [rad²·s]"),
        ("chattering", "chattering [N·m/s]"),
        ("ee_max_mm", "max end-effector error [mm]"),
        ("mu_req_max", "max μ_req"),
    ]
    groups = [(k, g) for k, g in (runs.groupby(keys) if keys else [((), runs)]) if g[param].nunique() >= 2]
    if not groups:
        return None
    names = [series_label(keys, k if isinstance(k, tuple) else (k,)) for k, _ in groups]
    ncol = _legend_columns([*names, "failed run (not averaged)"], PAGE)
    top = 0.3 + _legend_rows(len(groups) + 1, ncol)
    fig = _figure(PAGE, 4.2 + top)
    axes = _grid(fig, 2, 2, sharex=True, top=top, wspace=0.75, hspace=0.35)
    failed_notes = []
    handles, labels = [], []
    for k, ((_, grp), label) in enumerate(zip(groups, names, strict=True)):
        color, marker = CONTROLLER_COLORS[k % len(CONTROLLER_COLORS)], MARKERS[k % len(MARKERS)]
        ok = grp[grp["status"] == "ok"]
        for (metric, _), ax in zip(panels, axes.flat, strict=True):
            mean = ok.groupby(param)[metric].mean().sort_index()
            ax.plot(mean.index, mean.to_numpy(), "-", marker=marker, ms=3, color=color)
        for _, r in grp[grp["status"] != "ok"].iterrows():
            failed_notes.append(f"{label} at {key_label(param)} = {sig(float(r[param]))} ({r['reason']})")
            for ax in axes.flat:
                ax.plot([r[param]], [0.03], "x", color="black", transform=ax.get_xaxis_transform(), ms=5)
        handles.append(Line2D([], [], color=color, marker=marker, ms=3))
        labels.append(label)
    if failed_notes:
        handles.append(Line2D([], [], ls="", marker="x", color="black", ms=5))
        labels.append("failed run (not averaged)")
    values = runs[param].astype(float)
    pos = values[values > 0]
    for (metric, ylabel), ax in zip(panels, axes.flat, strict=True):
        ax.set_ylabel(ylabel)
        if metric in ("ise_sum", "chattering"):
            ax.set_yscale("log")
        ax.grid(alpha=0.3, which="major")
        if len(pos) and pos.max() / pos.min() > 20:
            if (values <= 0).any():
                ax.set_xscale("symlog", linthresh=float(pos.min()))
                ax.set_xlim(-0.5 * float(pos.min()), 2 * float(pos.max()))
            else:
                ax.set_xscale("log")
                ax.set_xlim(float(pos.min()) / 2, 2 * float(pos.max()))
    for ax in axes[1]:
        ax.set_xlabel(f"{key_label(param)} ({param[len(CFG) :]})")
    _letters(list(axes.flat))
    _legend_above(fig, handles, labels, ncol=ncol)
    name = param[len(CFG) :].replace(".", "_")
    note = " Crosses: runs that failed, not averaged: " + "; ".join(failed_notes) + "." if failed_notes else ""
    return _done(
        fig,
        out / f"sweep_{name}.png",
        f"Metrics against {param[len(CFG) :]}",
        f"Each line is one combination of the other choices; points average over seeds; parameter values are "
        f"read from each run's embedded config.{note}",
    )


def tradeoff_figure(summary: pd.DataFrame, out: Path) -> Figure | None:
    """Total ISE against chattering: one point per controller and condition, 95 % intervals over seeds.

    ``summary``: :func:`dualarm.report.overview.summary_frame` (the means and intervals of the
    runs that held the object). Colour: the controller; marker: the condition.
    """
    have = summary[(summary["n_ok"] > 0) & np.isfinite(summary["ise_sum_mean"]) & (summary["ise_sum_mean"] > 0)
                   & np.isfinite(summary["chattering_mean"]) & (summary["chattering_mean"] > 0)]  # fmt: skip
    if len(have) < 2:
        return None
    entities = list(dict.fromkeys(have[ENTITY]))
    conditions = list(dict.fromkeys(have[CONDITION]))
    colors = {e: CONTROLLER_COLORS[k % len(CONTROLLER_COLORS)] for k, e in enumerate(entities)}
    markers = {c: MARKERS[k % len(MARKERS)] for k, c in enumerate(conditions)}
    n_legend = len(entities) + len(conditions)
    width = COLUMN if n_legend <= 6 else PAGE
    ncol = _legend_columns([*entities, *conditions], width)
    top = 0.2 + _legend_rows(n_legend, ncol)
    fig = _figure(width, 2.6 + top)
    ax = _grid(fig, 1, 1, top=top, bottom=0.42, left=0.62, right=0.15)[0, 0]
    for _, r in have.iterrows():
        x, y = float(r["chattering_mean"]), float(r["ise_sum_mean"])
        xerr = _log_err(x, r["chattering_low"], r["chattering_high"])
        yerr = _log_err(y, r["ise_sum_low"], r["ise_sum_high"])
        ax.errorbar([x], [y], xerr=xerr, yerr=yerr, fmt=markers[r[CONDITION]], color=colors[r[ENTITY]], ms=4,
                    elinewidth=0.7, capsize=1.5, mfc="none" if r["n_lost"] else colors[r[ENTITY]])  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("chattering [N·m/s]")
    ax.set_ylabel("total ISE [rad²·s]")
    ax.grid(alpha=0.3, which="major")
    _letter(ax, 0)
    handles = [Line2D([], [], ls="", marker="o", color=colors[e], ms=4) for e in entities]
    handles += [Line2D([], [], ls="", marker=markers[c], color="black", mfc="none", ms=4) for c in conditions]
    _legend_above(fig, handles, [*entities, *conditions], ncol=ncol)
    lost = int((have["n_lost"] > 0).sum())
    return _done(
        fig,
        out / "tradeoff_ise_chattering.png",
        "Tracking against chattering: total ISE and chattering per controller and condition",
        "One point per controller (colour) and condition (marker): the means over the seeds of the runs that "
        "held the object, with Student-t 95 % intervals of the means where there are two or more seeds. Down and "
        "to the left is better on both; a controller that moves down only by moving right trades chattering for "
        "tracking."
        + (
            f" Open markers ({lost}): some runs of that cell lost the object (counted in the "
            "summary table, not averaged)."
            if lost
            else ""
        ),  # fmt: skip
    )


def _log_err(v: float, low: Any, high: Any) -> np.ndarray | None:
    """Error bar lengths of an interval on a log axis (a lower end at or below 0 is drawn to a decade below)."""
    low, high = float(low), float(high)
    if not (math.isfinite(low) and math.isfinite(high)):
        return None
    low = low if low > 0 else v / 10
    return np.array([[max(0.0, v - low)], [max(0.0, high - v)]])


def timeseries_figure(res: Results, condition: str, items: list[tuple[str, str]], out: Path, k: int) -> Figure:
    """Joint and end-effector errors of the controllers of one condition: one column per controller."""
    note = (
        f"{condition}: joint errors e_ij = q_ref − q of each arm and the end-effector position error, one column "
        "per controller (its lowest seed), each row on one scale."
    )
    return _errors(res, items, f"errors_condition_{k:02d}", f"Tracking error, {condition}", note, out)


def all_figures(res: Results, cells: list[Cell], out: Path, say: Any = None) -> list[Figure]:
    """Every figure the folder's runs allow: the paper's (in its order), the controllers not in them, the sweeps."""
    out.mkdir(parents=True, exist_ok=True)
    say = say or (lambda _: None)
    figs: list[Figure | None] = []
    per_path = (
        ("circle", "3", "4 and 5", "Joint errors e_ij = q_ref − q of each arm and the end-effector position error."),
        (
            "square",
            "6",
            "7 and 8",
            "The reference acceleration steps where straights meet the rounded corners: the paper's "
            "'deviation at the corners'.",
        ),
    )
    for path, paths_fig, error_figs, caption in per_path:
        figs.append(paths_figure(res, cells, path, out, paths_fig))
        title = f"Tracking error, {path} (paper figs. {error_figs})"
        figs.append(error_figure(res, _cells_with_ts(res, cells, path), f"errors_{path}", title, caption, out))
    say("figures: the paper's paths and errors")
    figs.append(
        force_figure(
            res, _cells_with_ts(res, cells, "circle"), "forces_circle", "Contact forces, circle (paper fig. 10)", out
        )
    )
    figs.append(
        force_figure(
            res,
            _cells_with_ts(res, cells, "mass_disturbance_1N"),
            "forces_payload_step",
            "Contact forces under the payload step (paper fig. 11)",
            out,
            mark_step=True,
        )
    )
    figs.append(force_figure(res, _cells_with_ts(res, cells, "square"), "forces_square", "Contact forces, square", out))
    figs.append(control_figure(res, _cells_with_ts(res, cells, "circle"), out))
    figs.append(
        overlay_figure(res, [*_cells_with_ts(res, cells, "circle"), *_cells_with_ts(res, cells, "square")], out)
    )
    figs.append(corner_figure(res, _cells_with_ts(res, cells, "square"), out))
    figs.append(paths_3d_figure(res, _cells_with_ts(res, cells, "circle"), out))
    figs.append(ise_bars_figure(cells, out))
    noise_cells = _cells_with_ts(res, cells, "noise_sigma_0.1")
    for label in dict.fromkeys(c.scenario.label for c in noise_cells):
        chosen = [c for c in noise_cells if c.scenario.label == label]
        noise = str(chosen[0].runs["sensor"].iloc[0])
        figs.append(
            error_figure(
                res,
                chosen,
                f"noise_{noise}",
                f"Tracking under noise: {label} (paper figs. 12 and 13)",
                "True errors (the controller saw noisy angles).",
                out,
            )
        )
    say("figures: the paper's forces, torques, corners and bars")
    drawn = {run_dir for f in figs if f is not None for run_dir in _drawn(f)}
    figs += _other_controllers(res, out, drawn)
    for param in sweep_params(res):
        figs.append(sweep_figure(res, param, out))
    return [f for f in figs if f is not None]


#: Conditions drawn at most by :func:`_other_controllers`, and controllers per figure.
MAX_CONDITIONS = 6
MAX_COLUMNS = 4


def _drawn(fig: Figure) -> list[str]:
    """The run folders a figure's caption names (``Runs: a (seed 0); b (seed 1).``)."""
    if "Run" not in fig.caption:
        return []
    text = fig.caption.split("Runs: ")[-1].split("Run: ")[-1]
    return [part.rsplit(" (seed ", 1)[0].strip() for part in text.rstrip(".").split("; ")]


def _other_controllers(res: Results, out: Path, drawn: set[str]) -> list[Figure]:
    """Time series of every controller the paper's figures left out: one figure per condition, a column each."""
    from dualarm.report.labels import condition_order, entity_order

    runs = group_runs(res)
    shown_entities = set(runs.loc[runs["run_dir"].isin(drawn), ENTITY])
    runs = runs[~runs[ENTITY].isin(shown_entities)]  # only these runs' time series are read
    figs = []
    for condition in condition_order(runs):
        sub = runs[runs[CONDITION] == condition]
        items = []
        for e in entity_order(sub):  # each controller's run of the lowest seed that wrote a time series
            first = next((str(d) for d in sub[sub[ENTITY] == e].sort_values(["seed", "run_dir"])["run_dir"]
                          if res.has_timeseries(str(d))), None)  # fmt: skip
            if first is not None:
                items.append((first, e))
        for start in range(0, len(items), MAX_COLUMNS):
            if len(figs) >= MAX_CONDITIONS:
                return figs
            figs.append(timeseries_figure(res, condition, items[start : start + MAX_COLUMNS], out, len(figs)))
    return figs
