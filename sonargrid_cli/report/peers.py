"""The peers' comparison in one run: every model under every fusion rule, scored against the truth.

For each model x rule of a sweep with several: its best map's observable truth score
(``map_score``), the score at its authors' default parameters, the ground-free
measures' picks with their true rank, a figure of the best maps side by side, and the
verdict computed from those numbers (which model and rule win, by how much, and where
the paper's claim, proposed beats standard, stands); where the results hold the task truth
and the other static scores, each combination's best map and picks by every one of them
(``study.peers.case_rows``, the rows the cross-world study compares). One run is one world
and one seed: it has no spread over seeds to hold a difference against, so it names no tie
and makes no claim; ``sonargrid study configs/study-peers.yaml`` does (``docs/peers/``).
"""

from __future__ import annotations

import math

import pandas as pd

from ..models import MODELS
from ..study.peers import BEST, TRUTHS, case_rows, combinations, selectors
from .document import Figure, Section, Table, Text

#: How each truth's values print in the tables (the rest: three significant decimals).
VALUE_FORMATS = {"map_score": ".1f", "loc_rms_mm": ".0f"}

__all__ = ["combinations", "compare", "truth_tables", "verdict", "peers_section"]


def _params(row: pd.Series, model: str) -> dict:
    return {p: float(row[p]) for p in MODELS[model].parameters if p in row and row[p] == row[p]}


def _is_default(row: pd.Series, model: str) -> bool:
    return all(p.default is None or (p.name in row and row[p.name] == p.default)
               for p in MODELS[model].parameter_specs)


def compare(results: pd.DataFrame) -> list[dict]:
    """One entry per model x rule: best and default scores, and each ground-free measure's pick (the
    recommended measure's and the paper's, ``study.peers.selectors``) with its true rank."""
    measures = [s.measure for s in selectors(results.columns) if s.measure is not None]
    out = []
    for model, fusion in combinations(results):
        rows = results[(results["model"] == model) & (results["fusion"] == fusion) & results["error"].isna()]
        rows = rows[rows["map_score"].notna()]
        if rows.empty:
            continue
        ranked = rows.sort_values("map_score", ascending=False, kind="mergesort")
        rank = {int(p): i + 1 for i, p in enumerate(ranked["point"])}
        best = ranked.iloc[0]
        default = rows[[_is_default(r, model) for _, r in rows.iterrows()]]
        picks = {}
        for m in measures:
            values = pd.Series(m.values(rows), index=rows.index)
            if values.isna().all():
                continue
            pick = rows.loc[values.idxmax() if m.higher_is_better else values.idxmin()]  # first of equals
            picks[m.key] = {"point": int(pick["point"]), "rank": rank[int(pick["point"])],
                            "map_score": float(pick["map_score"])}
        out.append({"model": model, "fusion": fusion, "points": len(rows),
                    "best_point": int(best["point"]), "best_score": float(best["map_score"]),
                    "best_params": _params(best, model),
                    "default_score": float(default["map_score"].iloc[0]) if len(default) else math.nan,
                    "picks": picks})
    return out


def truth_tables(results: pd.DataFrame) -> list[Table]:
    """Per selector (each combination's best map by the truth itself, then each ground-free pick),
    a table of combinations x truths: the chosen map's value, a pick's rank among the combination's
    maps beside it. Only the truths the results hold, and none when the map score is all they hold."""
    chosen = selectors(results.columns)
    rows = pd.DataFrame(case_rows(results, "run", chosen))
    if rows.empty or set(rows["truth"]) == {"map_score"}:
        return []
    truths = [t for t in TRUTHS if t.key in set(rows["truth"])]
    tables = []
    for s in chosen:
        g = rows[rows["selector"] == s.key]
        if g.empty:
            continue
        cells = {(r.combination, r.truth): (format(r.value, VALUE_FORMATS.get(r.truth, ".3f"))
                                            + ("" if s.key == BEST or pd.isna(r.rank_in_combination)
                                               else f" (#{int(r.rank_in_combination)})"))
                 for r in g.itertuples()}
        combos = list(dict.fromkeys(rows["combination"]))
        caption = ("Each combination's best map by each truth (lower is better for the localisation columns)"
                   if s.key == BEST else f"The map the {s.kind} measure {s.key} picks in each combination, "
                   "by each truth (its rank among the combination's maps)")
        tables.append(Table(caption, ("combination", *[t.key for t in truths]),
                            tuple((c, *[cells.get((c, t.key), "") for t in truths]) for c in combos)))
    return tables


