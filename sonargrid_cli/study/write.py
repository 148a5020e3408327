"""The study's files: per-case rows, the cross-world table, a markdown verdict and a figure."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import peers
from .verdict import TASK_TRUTHS, TOP_FRACTION

TASK_LABELS = {t.key: t.label for t in TASK_TRUTHS}
TRUTH_LABELS = {t.key: t.label for t in peers.TRUTHS}
#: How each truth's values print (the rest: three decimals).
VALUE_FORMATS = {"map_score": ".0f", "loc_rms_mm": ".0f"}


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
    from ..render.figure import new_figure, save_figure

    order = list(table.sort_values("pick_top_median")["measure"])
    labels = dict(zip(table["measure"], table["label"]))
    fig = new_figure(8, 0.45 * len(order) + 1.5)
    ax = fig.add_subplot()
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


def _test(wins, losses, p, w_for, w_against) -> str:
    test = f"{wins}-{losses}, p {p:.2g}" if p < 0.01 else f"{wins}-{losses}, p {p:.2f}"
    return f"{test}; worlds {w_for}-{w_against}"


def _group(r) -> str:
    """A combination's place against the leader: leader, tie, behind or ahead, with the sign test."""
    if r.group == "leader":
        return "**leader**"
    test = _test(r.wins_vs_leader, r.losses_vs_leader, r.p_vs_leader, r.worlds_for_vs_leader,
                 r.worlds_against_vs_leader)
    return f"{r.group} ({test})"


def _ties(sel: pd.DataFrame) -> str:
    """The combinations tied with the leader, or, when they are most of them, those that are not."""
    tied = list(sel.loc[sel["group"] == "tie", "combination"])
    apart = list(sel.loc[~sel["group"].isin(["tie", "leader"]), "combination"])
    if len(tied) <= len(apart):
        return ", ".join(tied) or "none"
    return "all but " + ", ".join(f"{c} ({g})" for c, g in zip(apart, sel.loc[~sel["group"].isin(["tie", "leader"]),
                                                                            "group"])) if apart else "all the others"


def _claim_cell(r) -> str:
    return (f"{'**' + r.claim + '**' if r.claim != 'tie' else 'tie'} "
            f"({_test(r.wins, r.losses, r.p, r.worlds_for, r.worlds_against)})")


