"""Where the true map is known: does a ground-free measure find good maps?

For each ground-free measure of the sweep (metrics.md: the paper's three and the
extra two) this computes its Spearman rank correlation with the true map score, the
regret of the set it picks, where that pick ranks by truth, and a verdict in plain
words computed from those numbers (nothing is hard-coded).

Coverage, a confound: unknown cells (0.5) score 0 in the Martin-Moravec map score,
so a map with fewer known cells tends to score higher whatever its quality, and a
measure that merely prefers sparse maps correlates with the truth for that reason
alone. For each measure the analysis therefore also gives

- its Spearman with ``known_cells`` (the number of cells of map a other than 0.5);
- the partial Spearman with the map score controlling for ``known_cells``: rank the
  measure, the map score and known_cells; regress the measure's ranks and the
  score's ranks each linearly (least squares, with an intercept) on the ranks of
  known_cells; the Pearson correlation of the two residuals;
- the median, over the groups of equal cone width (P5 for the proposed model, beta
  for the standard one), of the Spearman with the map score within the group.

A measure whose partial correlation is much weaker than its raw one (below half of
it, or below ``WEAK_RHO``) is flagged, and the verdict says so.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import average_ranks, regret, spearman
from ..models import MODELS
from .run import PARAMETER_LABELS, Run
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
#: The coverage column controlled for, and the within-group parameter of each model (the cone width).
CONTROL = "known_cells"
GROUP_PARAMETER = {name: entry.cone_parameter for name, entry in MODELS.items()}
#: A partial correlation below this fraction of the raw one (or below WEAK_RHO) means "mostly coverage".
CONFOUND_FRACTION = 0.5
#: Groups with fewer finite pairs than this get no within-group Spearman.
MIN_GROUP = 3


def _f(v) -> float | None:
    v = float(v)
    return None if math.isnan(v) else v


def rank_of(scores: np.ndarray, position: int) -> int:
    """1-based rank by true score (1 = best) of the map at ``position``, among the scored maps."""
    s = scores[np.isfinite(scores)]
    return int(np.sum(s > scores[position])) + 1


def partial_spearman(x, y, z) -> float:
    """Spearman of ``x`` and ``y`` controlling for ``z`` (pairs with a NaN anywhere dropped).

    The ranks of ``x`` and ``y`` (average ranks for ties) are each regressed linearly,
    with an intercept, on the ranks of ``z``; the result is the Pearson correlation of
    the two residuals. NaN when fewer than three triples remain or a residual is zero.
    """
    x, y, z = (np.asarray(v, dtype=float) for v in (x, y, z))
    keep = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    if keep.sum() < 3:
        return float("nan")
    rx, ry, rz = (average_ranks(v[keep]) for v in (x, y, z))
    dz = rz - rz.mean()
    szz = float(dz @ dz)

    def residual(r):
        d = r - r.mean()
        return d - (float(d @ dz) / szz) * dz if szz > 0 else d

    ex, ey = residual(rx), residual(ry)
    sxx, syy = float(ex @ ex), float(ey @ ey)
    if sxx <= 1e-12 * len(ex) or syy <= 1e-12 * len(ey):
        return float("nan")
    return float(np.clip(float(ex @ ey) / math.sqrt(sxx * syy), -1.0, 1.0))


def within_groups(m: np.ndarray, scores: np.ndarray, groups: np.ndarray, sign: float) -> dict:
    """Oriented Spearman of a measure with the score inside each group of equal ``groups`` value."""
    rows = []
    for value in np.unique(groups[np.isfinite(groups)]):
        sel = (groups == value) & np.isfinite(m) & np.isfinite(scores)
        rho = spearman(m[sel], scores[sel]) if sel.sum() >= MIN_GROUP else float("nan")
        rows.append({"value": float(value), "n": int(sel.sum()), "spearman_oriented": _f(sign * rho)})
    rhos = [r["spearman_oriented"] for r in rows if r["spearman_oriented"] is not None]
    return {"groups": rows, "n_groups": len(rhos),
            "median_oriented": float(np.median(rhos)) if rhos else None,
            "min_oriented": min(rhos) if rhos else None, "max_oriented": max(rhos) if rhos else None}


def confounded(rho: float | None, partial: float | None) -> bool:
    """True when a measure that ranks at least weakly owes it mostly to coverage."""
    if rho is None or partial is None or rho < WEAK_RHO:
        return False
    return partial < CONFOUND_FRACTION * rho or partial < WEAK_RHO


def measure_rows(run: Run) -> list[dict]:
    """One dict per ground-free measure present in the results (needs ``map_score``)."""
    frame = run.results
    scores = frame["map_score"].to_numpy(dtype=float)
    n_scored = int(np.isfinite(scores).sum())
    known = frame[CONTROL].to_numpy(dtype=float) if CONTROL in frame else None
    group_by = GROUP_PARAMETER.get(run.model)
    groups = frame[group_by].to_numpy(dtype=float) if group_by in frame else None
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
        coverage = {"spearman_known_cells": None, "spearman_known_cells_oriented": None,
                    "partial_spearman": None, "partial_spearman_oriented": None}
        if known is not None:
            rk, part = _f(spearman(m, known)), _f(partial_spearman(m, scores, known))
            coverage = {"spearman_known_cells": rk, "spearman_known_cells_oriented": None if rk is None else sign * rk,
                        "partial_spearman": part, "partial_spearman_oriented": None if part is None else sign * part}
        within = None
        if groups is not None:
            within = {"parameter": group_by, **within_groups(m, scores, groups, sign)}
        rows.append({
            "measure": column, "name": name, "higher_is_better": higher, "what": what,
            "spearman": _f(rho), "spearman_oriented": _f(sign * rho),
            "picked_point": int(frame["point"].iloc[picked]), "picked_params": point_params(run, picked),
            "picked_value": float(m[picked]), "picked_score": _f(picked_score), "best_score": _f(best_score),
            "regret": _f(loss), "regret_vs_median": _f(best_score - median),
            "picked_rank": rank, "n_scored": n_scored,
            "picked_top_fraction": None if rank is None else rank / n_scored,
            "oriented_spearman_other_truths": others,
            **coverage,
            "within_group": within,
            "coverage_confounded": confounded(_f(sign * rho), coverage["partial_spearman_oriented"]),
        })
    return rows


def truths_disagree(row: dict) -> list[str]:
    """The other truth scores (Baron, F1) whose oriented Spearman with the measure has the other sign
    than the map score's: a verdict needs all three to agree (spec/metrics.md)."""
    rho = row["spearman_oriented"]
    if rho is None:
        return []
    return [name for key, name in OTHER_TRUTHS
            if (v := (row.get("oriented_spearman_other_truths") or {}).get(key)) is not None and (v > 0) != (rho > 0)]