def verdict(entries: list[dict]) -> str:
    """Which model and rule win, by how much, and where proposed-against-standard stands, from the numbers."""
    ordered = sorted(entries, key=lambda e: -e["best_score"])
    win, second = ordered[0], ordered[1] if len(ordered) > 1 else None
    text = (f"Best map over all: {win['model']} under {win['fusion']} (observable map score "
            f"{win['best_score']:.0f}")
    text += (f", {win['best_score'] - second['best_score']:.0f} above the runner-up, {second['model']} under "
             f"{second['fusion']}, {second['best_score']:.0f}). " if second else "). ")
    for fusion in dict.fromkeys(e["fusion"] for e in entries):
        by = {e["model"]: e for e in entries if e["fusion"] == fusion}
        if "proposed" in by and "standard" in by:
            p, s = by["proposed"], by["standard"]
            beats = p["best_score"] > s["best_score"]
            place = 1 + sum(e["best_score"] > p["best_score"] for e in by.values())
            text += (f"Under {fusion}, proposed {'beats' if beats else 'does not beat'} standard "
                     f"({p['best_score']:.0f} against {s['best_score']:.0f} at their best; "
                     f"{p['default_score']:.0f} against {s['default_score']:.0f} at their defaults) and ranks "
                     f"{place} of {len(by)} models. ")
    return (text + "This is one run (one world, one seed): no difference here is held against the spread over "
            "seeds, so none is a claim; the cross-world study (`sonargrid study configs/study-peers.yaml`, "
            "docs/peers/) names the ties.").strip()


def peers_section(run, source, figure_path, draw) -> Section | None:
    """The comparison section, or None when the results hold fewer than two model/fusion combinations;
    ``draw`` draws its figure (``drawing.Drawer.draw``) to ``figure_path(name)``."""
    if len(combinations(run.results)) < 2 or "map_score" not in run.results:
        return None
    entries = compare(run.results)
    if not entries:
        return None
    s = Section("peers", "Peers: every model under every fusion rule, against the true map")
    s.add(Text("Per model and fusion rule: the best map's observable map score, the score at the model's "
               "default parameters, and each ground-free measure's pick with its true rank among that "
               "combination's maps (1 = the best). HIMM uses its own sensor model (the acoustic axis), so "
               "its rows do not depend on the model named."))
    measures = list(dict.fromkeys(m for e in entries for m in e["picks"]))
    rows = tuple((e["model"], e["fusion"], e["points"], f"{e['best_score']:.1f}",
                  "" if math.isnan(e["default_score"]) else f"{e['default_score']:.1f}",
                  *[(f"{e['picks'][m]['map_score']:.1f} (#{e['picks'][m]['rank']})" if m in e["picks"] else "")
                    for m in measures]) for e in entries)
    s.add(Table("Best and default observable map score per model and rule; picks as score (true rank)",
                ("model", "fusion", "maps", "best", "default", *measures), rows))
    for table in truth_tables(run.results):
        s.add(table)
    models = list(dict.fromkeys(e["model"] for e in entries))
    s.add(Table("Where each model's default parameters come from (the 'default' column)", ("model", "defaults"),
                tuple((m, MODELS[m].sources()) for m in models if m in MODELS)))
    s.add(Text(verdict(entries), "verdict"))
    panels = [(f"{e['model']} / {e['fusion']}: {e['best_score']:.0f}",
               source.for_params(e["best_params"], e["model"], e["fusion"])) for e in entries]
    from .figures_sweep import maps_figure

    s.add(Figure(draw(maps_figure, panels, source.grid(), path=figure_path("peers_best_maps"), ncols=4,
                      panel_inches=3.0),
                 "The best map of each model under each rule (observable map score in the title)."))
    return s