def peers_markdown(table: pd.DataFrame, claims: pd.DataFrame, rows: pd.DataFrame) -> str:
    """The peers' cross-case comparison as markdown: how it was judged, where the paper's claim
    stands, the leaders and their ties per truth, then per truth every combination's best map and
    picks (median and worst over the cases, mean rank, group against the leader)."""
    n_cases = rows["case"].nunique()
    selectors = list(dict.fromkeys(table["selector"]))
    kinds = dict(zip(table["selector"], table["selector_kind"]))
    names = {s: ("best map" if s == peers.BEST else f"pick of {s}") for s in selectors}
    rec = [s for s in selectors if kinds[s] == "recommended"]
    paper = [s for s in selectors if kinds[s] == "paper"]
    lines = [
        f"{n_cases} cases (every world and seed of the study). Per model x fusion rule (a combination) and per "
        "truth: its **best map** by that truth (what a user with a ground map gets: the combination's ceiling) "
        "and the map a ground-free measure **picks** among the combination's maps (what a user without one "
        "gets): " + (f"the project's recommended measure (`{rec[0]}`, `study/recommendation.py`), " if rec else "")
        + "the paper's measures (" + ", ".join(f"`{s}`" for s in paper) + "). A measure a fusion rule does not "
        "compute (VSDNS under Dempster-Shafer and HIMM) picks nothing there.",
        "",
        f"How the combinations are compared (fixed before the results were seen, `sonargrid_cli/study/peers.py`): "
        f"a paired two-sided exact sign test over the cases (each case where both have a value is a win for the "
        f"better, equal values left out); a difference is named only at p < {peers.ALPHA}, else it is a **tie**. "
        f"Order: the mean rank among the combinations per case (1 = best); the leader has the lowest, and every "
        f"combination the sign test cannot separate from it is tied with it. Cells read `wins-losses` of the row "
        f"against the leader, then `worlds for-against`: the worlds where every seed favours the row, "
        f"and those where every one favours the other (a margin against the seeds' spread, beside the test; it decides "
        f"nothing). Caveats: the seeds of a world share the world, so the cases are not independent "
        f"draws, and every pair is tested at {peers.ALPHA} without a correction for the number of tests.",
        ""]
    if not claims.empty:
        lines += ["### The paper's claim: proposed beats standard", "",
                  "Per fusion rule with both models, the sign test of proposed against standard (wins are "
                  "proposed's): **holds** (proposed better), **reversed** (standard better) or tie.", "",
                  "| truth | fusion | " + " | ".join(names[s] for s in selectors) + " |",
                  "|---|---|" + "---|" * len(selectors)]
        for (truth, fusion), g in claims.groupby(["truth", "fusion"], sort=False):
            cells = {r.selector: _claim_cell(r) for r in g.itertuples()}
            lines.append(f"| {TRUTH_LABELS.get(truth, truth)} | {fusion} | "
                         + " | ".join(cells.get(s, "n/a") for s in selectors) + " |")
        best = claims[claims["selector"] == peers.BEST]
        counts = best["claim"].value_counts()
        lines += ["", f"At their best maps the claim holds in {counts.get('holds', 0)} of {len(best)} truth x rule "
                  f"comparisons, is reversed in {counts.get('reversed', 0)} and is a tie in {counts.get('tie', 0)}."]
        for s in rec:
            picked = claims[claims["selector"] == s]
            counts = picked["claim"].value_counts()
            lines.append(f"At the recommended measure's picks: holds in {counts.get('holds', 0)} of {len(picked)}, "
                         f"reversed in {counts.get('reversed', 0)}, tie in {counts.get('tie', 0)}.")
        lines.append("")
    main = [s for s in selectors if kinds[s] in ("best", "recommended")]
    lines += ["### The leaders and their ties", "",
              "The leader by each truth, and the combinations tied with it, at their best maps"
              + (" and at the recommended measure's picks" if rec else "") + " (the paper's measures' picks: in "
              "the tables per truth below).", "",
              "| truth | " + " | ".join(f"{names[s]}: leader | tied with it" for s in main) + " |",
              "|---|" + "---|---|" * len(main)]
    for truth, g in table.groupby("truth", sort=False):
        cells = []
        for s in main:
            sel = g[g["selector"] == s]
            if sel.empty:
                cells += ["n/a", ""]
                continue
            cells += [sel["leader"].iloc[0], _ties(sel)]
        lines.append(f"| {TRUTH_LABELS.get(truth, truth)} | " + " | ".join(cells) + " |")
    lines.append("")
    for truth, g in table.groupby("truth", sort=False):
        t = next(t for t in peers.TRUTHS if t.key == truth)
        fmt = VALUE_FORMATS.get(truth, ".3f")
        lines += [f"### {t.label} (`{truth}`, {'higher' if t.higher_is_better else 'lower'} is better)", "",
                  "Median / worst over the cases, mean rank among the combinations, place against the leader "
                  "(the paper's measures' picks: median / worst, place).", "",
                  "| combination | " + " | ".join(f"{names[s]}: median / worst | rank | against the leader"
                                                 for s in main)
                  + "".join(f" | {names[s]}" for s in paper) + " |",
                  "|---|" + "---|---|---|" * len(main) + "---|" * len(paper)]
        by = {s: g[g["selector"] == s].set_index("combination") for s in selectors}
        order = by[peers.BEST].sort_values("mean_rank").index if peers.BEST in by else g["combination"].unique()
        for c in order:
            cells = []
            for s in main:
                if c not in by[s].index:
                    cells += ["n/a", "", ""]
                    continue
                r = by[s].loc[c]
                cells += [f"{_num(r['median'], fmt)} / {_num(r['worst'], fmt)}", f"{r['mean_rank']:.1f}", _group(r)]
            for s in paper:
                if c not in by[s].index:
                    cells.append("n/a")
                    continue
                r = by[s].loc[c]
                cells.append(f"{_num(r['median'], fmt)} / {_num(r['worst'], fmt)}, {r['group']}")
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def peers_figure(table: pd.DataFrame, path: Path) -> Path:
    """Per truth, each combination's mean rank among the combinations over the cases: its best map
    (circle) and the recommended measure's pick (diamond); filled where the row is the leader or tied
    with it. (The paper's measures are left out: VSDNS exists under Bayes only, so its ranks are
    among fewer combinations and would not compare.)"""
    from ..render.figure import new_figure, save_figure

    truths = list(dict.fromkeys(table["truth"]))
    selectors = list(dict.fromkeys(table.loc[table["selector_kind"].isin(["best", "recommended"]), "selector"]))
    combos = list(dict.fromkeys(table["combination"]))
    ncols = min(4, len(truths))
    nrows = math.ceil(len(truths) / ncols)
    fig = new_figure(3.2 * ncols, 0.28 * len(combos) * nrows + 1.2 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharey=True)
    markers = "oD^vsP*X"
    for ax, truth in zip(axes.flat, truths):
        g = table[table["truth"] == truth]
        for k, s in enumerate(selectors):
            sel = g[g["selector"] == s].set_index("combination")
            ys = [combos.index(c) for c in sel.index]
            lead = sel["group"].isin(["leader", "tie"]).to_numpy()
            colour = f"C{k}"
            ax.scatter(sel["mean_rank"][lead], np.asarray(ys)[lead], marker=markers[k % len(markers)], color=colour,
                       label=("best map" if s == peers.BEST else f"pick: {s}"), s=28)
            ax.scatter(sel["mean_rank"][~lead], np.asarray(ys)[~lead], marker=markers[k % len(markers)],
                       facecolors="none", edgecolors=colour, s=28)
        ax.set_title(TRUTH_LABELS.get(truth, truth), fontsize=9)
        ax.set_yticks(range(len(combos)), combos, fontsize=7)
        ax.set_xlabel("mean rank (1 = best)", fontsize=8)
        ax.grid(axis="x", lw=0.3)
    for ax in list(axes.flat)[len(truths):]:
        ax.axis("off")
    axes.flat[0].invert_yaxis()  # the first combination on top (the y axis is shared)
    axes.flat[0].legend(fontsize=6, loc="lower right")
    fig.suptitle("Peers across the cases: filled = the leader or tied with it (sign test, p >= 0.05)", fontsize=9)
    return save_figure(fig, path)


