"""Does a ground-free measure find good maps in every world and seed? Pure functions over results.

For one case (a world and a seed) and one measure: its Spearman with the true map score
(oriented, so that +1 means it ranks the maps as the truth does), the true rank of the
set it picks (1 = the best map), that rank as a fraction of the maps scored, and the
regret. Across cases: the median and the worst of each. A measure *generalises* when its
pick is within the best ``TOP_FRACTION`` of the maps, by the true score, in every case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from ..metrics import spearman

TOP_FRACTION = 0.05
TRUTH = "map_score"
OTHER_TRUTHS = ("baron", "occupied_f1")


@dataclass(frozen=True)
class Truth:
    """A score of a map against the truth: a static score of its cells, or a task a robot does in it."""

    key: str
    label: str
    higher_is_better: bool
    kind: str  # "static" or "task"


#: The task truth (spec/metrics.md, "Task truth"): what a robot does with the map.
TASK_TRUTHS: tuple[Truth, ...] = (
    Truth("loc_rms_mm", "localisation RMS error", False, "task"),
    Truth("loc_lost", "localisation time lost", False, "task"),
    Truth("nav_success", "navigation success", True, "task"),
)
#: The static truth scores, beside the task truth: which predicts it best is itself a result.
STATIC_TRUTHS: tuple[Truth, ...] = (
    Truth("map_score", "map score", True, "static"),
    Truth("baron", "Baron's correlation", True, "static"),
    Truth("occupied_f1", "occupied F1", True, "static"),
    Truth("truth_auc", "ROC AUC", True, "static"),
    Truth("truth_ll", "log-likelihood", True, "static"),
)


def _column(name: str) -> Callable[[pd.DataFrame], np.ndarray]:
    return lambda frame: frame[name].to_numpy(dtype=float)


def _occupied_jaccard(frame):
    """Cells occupied in both runs over cells occupied in either: agreement on walls only."""
    both = frame["agree_occupied"].to_numpy(dtype=float)
    either = both + frame["disagree_occupied"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(either > 0, both / either, np.nan)


def _net_agreement(frame):
    """Cells equal in both runs minus cells unequal: agreement that also rewards known cells."""
    return frame["agree_positive"].to_numpy(dtype=float) - frame["agree_negative"].to_numpy(dtype=float)


@dataclass(frozen=True)
class Measure:
    """A ground-free measure of a sweep's results: a column, or a formula over columns."""

    key: str
    label: str
    higher_is_better: bool
    origin: str  # "paper", "0.1" (this project's reading) or "candidate" (tried in the study)
    needs: tuple[str, ...]
    values: Callable[[pd.DataFrame], np.ndarray]


def column_measure(key, label, higher, origin) -> Measure:
    return Measure(key, label, higher, origin, (key,), _column(key))


MEASURES: tuple[Measure, ...] = (
    column_measure("vsdns", "VSDNS (paper, literal)", False, "paper"),
    column_measure("vsdns_seen", "VSDNS over values seen (0.1)", False, "0.1"),
    column_measure("noise_known", "derivative / known cells (paper)", False, "paper"),
    column_measure("noise_mean", "derivative / cells (0.1)", False, "0.1"),
    column_measure("agreement", "two-run agreement, known cells (0.1)", True, "0.1"),
    column_measure("agreement_all", "two-run agreement, all cells (paper)", True, "paper"),
    column_measure("entropy", "mean entropy of known cells", False, "0.1"),
    column_measure("half_agreement", "even/odd half agreement", True, "0.1"),
    Measure("occupied_jaccard", "occupied-cell Jaccard of two runs", True, "candidate",
            ("agree_occupied", "disagree_occupied"), _occupied_jaccard),
    Measure("net_agreement", "equal minus unequal known cells of two runs", True, "candidate",
            ("agree_positive", "agree_negative"), _net_agreement),
    column_measure("heldout_auc", "held-out AUC of run b's readings", True, "held-out"),
    column_measure("heldout_ll", "held-out log-likelihood of run b's readings", True, "held-out"),
    column_measure("forward_ll", "forward-model log-likelihood of run b's ranges", True, "held-out"),
    column_measure("heldout_halves_auc", "held-out AUC, even/odd halves of one run", True, "held-out"),
    column_measure("forward_halves_ll", "forward-model log-likelihood, even/odd halves", True, "held-out"),
)


def available(frame: pd.DataFrame) -> list[Measure]:
    """The measures whose columns the results hold."""
    return [m for m in MEASURES if all(c in frame.columns for c in m.needs)]


def true_rank(scores: np.ndarray, position: int) -> int:
    """1-based rank (1 = best) by true score of the map at ``position``, among the finite scores."""
    finite = scores[np.isfinite(scores)]
    return int(np.sum(finite > scores[position])) + 1


def _f(v) -> float | None:
    v = float(v)
    return None if math.isnan(v) else v


