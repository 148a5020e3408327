"""The study's files: per-case rows, the cross-world table, a markdown verdict and a figure."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from .verdict import TASK_TRUTHS, TOP_FRACTION

TASK_LABELS = {t.key: t.label for t in TASK_TRUTHS}


def _num(v, fmt: str) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def verdict_markdown(table: pd.DataFrame, rows: pd.DataFrame, top: float = TOP_FRACTION) -> str:
    """The cross-world verdict as markdown: one line of conclusion, then the table and the cases."""
    n_cases = rows["case"].nunique()
    winners = table[table["generalises"]]
    if len(winners):
        lead = ("Within the best {:.0%} by observable map score, with the three truth scores agreeing, in every "
                "one of the {} cases: {}.".format(top, n_cases, ", ".join(winners["label"])))
    else:
        best = table.sort_values(["cases_within_top", "pick_top_worst"], ascending=[False, True]).iloc[0]
        lead = (f"No ground-free measure picks a map within the best {top:.0%} by observable map score in every "
                f"one of the {n_cases} cases. The closest, {best['label']}, does so in "
                f"{best['cases_within_top']} of {best['cases']}; its worst pick is in the best "
                f"{best['pick_top_worst']:.0%}.")
    split = table[(table["spearman_median"] > 0) & (table["cases_truths_agree"] < table["cases"] / 2)]
    if len(split):
        lead += (" The truth scores disagree for " + ", ".join(
            f"{r.label} (Spearman with the map score {r.spearman_median:+.2f}, with Baron "
            f"{_num(r.spearman_baron_median, '+.2f')}, with the occupied F1 {_num(r.spearman_occupied_f1_median, '+.2f')}; "
            f"the three agree in sign in {r.cases_truths_agree} of {r.cases} cases)" for r in split.itertuples())
                 + ": what the map score rewards there, Baron's correlation or the walls' F1 does not, so no "
                   "verdict that they find good maps.")
    lines = [lead, "",
             "| measure | from | Spearman median | Spearman worst | Spearman with Baron / F1, median "
             f"| pick: median top | pick: worst top | cases in best {top:.0%} | cases where the truths agree |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in table.sort_values("spearman_median", ascending=False).itertuples():
        lines.append(f"| {r.label} | {r.origin} | {_num(r.spearman_median, '+.2f')} | {_num(r.spearman_worst, '+.2f')}"
                     f" | {_num(r.spearman_baron_median, '+.2f')} / {_num(r.spearman_occupied_f1_median, '+.2f')}"
                     f" | {_num(r.pick_top_median, '.1%')} | {_num(r.pick_top_worst, '.1%')}"
                     f" | {r.cases_within_top} of {r.cases} | {r.cases_truths_agree} of {r.cases} |")
    lines += ["", "Spearman: rank correlation of the measure (oriented: +1 ranks as the truth does) with the "
              "observable map score over the sweep. Pick top: the true rank of the measure's pick as a fraction "
              "of the maps (0.1% is the best of 1440).", "", "Per case (Spearman / pick's true rank):", "",
              "| case | " + " | ".join(table["measure"]) + " |",
              "|---|" + "---|" * len(table)]
    for case, g in rows.groupby("case", sort=False):
        cells = {r.measure: f"{_num(r.spearman, '+.2f')} / #{r.pick_rank}" for r in g.itertuples()}
        lines.append(f"| {case} | " + " | ".join(cells.get(m, "") for m in table["measure"]) + " |")
    return "\n".join(lines) + "\n"


def pick_figure(table: pd.DataFrame, rows: pd.DataFrame, path: Path, top: float = TOP_FRACTION) -> Path:
    """Each measure's pick, as its true-rank fraction, in every case (log scale; lower is better)."""
    import matplotlib.pyplot as plt

    from ..render.maps import save_figure

    order = list(table.sort_values("pick_top_median")["measure"])
    labels = dict(zip(table["measure"], table["label"]))
    fig, ax = plt.subplots(figsize=(8, 0.45 * len(order) + 1.5), dpi=110)
    worlds = sorted({c.split("/")[0] for c in rows["case"]})
    markers = "osD^v<>ph*"
    for w_i, world in enumerate(worlds):
        sel = rows[rows["case"].str.startswith(world + "/")]
        ys = [order.index(m) for m in sel["measure"]]
        ax.scatter(sel["pick_top_fraction"], ys, marker=markers[w_i % len(markers)], label=world, alpha=0.75)
    ax.axvline(top, color="k", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_yticks(range(len(order)), [labels[m] for m in order], fontsize=8)
    ax.set_xlabel("true rank of the measure's pick / maps (lower is better; dashed: best 5%)")
    ax.legend(fontsize=7, loc="lower right")
    return save_figure(fig, path)


def task_markdown(table: pd.DataFrame, top: float = TOP_FRACTION) -> str:
    """The verdict against the task truth: per task, which static score predicts it best, and
    each ground-free measure's Spearman with it and the task rank of its pick."""
    lines = []
    for task, g in table.groupby("task", sort=False):
        label = TASK_LABELS.get(task, task)
        static = g[g["kind"] == "static"].sort_values("spearman_median", ascending=False)
        measures = g[g["kind"] == "measure"].sort_values("spearman_median", ascending=False)
        n_cases = int(g["cases"].max())
        winners = measures[measures["generalises"]]
        lead = [f"### Against {label} ({task})", ""]
        if len(static):
            best = static.iloc[0]
            lead.append(f"Of the static truth scores, {best['label']} predicts {label} best (Spearman median "
                        f"{_num(best['spearman_median'], '+.2f')}, worst {_num(best['spearman_worst'], '+.2f')}).")
        if len(winners):
            lead.append(f"Within the best {top:.0%} by {label} in every one of the {n_cases} cases: "
                        + ", ".join(winners["label"]) + ".")
        elif len(measures):
            best = measures.sort_values(["cases_within_top", "pick_top_worst"], ascending=[False, True]).iloc[0]
            lead.append(f"No ground-free measure picks a map within the best {top:.0%} by {label} in every one of "
                        f"the {n_cases} cases; the closest, {best['label']}, does so in {best['cases_within_top']} "
                        f"of {best['cases']} (worst pick in the best {best['pick_top_worst']:.0%}).")
        lines += lead + ["", "| judged | kind | Spearman median | Spearman worst | pick: median top | pick: worst top "
                         f"| cases in best {top:.0%} |", "|---|---|---|---|---|---|---|"]
        for r in pd.concat([static, measures]).itertuples():
            lines.append(f"| {r.label} | {'static truth' if r.kind == 'static' else r.origin} "
                         f"| {_num(r.spearman_median, '+.2f')} | {_num(r.spearman_worst, '+.2f')} "
                         f"| {_num(r.pick_top_median, '.1%')} | {_num(r.pick_top_worst, '.1%')} "
                         f"| {r.cases_within_top} of {r.cases} |")
        lines.append("")
    return "\n".join(lines)


def write_study(out_dir: Path, table: pd.DataFrame, rows: pd.DataFrame, task_table: pd.DataFrame | None = None,
                task_rows: pd.DataFrame | None = None) -> dict[str, Path]:
    """Write ``verdict.md``, ``verdict.json``, ``cases.csv``, ``measures.csv`` and ``picks.png``; with
    task truth columns in the results, ``task.csv`` and ``task_cases.csv`` too, and the verdict
    against the task truth first in ``verdict.md``."""
    paths = {"markdown": out_dir / "verdict.md", "json": out_dir / "verdict.json",
             "cases": out_dir / "cases.csv", "measures": out_dir / "measures.csv", "figure": out_dir / "picks.png"}
    has_task = task_table is not None and len(task_table) > 0
    markdown = verdict_markdown(table, rows)
    if has_task:
        markdown = ("## Against the task truth (what a robot can do with the map)\n\n" + task_markdown(task_table)
                    + "\n## Against the static truth (observable map score)\n\n" + markdown)
    paths["markdown"].write_text(markdown)
    paths["json"].write_text(json.dumps({"top_fraction": TOP_FRACTION, "measures": table.to_dict("records"),
                                         "cases": rows.to_dict("records"),
                                         "task": task_table.to_dict("records") if has_task else []},
                                        indent=1, default=float))
    rows.to_csv(paths["cases"], index=False)
    table.to_csv(paths["measures"], index=False)
    if has_task:
        paths["task"], paths["task_cases"] = out_dir / "task.csv", out_dir / "task_cases.csv"
        task_table.to_csv(paths["task"], index=False)
        task_rows.to_csv(paths["task_cases"], index=False)
    pick_figure(table, rows, paths["figure"])
    return paths