def write_study(out_dir: Path, table: pd.DataFrame, rows: pd.DataFrame, task_table: pd.DataFrame | None = None,
                task_rows: pd.DataFrame | None = None, peer_rows: pd.DataFrame | None = None) -> dict[str, Path]:
    """Write ``verdict.md``, ``verdict.json``, ``cases.csv``, ``measures.csv`` and ``picks.png``; with
    task truth columns in the results, ``task.csv`` and ``task_cases.csv`` too, and the verdict
    against the task truth first in ``verdict.md``; with a sweep of several model x fusion runs
    (``peer_rows``), the peers' comparison: ``peers.md``, ``peers.csv`` (per truth, selector and
    combination), ``peers_pairs.csv`` (every pair's sign test), ``peers_claim.csv``,
    ``peers_cases.csv`` (per case) and ``peers.png``."""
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
    if peer_rows is not None and len(peer_rows):
        peer_table, pairs = peers.across(peer_rows)
        claims = peers.claim(pairs)
        paths.update(peers=out_dir / "peers.md", peers_table=out_dir / "peers.csv",
                     peers_pairs=out_dir / "peers_pairs.csv", peers_claim=out_dir / "peers_claim.csv",
                     peers_cases=out_dir / "peers_cases.csv", peers_figure=out_dir / "peers.png")
        paths["peers"].write_text(peers_markdown(peer_table, claims, peer_rows))
        peer_table.to_csv(paths["peers_table"], index=False)
        pairs.to_csv(paths["peers_pairs"], index=False)
        claims.to_csv(paths["peers_claim"], index=False)
        peer_rows.to_csv(paths["peers_cases"], index=False)
        peers_figure(peer_table, paths["peers_figure"])
    return paths