def case_rows(frame: pd.DataFrame, case: str) -> list[dict]:
    """One row per available measure for one case's results (needs ``map_score``)."""
    scores = frame[TRUTH].to_numpy(dtype=float)
    n = int(np.isfinite(scores).sum())
    if n == 0:
        raise ValueError(f"{case}: no finite {TRUTH}: the study needs truth scores")
    best = float(np.nanmax(scores))
    rows = []
    for m in available(frame):
        v = m.values(frame)
        ok = np.isfinite(v) & np.isfinite(scores)
        if not ok.any():
            continue
        sign = 1.0 if m.higher_is_better else -1.0
        oriented = np.where(ok, sign * v, -np.inf)
        pick = int(np.argmax(oriented))  # first of ties: the sweep's order
        rank = true_rank(scores, pick)
        row = {"case": case, "measure": m.key, "label": m.label, "origin": m.origin,
               "spearman": _f(sign * spearman(v, scores)),
               "pick_point": int(frame["point"].iloc[pick]) if "point" in frame else pick,
               "pick_rank": rank, "n_maps": n, "pick_top_fraction": rank / n,
               "regret": best - float(scores[pick])}
        for other in OTHER_TRUTHS:
            if other in frame:
                o = frame[other].to_numpy(dtype=float)
                row[f"spearman_{other}"] = _f(sign * spearman(v, o))
                row[f"pick_rank_{other}"] = true_rank(o, pick) if np.isfinite(o[pick]) else None
        rows.append(row)
    return rows


def truths_agree(row: dict) -> bool:
    """The map score, Baron and F1 rank the maps the same way round for this measure (the
    oriented Spearman of each has one sign): spec/metrics.md asks that of a verdict."""
    signs = {row["spearman"] > 0}
    for other in OTHER_TRUTHS:
        v = row.get(f"spearman_{other}")
        if v is not None and not (isinstance(v, float) and math.isnan(v)):
            signs.add(v > 0)
    return row["spearman"] is not None and len(signs) == 1


def across(rows: list[dict], top: float = TOP_FRACTION) -> pd.DataFrame:
    """Per measure, over all cases: median and worst Spearman (with the map score; median with
    Baron and F1 too), median and worst pick rank fraction, how many cases put the pick within
    the best ``top``, in how many the three truth scores agree in sign, and whether the measure
    generalises: its pick within the best ``top`` and the truths agreeing, in every case."""
    frame = pd.DataFrame(rows)
    frame["truths_agree"] = [truths_agree(r) for r in rows]
    out = []
    for key, g in frame.groupby("measure", sort=False):
        rho = g["spearman"].astype(float)
        frac = g["pick_top_fraction"].astype(float)
        within = int((frac <= top).sum())
        agree = int(g["truths_agree"].sum())
        record = {"measure": key, "label": g["label"].iloc[0], "origin": g["origin"].iloc[0],
                  "cases": len(g), "spearman_median": float(rho.median()), "spearman_worst": float(rho.min())}
        for other in OTHER_TRUTHS:
            column = f"spearman_{other}"
            record[f"{column}_median"] = float(g[column].astype(float).median()) if column in g else math.nan
        record.update(pick_top_median=float(frac.median()), pick_top_worst=float(frac.max()),
                      cases_within_top=within, cases_truths_agree=agree,
                      generalises=within == len(g) and agree == len(g))
        out.append(record)
    return pd.DataFrame(out)


def _oriented(values: np.ndarray, higher_is_better: bool) -> np.ndarray:
    return values if higher_is_better else -values


def task_rows(frame: pd.DataFrame, case: str) -> list[dict]:
    """Against each task truth the results hold, one row per ground-free measure and per static
    score: its Spearman with the task score (oriented: +1 ranks the maps as the task does), the
    rank by the task of the map it picks (1 = the best), that rank as a fraction of the maps."""
    rows = []
    judged = [(m.key, m.label, "measure", m.origin, m.higher_is_better, m.values) for m in available(frame)]
    judged += [(t.key, t.label, "static", "truth", t.higher_is_better, _column(t.key))
               for t in STATIC_TRUTHS if t.key in frame]
    for task in TASK_TRUTHS:
        if task.key not in frame:
            continue
        scores = _oriented(frame[task.key].to_numpy(dtype=float), task.higher_is_better)
        n = int(np.isfinite(scores).sum())
        if n == 0:
            continue
        for key, label, kind, origin, higher, values in judged:
            v = _oriented(values(frame), higher)
            ok = np.isfinite(v) & np.isfinite(scores)
            if not ok.any():
                continue
            pick = int(np.argmax(np.where(ok, v, -np.inf)))  # first of ties: the sweep's order
            rank = true_rank(scores, pick)
            rows.append({"case": case, "task": task.key, "judged": key, "label": label, "kind": kind,
                         "origin": origin, "spearman": _f(spearman(v, scores)), "pick_rank": rank, "n_maps": n,
                         "pick_top_fraction": rank / n})
    return rows


def across_task(rows: list[dict], top: float = TOP_FRACTION) -> pd.DataFrame:
    """Per task truth and judged column (a measure or a static score), over all cases: median and
    worst Spearman, median and worst pick fraction, cases with the pick in the best ``top``, and
    whether it generalises (its pick in the best ``top`` in every case)."""
    if not rows:
        return pd.DataFrame()
    frame = pd.DataFrame(rows)
    out = []
    for (task, key), g in frame.groupby(["task", "judged"], sort=False):
        rho = g["spearman"].astype(float)
        frac = g["pick_top_fraction"].astype(float)
        within = int((frac <= top).sum())
        out.append({"task": task, "judged": key, "label": g["label"].iloc[0], "kind": g["kind"].iloc[0],
                    "origin": g["origin"].iloc[0], "cases": len(g), "spearman_median": float(rho.median()),
                    "spearman_worst": float(rho.min()), "pick_top_median": float(frac.median()),
                    "pick_top_worst": float(frac.max()), "cases_within_top": within,
                    "generalises": within == len(g)})
    return pd.DataFrame(out)
