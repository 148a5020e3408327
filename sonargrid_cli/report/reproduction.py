"""Section: the paper's printed numbers beside ours, for a sweep of the paper's own kind.

Table 1 (columns 5-7), Table 2 and the Figure 9 and 10 picks, each computed with the
paper's literal VSDNS (``vsdns``) and with 0.1's variant (``vsdns_seen``) where it
matters, so a reader sees which reading of the paper reproduces it. The verdict
sentences are computed from the numbers: for each optimum, the largest gap between
a parameter of ours and the paper's, as a share of that parameter's swept range (0 is
the paper's set exactly).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..metrics import reproduction as rep
from .document import Section, Table, Text

LABELS = {"p1": "P1", "p2": "P2", "p3": "2·P3", "p4": "P4", "p5": "P5"}


def _shown(p: str, v: float) -> float:
    return 2 * v if p == "p3" else v  # the paper prints 2·P3


def _gap(frame: pd.DataFrame, paper: dict, ours: dict) -> tuple[float, str]:
    """The largest |ours - paper| over the parameters, as a share of the swept range, and where."""
    gaps = {}
    for p in rep.PARAMETERS:
        span = float(frame[p].max() - frame[p].min()) or 1.0
        gaps[p] = abs(paper[p] - ours[p]) / span
    worst = max(gaps, key=gaps.get)
    return gaps[worst], LABELS[worst]


def _gap_text(gap: float, where: str) -> str:
    return "exact" if gap < 1e-9 else f"{gap:.0%} ({where})"


def reproduction_section(results: pd.DataFrame, bins: int) -> Section | None:
    """The section, or None when the run is not a sweep of the paper's five parameters, or when
    its rule keeps no VSDNS (Dempster-Shafer, HIMM: the column is NaN)."""
    frame = results[results["error"].isna()] if "error" in results else results
    if not all(c in frame for c in (*rep.PARAMETERS, "vsdns")) or len(frame) < 2:
        return None
    finite = {c: int(np.isfinite(frame[c].to_numpy(dtype=float)).sum()) for c in ("vsdns", "vsdns_seen")
              if c in frame}
    if finite["vsdns"] < 2:
        return None
    s = Section("reproduction", "3b. The paper's numbers reproduced? (Tables 1 and 2, Figures 9 and 10)")
    s.add(Text("The paper defines VSDNS over an L x M x N array, one layer per reading, a reading leaving 0 in "
               "the cells it gives nothing (spec/metrics.md). `vsdns` is that literal reading; `vsdns_seen` "
               "(version 0.1's) takes the standard deviation over only the values that reached a cell. Each "
               "is set against the paper's printed values; the last column is the largest gap between a "
               "parameter of ours and the paper's, as a share of that parameter's swept range (exact: the "
               "paper's set). 2·P3 is shown as the paper prints it."))
    variants = [c for c in ("vsdns", "vsdns_seen") if finite.get(c, 0) >= 2]
    summary = []
    rows = []
    for column in variants:
        t1 = rep.table1(frame, column, bins)
        for rule, name in (("histogram", "col. 5: lowest-bin mean"), ("minimum", "col. 6: VSDNS minimum"),
                           ("mean", "col. 7: nearest mean VSDNS")):
            paper = dict(zip(rep.PARAMETERS, t1[f"paper_{rule}"]))
            ours = dict(zip(rep.PARAMETERS, t1[f"ours_{rule}"]))
            gap = _gap(frame, paper, ours)
            summary.append((column, name, gap[0]))
            rows.append((column, name, *(f"{_shown(p, paper[p]):.3g} / {_shown(p, ours[p]):.3g}"
                                         for p in rep.PARAMETERS), _gap_text(*gap)))
    s.add(Table("Table 1, columns 5-7: the paper's optimum / ours, per parameter.",
                ("measure", "rule", *(LABELS[p] for p in rep.PARAMETERS), "largest gap"), tuple(rows)))
    t2_rows = []
    for column in variants:
        ours = rep.table2(frame, column, bins)
        in_paper = int(ours["in_paper"].sum())
        t2_rows.append((column, len(ours), len(rep.PAPER_TABLE2), in_paper,
                        ", ".join(f"{v:g}: {n}" for v, n in ours["p5"].value_counts().sort_index().items()),
                        ", ".join(f"{v:g}: {n}" for v, n in ours["p2"].value_counts().sort_index().items())))
    paper2 = rep.paper_table2()
    t2_rows.append(("paper", len(paper2), len(paper2), len(paper2),
                    ", ".join(f"{v:g}: {n}" for v, n in paper2["p5"].value_counts().sort_index().items()),
                    ", ".join(f"{v:g}: {n}" for v, n in paper2["p2"].value_counts().sort_index().items())))
    s.add(Table("Table 2: the sets in the lowest of the histogram's bins, how many of the paper's 28 sets are "
                "among them, and how P5 and P2 are spread over them (value: sets).",
                ("measure", "sets in the lowest bin", "paper's sets", "paper's sets among ours", "P5", "P2"),
                tuple(t2_rows)))
    lit = rep.table2(frame, "vsdns", bins)
    paper_keys = {rep._key(r): r["vsdns"] for r in rep.PAPER_TABLE2}
    matched = [(paper_keys[rep._key(r)], r["vsdns"]) for _, r in lit.iterrows() if rep._key(r) in paper_keys]
    if len(matched) >= 3:
        a, b = np.array(matched).T
        from ..metrics import spearman

        s.add(Text(f"Of the paper's Table 2 sets found in our lowest bin (literal VSDNS), the Spearman of our "
                   f"values with the paper's is {spearman(a, b):+.3f}; ours are {np.median(a / b):.3g} times "
                   "lower in the median (the absolute scale depends on the log, the room and the grid)."))
    picks = rep.picks(frame)
    pick_rows = []
    for fig, pick in rep.PAPER_PICKS.items():
        if f"ours_{fig}" not in picks:
            continue
        paper = dict(zip(rep.PARAMETERS, picks[f"paper_{fig}"]))
        ours = dict(zip(rep.PARAMETERS, picks[f"ours_{fig}"]))
        gap = _gap(frame, paper, ours)
        summary.append((fig, pick["rule"], gap[0]))
        pick_rows.append((fig.replace("figure", "Figure "), pick["rule"],
                          *(f"{_shown(p, paper[p]):.3g} / {_shown(p, ours[p]):.3g}" for p in rep.PARAMETERS),
                          _gap_text(*gap)))
    if pick_rows:
        s.add(Table("Figures 9 and 10: the paper's set / the one our reading of its rule picks.",
                    ("figure", "rule", *(LABELS[p] for p in rep.PARAMETERS), "largest gap"), tuple(pick_rows)))
    def gaps(prefix):
        return "; ".join(f"{name} {_gap_text(g, '')}".replace(" ()", "") for col, name, g in summary
                         if col == prefix)

    figures = "; ".join(f"{name} {_gap_text(g, '')}".replace(" ()", "") for col, name, g in summary
                        if col.startswith("figure"))
    s.add(Text("Largest gap to the paper's set, as a share of the swept range: with the literal VSDNS "
               f"{gaps('vsdns')}; with the 0.1 variant {gaps('vsdns_seen')}"
               + (f"; the figure picks by the paper's rules read literally: {figures}" if figures else "") + ".",
               "verdict"))
    return s
