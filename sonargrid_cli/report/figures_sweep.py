"""The sweep's figures: maps side by side (Figures 6, 8, 9, 10), the VSDNS histogram
(Figure 7), the parameters' tendencies, and each measure against the true map score.

Each function draws one PNG and returns its path; maps use
:func:`sonargrid_cli.render.maps.draw_map` (red occupied, blue empty, axes in metres).
Layouts are fixed in inches (:func:`~sonargrid_cli.render.figure.place_axes`): one pass
over each figure's text, where ``tight_layout`` took two and ``bbox_inches="tight"`` three.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..render.figure import new_figure, place_axes, save_figure
from ..render.maps import draw_map

#: A line of a panel title at 8.5-9 points, in inches.
TITLE_LINE = 0.15


def maps_figure(panels: list[tuple[str, np.ndarray]], grid, path: Path, ncols: int = 3,
                title: str | None = None, panel_inches: float = 4.2) -> Path:
    """Several maps in a grid of panels with one shared colour bar. ``panels``: (title, posterior)."""
    n = len(panels)
    ncols = max(1, min(ncols, n))
    nrows = math.ceil(n / ncols)
    aspect = grid.ny / grid.nx
    lines = max(name.count("\n") + 1 for name, _ in panels)
    fig = new_figure(panel_inches * ncols + 1.2,
                     (panel_inches * 0.82 * aspect + 0.7 + 0.2 * lines) * nrows + (0.5 if title else 0.2))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    image = None
    for ax, (name, post) in zip(axes.flat, panels):
        image = draw_map(ax, post, grid, None, colorbar=False)
        ax.set_title(name, fontsize=8.5)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=11)
    heading = TITLE_LINE * lines + 0.15  # each panel's title above it
    # 1.2 inches on the right for the colour bar and its label
    place_axes(fig, left=0.7, right=1.35, bottom=0.55, top=heading + (0.35 if title else 0.05),
               wspace=0.75, hspace=0.55 + heading)
    width = fig.get_figwidth()
    cax = fig.add_axes((1 - 1.05 / width, 0.15, 0.18 / width, 0.7))
    fig.colorbar(image, cax=cax, label="P(occupied)")
    return save_figure(fig, path, tight_layout=False)


def histogram_figure(tables: dict, path: Path) -> Path:
    """Figure 7: VSDNS histogram, the lowest bin (the paper's "flat interval") highlighted."""
    rows = tables["histogram"]
    lefts = np.array([r["from"] for r in rows])
    widths = np.array([r["to"] - r["from"] for r in rows])
    counts = np.array([r["count"] for r in rows])
    if not np.any(widths > 0):  # every value equal
        widths = np.full_like(lefts, max(abs(lefts[0]) * 0.01, 1e-6))
    fig = new_figure(8, 4.2)
    ax = fig.add_subplot()
    colours = ["tab:red"] + ["tab:blue"] * (len(rows) - 1)
    ax.bar(lefts, counts, width=widths, align="edge", color=colours, edgecolor="white", alpha=0.85)
    for left, w, c in zip(lefts, widths, counts):
        if c:
            ax.text(left + w / 2, c, str(int(c)), ha="center", va="bottom", fontsize=8)
    ax.set_xlabel("VSDNS (mean of the non-zero per-cell standard deviations)")
    ax.set_ylabel("parameter sets")
    low = tables["lowest_bin"]
    ax.set_title(f"{tables['n_values']} maps in {tables['bins']} bins; lowest bin (red) "
                 f"[{low['from']:.5g}, {low['to']:.5g}) holds {low['count']} sets", fontsize=10)
    ax.set_ylim(0, max(counts.max() * 1.15, 1))
    place_axes(fig, left=0.75, right=0.2, bottom=0.6, top=0.4)
    return save_figure(fig, path, tight_layout=False)


def tendencies_figure(frame, rows: list[dict], lowest_top: float, path: Path, column: str = "vsdns") -> Path:
    """VSDNS against each free parameter: every set (dots), the mean and the minimum at each value."""
    n = max(len(rows), 1)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = new_figure(4.4 * ncols, 3.4 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    rng = np.random.default_rng(0)
    for ax, row in zip(axes.flat, rows):
        x = frame[row["parameter"]].to_numpy(dtype=float)
        y = frame[column].to_numpy(dtype=float)
        values = np.array([v["value"] for v in row["per_value"]])
        span = np.ptp(values) if values.size > 1 else 1.0
        step = np.min(np.diff(values)) if values.size > 1 else 1.0
        jitter = rng.uniform(-0.15, 0.15, x.size) * step
        ax.scatter(x + jitter, y, s=6, color="0.6", alpha=0.5, lw=0, label="each set")
        ax.plot(values, [v["mean"] if v["mean"] is not None else np.nan for v in row["per_value"]], "o-",
                color="tab:blue", lw=1.5, ms=4, label="mean")
        ax.plot(values, [v["min"] if v["min"] is not None else np.nan for v in row["per_value"]], "s--",
                color="tab:red", lw=1.2, ms=3.5, label="minimum")
        ax.axhline(lowest_top, color="tab:red", lw=0.7, ls=":")
        ax.set_xlim(values.min() - 0.08 * span - 0.3 * step, values.max() + 0.08 * span + 0.3 * step)
        rho = row["spearman"]
        rho_s = "n/a" if rho is None else f"{rho:+.2f}"
        tied = f" (= {row['tied']})" if row["tied"] else ""
        ax.set_title(f"{row['label']}{tied}: Spearman {rho_s}\n{row['tendency']}", fontsize=9)
        ax.set_xlabel(row["label"])
        ax.set_ylabel("VSDNS")
    for ax in list(axes.flat)[len(rows):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    place_axes(fig, left=0.75, right=0.2, bottom=0.55, top=2 * TITLE_LINE + 0.15, wspace=0.8,
               hspace=0.55 + 2 * TITLE_LINE + 0.15)
    return save_figure(fig, path, tight_layout=False)


def scatter_figure(frame, measures: list[dict], best_point: int, path: Path) -> Path:
    """Each ground-free measure (x) against the true map score (y); its pick and the best map marked."""
    n = len(measures)
    ncols = min(n, 3)
    nrows = math.ceil(n / ncols)
    fig = new_figure(4.8 * ncols, 4.0 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    y = frame["map_score"].to_numpy(dtype=float)
    points = frame["point"].to_numpy()
    best = np.flatnonzero(points == best_point)
    known = frame["known_cells"].to_numpy(dtype=float) if "known_cells" in frame else None
    dots = None
    for ax, m in zip(axes.flat, measures):
        x = frame[m["measure"]].to_numpy(dtype=float)
        if known is None:
            ax.scatter(x, y, s=9, color="tab:blue", alpha=0.55, lw=0)
        else:
            dots = ax.scatter(x, y, s=9, c=known, cmap="viridis", alpha=0.7, lw=0)
        pick = np.flatnonzero(points == m["picked_point"])
        ax.scatter(x[best], y[best], s=90, facecolor="none", edgecolor="tab:green", lw=2, label="truly best map")
        ax.scatter(x[pick], y[pick], s=110, marker="*", color="tab:red", label="the measure's pick")
        rho = m["spearman"]
        better = "higher" if m["higher_is_better"] else "lower"
        rho_s = "n/a" if rho is None else f"{rho:+.2f}"
        part = m.get("partial_spearman")
        part_s = "" if part is None else f" (partial {part:+.2f})"
        ax.set_title(f"{m['name']} ({better} is better)\nSpearman {rho_s}{part_s}, pick #{m['picked_rank']} "
                     f"of {m['n_scored']}\n{m['verdict']}", fontsize=9)
        ax.set_xlabel(m["measure"])
        ax.set_ylabel("true map score (higher better)", fontsize=9)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    spare = list(axes.flat)[n:]
    heading = 3 * TITLE_LINE + 0.15
    # without an empty panel for the colour bar, 1.1 inches on the right hold it
    right = 1.3 if dots is not None and not spare else 0.2
    place_axes(fig, left=0.8, right=right, bottom=0.55, top=heading, wspace=0.85, hspace=0.55 + heading)
    if dots is not None and spare:  # the colour bar in the first empty panel
        box = spare[0].get_position()
        cax = fig.add_axes((box.x0 + 0.1 * box.width, box.y0 + 0.1 * box.height, 0.07 * box.width, 0.8 * box.height))
        fig.colorbar(dots, cax=cax, label="known cells (not 0.5) of the map")
    elif dots is not None:
        width = fig.get_figwidth()
        cax = fig.add_axes((1 - 0.95 / width, 0.15, 0.16 / width, 0.7))
        fig.colorbar(dots, cax=cax, label="known cells (not 0.5) of the map")
    return save_figure(fig, path, tight_layout=False)


def within_groups_figure(measures: list[dict], label: str, path: Path,
                         levels: tuple[float, ...] = (0.2, 0.5)) -> Path:
    """Each measure's oriented Spearman with the true score within each group of the cone-width parameter."""
    fig = new_figure(8, 4.4)
    ax = fig.add_subplot()
    for m in measures:
        w = m.get("within_group") or {}
        groups = [g for g in w.get("groups", []) if g["spearman_oriented"] is not None]
        if not groups:
            continue
        ax.plot([g["value"] for g in groups], [g["spearman_oriented"] for g in groups], "o-", ms=4, lw=1.4,
                label=f"{m['name']} (median {w['median_oriented']:+.2f}; all maps {m['spearman_oriented']:+.2f})")
    for level in levels:
        ax.axhline(level, color="0.5", lw=0.8, ls="--")
    ax.axhline(0, color="0.2", lw=0.8)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel(f"{label} (the group)")
    ax.set_ylabel("oriented Spearman with the true map score\nwithin the group (+1 perfect)")
    ax.set_title(f"Ranking the maps with {label} held fixed", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    place_axes(fig, left=0.95, right=0.2, bottom=0.55, top=0.4)
    return save_figure(fig, path, tight_layout=False)
