"""The figure of ``sonargrid stats``: per-sonar no-echo shares and range quantiles of one
or two logs, and their echo share against the angle of incidence where known."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .figure import new_figure, save_figure


def save_stats_png(path: str | Path, tables: dict[str, pd.DataFrame],
                   incidence: dict[str, pd.DataFrame] | None = None, title: str | None = None) -> Path:
    """``tables``: log name -> :func:`~sonargrid_cli.analysis.stats.sonar_stats` table;
    ``incidence``: log name -> :func:`~sonargrid_cli.analysis.stats.incidence_stats` table."""
    incidence = {k: v for k, v in (incidence or {}).items() if v is not None}
    panels = 3 if incidence else 2
    fig = new_figure(4.6 * panels, 3.8)
    axes = fig.subplots(1, panels)
    names = list(tables)
    width = 0.8 / max(len(names), 1)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    sonars = sorted(set().union(*(t.index for t in tables.values())))
    x = np.arange(len(sonars))
    labels = []
    for s in sonars:
        mount = next((t.loc[s, "mount_deg"] for t in tables.values() if s in t.index), np.nan)
        labels.append(f"{s}\n({mount:g})")
    ax = axes[0]
    for j, name in enumerate(names):
        t = tables[name].reindex(sonars)
        ax.bar(x + (j - (len(names) - 1) / 2) * width, t["no_echo"], width, label=name, color=colours[j % 4])
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_xlabel("sonar (mount, deg)")
    ax.set_ylabel("share of no-echo readings")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7)
    ax = axes[1]
    for j, name in enumerate(names):
        t = tables[name].reindex(sonars)
        pos = x + (j - (len(names) - 1) / 2) * width
        c = colours[j % 4]
        ax.vlines(pos, t["q05_mm"] / 1000, t["q95_mm"] / 1000, color=c, lw=1)
        ax.bar(pos, (t["q75_mm"] - t["q25_mm"]) / 1000, width * 0.8, bottom=t["q25_mm"] / 1000,
               color=c, alpha=0.5, label=name)
        ax.plot(pos, t["q50_mm"] / 1000, "_", color="k", ms=8)
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_xlabel("sonar (mount, deg)")
    ax.set_ylabel("echo range (m): 5-25-50-75-95 %")
    if incidence:
        ax = axes[2]
        for j, name in enumerate(names):
            t = incidence.get(name)
            if t is None:
                continue
            ok = t["readings"] > 0
            ax.plot(t.index[ok] + 5, t["echo_share"][ok], "o-", color=colours[j % 4], label=name)
        ax.set_xlabel("incidence on the axis' first wall (deg, 10-deg bins)")
        ax.set_ylabel("echo share")
        ax.set_xlim(0, 90)
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    return save_figure(fig, path)