def judge(row: dict) -> str:
    """One measure's verdict: ``finds good maps``, ``partly``, ``does not find good maps``, or
    ``truth scores disagree`` when the map score says it helps and Baron or F1 says otherwise."""
    rho = row["spearman_oriented"]
    top = row["picked_top_fraction"]
    rho = -1.0 if rho is None else rho
    top = 1.0 if top is None else top
    if rho >= GOOD_RHO and top <= GOOD_TOP:
        verdict = "finds good maps"
    elif rho >= WEAK_RHO or top <= FAIR_TOP:
        verdict = "partly"
    else:
        return "does not find good maps"
    return "truth scores disagree" if truths_disagree(row) else verdict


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
    control = None
    if CONTROL in frame:
        known = frame[CONTROL].to_numpy(dtype=float)
        control = {"column": CONTROL, "map_score_spearman": _f(spearman(known, scores)),
                   "min": _f(np.nanmin(known)), "max": _f(np.nanmax(known)),
                   "group_parameter": GROUP_PARAMETER.get(run.model),
                   "method": "partial Spearman: the ranks of the measure and of the map score are each regressed "
                             "linearly (with an intercept) on the ranks of known_cells; Pearson correlation of the "
                             "residuals"}
    return {
        "best": {"point": int(frame["point"].iloc[best]), "params": point_params(run, best),
                 "map_score": float(scores[best]),
                 "median_map_score": float(np.nanmedian(scores)), "worst_map_score": float(np.nanmin(scores))},
        "measures": rows,
        "verdict": verdict_text(rows),
        "control": control,
        "thresholds": {"good_rho": GOOD_RHO, "weak_rho": WEAK_RHO, "good_top": GOOD_TOP, "fair_top": FAIR_TOP,
                       "confound_fraction": CONFOUND_FRACTION},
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
        part = r.get("partial_spearman_oriented")
        cover = ""
        if part is not None and r.get("coverage_confounded"):
            k = r.get("spearman_known_cells_oriented") or 0.0
            cover = (f", but mostly because it prefers maps with {'fewer' if k < 0 else 'more'} known cells "
                     f"(partial {part:+.2f})")
        elif part is not None:
            cover = f", partial {part:+.2f}"
        w = r.get("within_group") or {}
        if w.get("median_oriented") is not None and (
                r.get("coverage_confounded") or (rho is not None and rho >= WEAK_RHO and w["min_oriented"] < WEAK_RHO)):
            label = PARAMETER_LABELS.get(w["parameter"], w["parameter"])
            cover += (f"; within groups of equal {label} from {w['min_oriented']:+.2f} to {w['max_oriented']:+.2f},"
                      f" median {w['median_oriented']:+.2f}")
        return f"{r['name']} (rank correlation with the truth {rho_s}{cover}; its pick is {rank} by true score)"

    if good:
        lead = ("Measured against the true map, " + ", ".join(facts(r) for r in good)
                + (" finds" if len(good) == 1 else " find") + " good maps: "
                + ("it ranks" if len(good) == 1 else "they rank") + " the maps much as the truth does and "
                + ("its" if len(good) == 1 else "their") + f" pick is in the best {_pct(GOOD_TOP)}.")
    elif partly:
        lead = "No ground-free measure finds good maps reliably."
    elif any(r["verdict"] == "truth scores disagree" for r in rows):
        lead = "No ground-free measure finds good maps by all three truth scores."
    else:
        lead = ("No ground-free measure finds good maps: none ranks the maps like the truth "
                f"(best rank correlation {facts(top)}).")
    tail = ""
    if partly:
        tail += (f" Partly useful (rank correlation at least {WEAK_RHO:g}, or a pick in the best {_pct(FAIR_TOP)}): "
                 + ", ".join(facts(r) for r in partly) + ".")
    split = [r for r in rows if r["verdict"] == "truth scores disagree"]
    if split:
        def split_facts(r):
            others = r["oriented_spearman_other_truths"]
            parts = ", ".join(f"{name} {others[key]:+.2f}" for key, name in OTHER_TRUTHS if others.get(key) is not None)
            return f"{r['name']} (map score {r['spearman_oriented']:+.2f}; {parts})"

        tail += (" The truth scores disagree, so no verdict for: " + ", ".join(split_facts(r) for r in split)
                 + ": the map score ranks its maps one way and "
                 + " or ".join(sorted({n for r in split for n in truths_disagree(r)})) + " the other.")
    bad = [r for r in rows if r["verdict"] == "does not find good maps"]
    if bad:
        tail += " Not useful here: " + ", ".join(facts(r) for r in bad) + "."
    confound = [r for r in rows if r.get("coverage_confounded")]
    if confound:
        names = ", ".join(r["name"] for r in confound)
        tail += (f" Caution: unknown cells score 0 in the map score, so maps with fewer known cells score higher;"
                 f" {names} {'ranks' if len(confound) == 1 else 'rank'} the maps like the truth mostly through"
                 " that coverage, not through the quality of the known cells.")
    return lead + tail + (" A positive rank correlation means the measure orders the maps the way the true"
                          " map score does; +1 is perfect; the partial one is the same with the number of known"
                          " cells held fixed (their ranks regressed out).")
