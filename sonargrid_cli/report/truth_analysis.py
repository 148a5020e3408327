"""Where the true map is known: does a ground-free measure find good maps?

For each ground-free measure of the sweep (metrics.md: the paper's three and the
extra two) this computes its Spearman rank correlation with the true map score, the
regret of the set it picks, where that pick ranks by truth, and a verdict in plain
words computed from those numbers (nothing is hard-coded).
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import regret, spearman
from .run import Run
from .tables import point_params

#: The ground-free measures: column, name, whether higher is better, what it is.
MEASURES = (
    ("vsdns", "VSDNS", False, "mean per-cell standard deviation of the sensor-model values (paper, 1st approach)"),
    ("noise_mean", "derivative noise", False, "mean 8-neighbour absolute difference of the map (paper, 2nd approach)"),
    ("agreement", "two-run agreement", True, "agreement of the binary maps of two runs (paper, 3rd approach)"),
    ("entropy", "mean entropy", False, "mean cell entropy of the known cells (added)"),
    ("half_agreement", "half-log agreement", True, "agreement of the maps of the even and odd readings (added)"),
)
#: Truth scores besides the map score, checked for robustness of the ranking.
OTHER_TRUTHS = (("baron", "Baron correlation"), ("occupied_f1", "occupied F1"))

#: Oriented Spearman (positive = ranks like the truth) at and above which a measure "ranks well".
GOOD_RHO = 0.5
#: ... and below which it "does not rank the maps" at all.
WEAK_RHO = 0.2
#: A pick in this top fraction of the maps by true score counts as a good map.
GOOD_TOP = 0.10
FAIR_TOP = 0.25


def _f(v) -> float | None:
    v = float(v)
    return None if math.isnan(v) else v


def rank_of(scores: np.ndarray, position: int) -> int:
    """1-based rank by true score (1 = best) of the map at ``position``, among the scored maps."""
    s = scores[np.isfinite(scores)]
    return int(np.sum(s > scores[position])) + 1


def measure_rows(run: Run) -> list[dict]:
    """One dict per ground-free measure present in the results (needs ``map_score``)."""
    frame = run.results
    scores = frame["map_score"].to_numpy(dtype=float)
    n_scored = int(np.isfinite(scores).sum())
    rows = []
    for column, name, higher, what in MEASURES:
        if column not in frame:
            continue
        m = frame[column].to_numpy(dtype=float)
        if not (np.isfinite(m) & np.isfinite(scores)).any():
            continue
        rho = spearman(m, scores)
        sign = 1.0 if higher else -1.0
        picked, picked_score, best_score, loss = regret(m, scores, higher)
        rank = rank_of(scores, picked) if math.isfinite(picked_score) else None
        median = float(np.nanmedian(scores))
        others = {}
        for other, _ in OTHER_TRUTHS:
            if other in frame:
                others[other] = _f(sign * spearman(m, frame[other].to_numpy(dtype=float)))
        rows.append({
            "measure": column, "name": name, "higher_is_better": higher, "what": what,
            "spearman": _f(rho), "spearman_oriented": _f(sign * rho),
            "picked_point": int(frame["point"].iloc[picked]), "picked_params": point_params(run, picked),
            "picked_value": float(m[picked]), "picked_score": _f(picked_score), "best_score": _f(best_score),
            "regret": _f(loss), "regret_vs_median": _f(best_score - median),
            "picked_rank": rank, "n_scored": n_scored,
            "picked_top_fraction": None if rank is None else rank / n_scored,
            "oriented_spearman_other_truths": others,
        })
    return rows


def judge(row: dict) -> str:
    """One measure's verdict: ``finds good maps``, ``partly`` or ``does not find good maps``."""
    rho = row["spearman_oriented"]
    top = row["picked_top_fraction"]
    rho = -1.0 if rho is None else rho
    top = 1.0 if top is None else top
    if rho >= GOOD_RHO and top <= GOOD_TOP:
        return "finds good maps"
    if rho >= WEAK_RHO or top <= FAIR_TOP:
        return "partly"
    return "does not find good maps"


def truth_analysis(run: Run) -> dict | None:
    """Every measure against the truth, the best map, and the verdict; None without truth scores."""
    frame = run.results
    if "map_score" not in frame or not np.isfinite(frame["map_score"].to_numpy(dtype=float)).any():
        return None
    scores = frame["map_score"].to_numpy(dtype=float)
    best = int(np.nanargmax(scores))
    rows = measure_rows(run)
    for r in rows:
        r["verdict"] = judge(r)
    return {
        "best": {"point": int(frame["point"].iloc[best]), "params": point_params(run, best),
                 "map_score": float(scores[best]),
                 "median_map_score": float(np.nanmedian(scores)), "worst_map_score": float(np.nanmin(scores))},
        "measures": rows,
        "verdict": verdict_text(rows),
        "thresholds": {"good_rho": GOOD_RHO, "weak_rho": WEAK_RHO, "good_top": GOOD_TOP, "fair_top": FAIR_TOP},
    }


def _pct(fraction: float) -> str:
    return f"{100 * fraction:.0f}%"


def verdict_text(rows: list[dict]) -> str:
    """A short paragraph: which measure, if any, finds good maps, with the numbers behind it."""
    if not rows:
        return "No ground-free measure could be compared with the truth."
    good = [r for r in rows if r["verdict"] == "finds good maps"]
    partly = [r for r in rows if r["verdict"] == "partly"]
    ranked = sorted(rows, key=lambda r: -(r["spearman_oriented"] if r["spearman_oriented"] is not None else -9))
    top = ranked[0]

    def facts(r):
        rho = r["spearman_oriented"]
        rho_s = "n/a" if rho is None else f"{rho:+.2f}"
        rank = "n/a" if r["picked_rank"] is None else f"#{r['picked_rank']} of {r['n_scored']}"
        return f"{r['name']} (rank correlation with the truth {rho_s}; its pick is {rank} by true score)"

    if good:
        lead = ("Measured against the true map, " + ", ".join(facts(r) for r in good)
                + (" finds" if len(good) == 1 else " find") + " good maps: "
                + ("it ranks" if len(good) == 1 else "they rank") + " the maps much as the truth does and "
                + ("its" if len(good) == 1 else "their") + f" pick is in the best {_pct(GOOD_TOP)}.")
    elif partly:
        lead = "No ground-free measure finds good maps reliably."
    else:
        lead = ("No ground-free measure finds good maps: none ranks the maps like the truth "
                f"(best rank correlation {facts(top)}).")
    tail = ""
    if partly:
        tail += (f" Partly useful (rank correlation at least {WEAK_RHO:g}, or a pick in the best {_pct(FAIR_TOP)}): "
                 + ", ".join(facts(r) for r in partly) + ".")
    bad = [r for r in rows if r["verdict"] == "does not find good maps"]
    if bad:
        tail += " Not useful here: " + ", ".join(facts(r) for r in bad) + "."
    return lead + tail + (" A positive rank correlation means the measure orders the maps the way the true"
                          " map score does; +1 is perfect.")
