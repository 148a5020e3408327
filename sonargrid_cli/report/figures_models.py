"""The sensor-model figures: the paper's Figures 2, 3 and 5, and the proposed model's profiles.

Each function draws one figure to a PNG and returns its path. Lengths are in grid
cells (the paper's "units"), angles in degrees; red is occupied, blue empty. Layouts
are fixed in inches (:func:`~sonargrid_cli.render.figure.place_axes`), not found by a
layout pass over the text. No figure here depends on a run: each :class:`ModelFigure` says
what it is drawn from, for the figure cache (:mod:`.figure_cache`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..models import ParameterizedModel, StandardModel
from ..render.figure import new_figure, place_axes, save_figure
from ..render.maps import MAP_CMAP

#: Figure 2 and 3: a reading of 5 cells, R = 10 cells (Figure 3's Max_occupied and tolerance).
FIG2_MODEL = StandardModel(beta=15.0, tolerance=0.5, max_occupied=0.9, max_range=10.0)
FIG2_READING = 5.0
#: Figure 5: the proposed model with the Figure 6 parameters and a reading of 7.5 cells.
FIG5_MODEL = ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15.0)
FIG5_READING = 7.5


def beam_plane(model, s: float, x_max: float, n: int = 401):
    """P(s|O) over a plane, sensor at (0, 0) looking along +x: returns x, y (cells) and P."""
    cone = np.radians(model.cone_deg)
    y_max = max(x_max * np.sin(cone) * 1.15, 1.0)
    xs = np.linspace(0.0, x_max, n)
    ys = np.linspace(-y_max, y_max, max(81, int(n * y_max / x_max) | 1))
    x, y = np.meshgrid(xs, ys)
    r = np.hypot(x, y)
    alpha = np.degrees(np.arctan2(np.abs(y), x))
    return x, y, model.p_occupied(r, np.clip(alpha, 0, 180), s)


@dataclass(frozen=True)
class BeamViews:
    """One reading's P(s|O) over the plane (:func:`beam_plane`): fine for the 2D image, coarse for
    the 3D surface. Computed apart from the drawing, so that a drawing process needs no compiled
    model (numba's first use costs about half a second in each process)."""

    s: float
    fine: tuple[np.ndarray, np.ndarray, np.ndarray]
    coarse: tuple[np.ndarray, np.ndarray, np.ndarray]


def beam_views(model, s: float, x_max: float) -> BeamViews:
    return BeamViews(s, beam_plane(model, s, x_max), beam_plane(model, s, x_max, n=161))


def _beam_2d_3d(views: BeamViews, title: str, path: Path) -> Path:
    fig = new_figure(12, 5)
    ax = fig.add_subplot(1, 2, 1)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    place_axes(fig, left=0.75, right=0.35, bottom=0.7, top=0.9, wspace=0.7)  # before the colour bar takes its share
    s, (x, y, p) = views.s, views.fine
    image = ax.imshow(p, origin="lower", extent=(x.min(), x.max(), y.min(), y.max()), cmap=MAP_CMAP,
                      vmin=0, vmax=1, interpolation="bilinear", aspect="equal")
    ax.plot([0], [0], marker=">", color="k", markersize=8)
    ax.axvline(s, color="k", lw=0.6, ls=":")
    ax.text(s, y.max() * 0.92, f" s = {s:g}", fontsize=8, va="top")
    ax.set_xlabel("distance along the acoustic axis (cells)")
    ax.set_ylabel("across the axis (cells)")
    ax.set_title("2D: P(s|O) seen from above", fontsize=10)
    fig.colorbar(image, ax=ax, shrink=0.8, pad=0.03, label="P(s|O)")
    ax3.plot_surface(*views.coarse, cmap=MAP_CMAP, vmin=0, vmax=1, rstride=1, cstride=1, linewidth=0,
                     antialiased=False)
    ax3.set_zlim(0, 1)
    ax3.set_xlabel("axis (cells)", fontsize=8)
    ax3.set_ylabel("across (cells)", fontsize=8)
    ax3.set_zlabel("P(s|O)", fontsize=8)
    ax3.view_init(elev=28, azim=-60)
    ax3.set_title("3D: the same values as heights", fontsize=10)
    fig.suptitle(title, fontsize=11)
    return save_figure(fig, path, tight_layout=False)


def figure2_views() -> BeamViews:
    return beam_views(FIG2_MODEL, FIG2_READING, FIG2_READING + 2.5)


def figure2(views: BeamViews, path: Path) -> Path:
    """Figure 2 from :func:`figure2_views`."""
    m = FIG2_MODEL
    return _beam_2d_3d(views, f"Standard model (eqs. 1-4): beta = {m.beta:g} deg, tolerance = {m.tolerance:g}, "
                       f"Max_occupied = {m.max_occupied:g}, R = {m.max_range:g}, s = {FIG2_READING:g} cells", path)


def figure5_views() -> BeamViews:
    return beam_views(FIG5_MODEL, FIG5_READING, FIG5_READING + 3.0)


def figure5(views: BeamViews, path: Path) -> Path:
    """Figure 5 from :func:`figure5_views`."""
    m = FIG5_MODEL
    return _beam_2d_3d(views, f"Proposed model: P1 = {m.p1:g}, P2 = {m.p2:g}, P3 = {m.p3:g}, P4 = {m.p4:g}, "
                       f"P5 = {m.p5:g} deg, s = {FIG5_READING:g} cells", path)


def figure3(path: Path) -> Path:
    """The standard model along its acoustic axis, regions marked."""
    m, s = FIG2_MODEL, FIG2_READING
    r = np.linspace(0, m.max_range, 1001)
    p = m.p_occupied(r, 0.0, s)
    fig = new_figure(7.5, 4)
    ax = fig.add_subplot()
    ax.axvspan(0, s - m.tolerance, color="tab:blue", alpha=0.08)
    ax.axvspan(s - m.tolerance, s + m.tolerance, color="tab:red", alpha=0.10)
    ax.plot(r, p, color="k", lw=1.8)
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    ax.text((s - m.tolerance) / 2, 0.93, "R-II (empty)", ha="center", fontsize=9, color="tab:blue")
    ax.text(s, 0.93, "R-I", ha="center", fontsize=9, color="tab:red")
    ax.text((s + m.tolerance + m.max_range) / 2, 0.93, "R-III (unknown)", ha="center", fontsize=9, color="grey")
    ax.annotate("P = 0 at r = 0:\na cell here can never\nbecome occupied again", xy=(0, 0), xytext=(0.8, 0.3),
                fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.set_xlim(0, m.max_range)
    ax.set_ylim(0, 1)
    ax.set_xlabel("r, distance from the sensor along the axis (cells)")
    ax.set_ylabel("P(s|O)")
    ax.set_title(f"Standard model on the axis: s = {s:g}, Max_occupied = {m.max_occupied:g}, "
                 f"tolerance = ±{m.tolerance:g}", fontsize=10)
    place_axes(fig, left=0.7, right=0.2, bottom=0.6, top=0.4)
    return save_figure(fig, path, tight_layout=False)


def proposed_profiles(path: Path) -> Path:
    """The proposed model along the axis (P1..P4 marked) and across the cone at r = s (P5)."""
    m, s = FIG5_MODEL, FIG5_READING
    fig = new_figure(12, 4.2)
    ax, bx = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1]})
    r = np.linspace(0, s + 3, 1201)
    p = m.p_occupied(r, 0.0, s)
    ax.axvspan(0, s - m.p3, color="tab:blue", alpha=0.08)
    ax.axvspan(s - m.p3, s + m.p3, color="tab:red", alpha=0.10)
    ax.plot(r, p, color="k", lw=1.8)
    ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    for level, name in ((0.5 - m.p2, "0.5 - P2"), (0.5 + m.p2, "0.5 + P2")):
        ax.axhline(level, color="tab:purple", lw=0.8, ls=":")
        ax.text(r[-1], level, f" {name}", va="center", fontsize=8, color="tab:purple")
    ax.plot([0], [m.p1], "o", color="tab:blue")
    ax.annotate(f"P1 = {m.p1:g}", xy=(0, m.p1), xytext=(0.5, m.p1 + 0.08), fontsize=9,
                arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.plot([s], [m.p4], "o", color="tab:red")
    ax.annotate(f"P4 = {m.p4:g} at r = s", xy=(s, m.p4), xytext=(s - 4.6, 0.9), fontsize=9,
                arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.annotate("", xy=(s + m.p3, 0.35), xytext=(s, 0.35), arrowprops={"arrowstyle": "<->", "lw": 1})
    ax.text(s + m.p3 / 2, 0.32, f"P3 = {m.p3:g}", ha="center", va="top", fontsize=9)
    ax.annotate("", xy=(1.2, 0.5), xytext=(1.2, 0.5 - m.p2), arrowprops={"arrowstyle": "<->", "lw": 1})
    ax.text(1.35, 0.5 - m.p2 / 2, f"P2 = {m.p2:g}", va="center", fontsize=9)
    ax.text((s - m.p3) / 2, 0.75, "Region 2 (empty)", ha="center", fontsize=9, color="tab:blue")
    ax.text(s, 0.56, "Region 1", ha="center", fontsize=9, color="tab:red")
    ax.text(s + m.p3 + 0.2, 0.56, "Region 3\n(unknown)", fontsize=9, color="grey")
    ax.set_xlim(0, r[-1])
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("r, distance along the acoustic axis (cells)")
    ax.set_ylabel("P(s|O)")
    ax.set_title(f"On the axis (alpha = 0), s = {s:g}", fontsize=10)
    alpha = np.linspace(0, 1.6 * m.p5, 400)
    for rr, style, label in ((s, "-", "r = s (Region 1)"), (s / 2, "--", f"r = {s / 2:g} (Region 2)")):
        bx.plot(alpha, m.p_occupied(rr, alpha, s), style, color="k", lw=1.5, label=label)
    bx.axvline(m.p5, color="tab:green", lw=1)
    bx.text(m.p5, 0.03, f" P5 = {m.p5:g} deg", color="tab:green", fontsize=9)
    bx.axhline(0.5, color="grey", lw=0.8, ls="--")
    bx.set_ylim(0, 1.02)
    bx.set_xlim(0, alpha[-1])
    bx.set_xlabel("alpha, angle off the axis (degrees)")
    bx.set_ylabel("P(s|O)")
    bx.set_title("Across the cone (eq. 7): linear to 0.5 at P5", fontsize=10)
    bx.legend(fontsize=8, loc="upper right")
    fig.suptitle(f"Proposed model's parameters: P1 = {m.p1:g}, P2 = {m.p2:g}, P3 = {m.p3:g}, P4 = {m.p4:g}, "
                 f"P5 = {m.p5:g}", fontsize=11)
    place_axes(fig, left=0.7, right=0.2, bottom=0.6, top=0.75, wspace=1.3)  # the gap holds "0.5 + P2"
    return save_figure(fig, path, tight_layout=False)


@dataclass(frozen=True)
class ModelFigure:
    """One model figure: its file's name, ``draw(*args(), path=)``, and ``inputs``, the values it
    shows (with the code, they decide its pixels). ``args`` is called only when the figure is
    drawn, in the report's process (Figures 2 and 5's planes need the compiled models)."""

    name: str
    draw: Callable
    args: Callable[[], tuple]
    inputs: tuple


FIGURE2 = ModelFigure("fig2_standard_model", figure2, lambda: (figure2_views(),), (FIG2_MODEL, FIG2_READING))
FIGURE3 = ModelFigure("fig3_standard_axis", figure3, tuple, (FIG2_MODEL, FIG2_READING))
FIGURE5 = ModelFigure("fig5_proposed_model", figure5, lambda: (figure5_views(),), (FIG5_MODEL, FIG5_READING))
PROFILES = ModelFigure("proposed_profiles", proposed_profiles, tuple, (FIG5_MODEL, FIG5_READING))
MODEL_FIGURES = (FIGURE2, FIGURE3, FIGURE5, PROFILES)
