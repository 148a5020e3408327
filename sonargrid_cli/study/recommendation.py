"""Which parameter set to use on a log without a ground map: the pick of the measure the study found
most reliable against the task truth, with how far that evidence carries.

The evidence is the bundled study's table against the task truth (``configs/data/study/task.csv``,
copied from ``docs/study/`` by ``docs/make_study_report.py``): per ground-free measure, the task
rank of its pick in each of the study's simulated cases. The most reliable measure is the one
whose pick was within the best 5% in the most cases, then the one with the best worst case.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..resources import CONFIGS_DIR
from ..study.verdict import MEASURES, TASK_TRUTHS, available

STUDY_EVIDENCE = CONFIGS_DIR / "data" / "study" / "task.csv"
#: The task the recommendation is judged by: a map is for localising in it first.
PRIMARY_TASK = "loc_rms_mm"


def read_evidence(path: Path = STUDY_EVIDENCE) -> pd.DataFrame | None:
    """The study's task table (None if it is not there: an install without the bundled study)."""
    try:
        return pd.read_csv(path)
    except (OSError, ValueError):
        return None


def most_reliable(evidence: pd.DataFrame, columns, task: str = PRIMARY_TASK) -> pd.Series | None:
    """The evidence row of the most reliable measure against ``task`` among those the results'
    ``columns`` can compute: most cases with the pick in the best 5%, then the best worst pick,
    then the best median pick."""
    have = {m.key for m in available(pd.DataFrame(columns=list(columns)))}
    rows = evidence[(evidence["task"] == task) & (evidence["kind"] == "measure") & evidence["judged"].isin(have)]
    if rows.empty:
        return None
    return rows.sort_values(["cases_within_top", "pick_top_worst", "pick_top_median"],
                            ascending=[False, True, True]).iloc[0]


def recommend(results: pd.DataFrame, evidence: pd.DataFrame | None, task: str = PRIMARY_TASK) -> dict | None:
    """The recommended point of a run's ``results`` and the study's evidence for it, or None
    (no evidence, or no measure of it in the results)."""
    if evidence is None:
        return None
    row = most_reliable(evidence, results.columns, task)
    if row is None:
        return None
    measure = next(m for m in MEASURES if m.key == row["judged"])
    values = measure.values(results)
    oriented = np.where(np.isfinite(values), values if measure.higher_is_better else -values, -np.inf)
    if not np.isfinite(oriented).any():
        return None
    pick = int(np.argmax(oriented))  # first of ties: the sweep's order, as the study picks
    task_label = next(t.label for t in TASK_TRUTHS if t.key == task)
    return {"measure": measure.key, "label": measure.label, "task": task, "task_label": task_label,
            "point": int(results["point"].iloc[pick]) if "point" in results else pick, "position": pick,
            "value": float(values[pick]), "cases": int(row["cases"]),
            "cases_within_top": int(row["cases_within_top"]), "pick_top_median": float(row["pick_top_median"]),
            "pick_top_worst": float(row["pick_top_worst"]), "spearman_median": float(row["spearman_median"])}


def recommendation_text(rec: dict) -> str:
    """The recommendation as a paragraph: the set, the measure, and how far the evidence carries."""
    worst = rec["pick_top_worst"]
    return (f"Recommended parameter set: point {rec['point']}, the pick of {rec['label']} ({rec['value']:.4g}), "
            f"the ground-free measure whose pick was most often among the best maps by {rec['task_label']} in "
            f"the bundled study: within the best 5% in {rec['cases_within_top']} of its {rec['cases']} simulated "
            f"cases, in the best {rec['pick_top_median']:.1%} in the median case and the best {worst:.1%} at worst "
            f"(Spearman with the task, median {rec['spearman_median']:+.2f}). That evidence comes from simulated "
            "worlds, not from your robot or building: it says which measure has found usable maps elsewhere, "
            "not that this map is good." + ("" if math.isfinite(worst) and worst <= 0.05 else
                                           " No measure found good maps in every case of the study."))
