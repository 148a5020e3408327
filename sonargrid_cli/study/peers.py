"""The peers across worlds: every model x fusion rule, its best map and its ground-free pick, in every case.

A sweep with several ``runs:`` (``configs/peers.yaml``) holds, per case (a world and a seed),
the maps of each model under each fusion rule (a *combination*). For each combination and
each truth (the task truth, ``TASK_TRUTHS``, and every static truth score, ``STATIC_TRUTHS``):

- **best**: the combination's best map by that truth: what a user with a ground map (or a
  robot's task to try each map on) would get, the combination's ceiling;
- **pick**: the map a ground-free measure picks among the combination's maps: what a user
  without a ground map gets. The measures: the one the project recommends
  (``study.recommendation.most_reliable`` on the bundled study's evidence) and the paper's
  own (``origin == "paper"`` in ``verdict.MEASURES``). The pick does not look at the truth
  (the first of equal measure values, in the sweep's order); a pick whose truth score is
  missing stays missing.

Across cases, the combinations are compared with a rule fixed before the peers study was
first run (and not changed after seeing its results):

- the **paired sign test** over the cases: for two combinations, each case where both have a
  value is a win for the better one (by the truth's direction), equal values are left out,
  and the two-sided exact binomial p of the wins against the losses (p = 1 with no unequal
  case). A difference is named only when p < ``ALPHA`` (0.05); otherwise the two are a
  **tie**. With 15 cases and no equal ones that takes at least 12 wins to 3.
- The sign test is chosen over a bootstrap of the differences because the truth scores have
  no common scale across worlds (a map score grows with the observable area: the hall's
  dwarfs the paper room's), so a mean difference would be the largest world's; the sign test
  asks only in how many cases one is better, and is checked by hand.
- The **order**: the mean rank of each combination among the combinations in each case (1 =
  the best; equal values share their mean rank; among those the selector covers: VSDNS picks
  under Bayes only, so its ranks are among fewer combinations than the best map's). The
  **leader** has the lowest mean rank (the first combination in the sweep's order among equal
  ones); every combination whose sign test against the leader is not significant is **tied
  with the leader**; the rest are *behind* (or *ahead*, should one win the test against the
  leader in spite of a higher mean rank).
- Beside the test, a descriptor of the margin against the seeds (it decides nothing): the
  worlds where every seed favours the one (``worlds_for``) or the other (``worlds_against``);
  a world whose seeds disagree counts for neither.
- Caveats, said with the results: the three seeds of a world share the world, so the 15
  cases are not independent draws (the test is the more confident for it), and many pairs are
  tested at 0.05 each without a correction for multiplicity (one in twenty ties would be
  called a difference by chance).

The paper's claim, proposed beats standard, is the same paired test between the two under
each fusion rule that has both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from .verdict import MEASURES, STATIC_TRUTHS, TASK_TRUTHS, Measure, Truth, true_rank

ALPHA = 0.05
BEST = "best"  # the selector of each combination's best map by the truth itself
TRUTHS: tuple[Truth, ...] = TASK_TRUTHS + STATIC_TRUTHS
PAPER_MEASURES: tuple[Measure, ...] = tuple(m for m in MEASURES if m.origin == "paper")
CLAIM = ("proposed", "standard")  # the paper's claim: the first beats the second


def combinations(results: pd.DataFrame) -> list[tuple[str, str]]:
    """The (model, fusion) pairs of the results without an error, in order of appearance."""
    if "model" not in results or "fusion" not in results:
        return []
    ok = results[results["error"].isna()] if "error" in results else results
    return list(dict.fromkeys(zip(ok["model"], ok["fusion"])))


def recommended_measure(columns) -> Measure | None:
    """The measure the project recommends for a run with these columns (``study.recommendation``),
    or None without the bundled study's evidence."""
    from .recommendation import most_reliable, read_evidence

    evidence = read_evidence()
    row = most_reliable(evidence, columns) if evidence is not None else None
    return None if row is None else next(m for m in MEASURES if m.key == row["judged"])


@dataclass(frozen=True)
class Selector:
    """How a combination's map is chosen: ``best`` by the truth, or a ground-free measure's pick."""

    key: str
    label: str
    kind: str  # "best", "recommended" or "paper"
    measure: Measure | None = None


def selectors(columns) -> list[Selector]:
    """Best, then the recommended measure's pick, then each of the paper's measures' (those the
    columns hold; the recommended measure once, even if it is the paper's)."""
    have = set(columns)
    out = [Selector(BEST, "best map", "best")]
    rec = recommended_measure(columns)
    if rec is not None:
        out.append(Selector(rec.key, f"pick of {rec.label}", "recommended", rec))
    out += [Selector(m.key, f"pick of {m.label}", "paper", m) for m in PAPER_MEASURES
            if all(c in have for c in m.needs) and (rec is None or m.key != rec.key)]
    return out


def _oriented(values: np.ndarray, higher_is_better: bool) -> np.ndarray:
    return values if higher_is_better else -values


def _pick(measure: Measure, rows: pd.DataFrame) -> int | None:
    """Position (in ``rows``) of the measure's pick: its best finite value, first of equals."""
    v = _oriented(measure.values(rows), measure.higher_is_better)
    finite = np.isfinite(v)
    return int(np.argmax(np.where(finite, v, -np.inf))) if finite.any() else None


def case_rows(frame: pd.DataFrame, case: str, chosen: Sequence[Selector]) -> list[dict]:
    """Per combination, truth and selector of one case's results: the chosen map's point, its raw
    truth value, and its rank by that truth among the combination's maps (1 = the best)."""
    ok = frame[frame["error"].isna()] if "error" in frame else frame
    truths = [t for t in TRUTHS if t.key in ok]
    rows = []
    for model, fusion in combinations(frame):
        g = ok[(ok["model"] == model) & (ok["fusion"] == fusion)]
        picks = {s.key: _pick(s.measure, g) for s in chosen if s.measure is not None}
        points = g["point"].to_numpy() if "point" in g else np.arange(len(g))
        for t in truths:
            raw = g[t.key].to_numpy(dtype=float)
            scores = _oriented(raw, t.higher_is_better)
            finite = np.isfinite(scores)
            if not finite.any():
                continue
            n = int(finite.sum())
            positions = {BEST: int(np.argmax(np.where(finite, scores, -np.inf)))}
            positions.update(picks)
            for s in chosen:
                pos = positions.get(s.key)
                if pos is None:
                    continue
                good = bool(np.isfinite(scores[pos]))
                rows.append({"case": case, "combination": f"{model}/{fusion}", "model": model, "fusion": fusion,
                             "truth": t.key, "selector": s.key, "selector_kind": s.kind, "point": int(points[pos]),
                             "value": float(raw[pos]), "rank_in_combination": true_rank(scores, pos) if good else None,
                             "n_maps": n})
    return rows


def sign_test(wins: int, losses: int) -> float:
    """Two-sided exact sign test: P(a split at least this uneven | each case a fair coin); 1 with none."""
    n = wins + losses
    if n == 0:
        return 1.0
    k = max(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k, n + 1)) / 2 ** n
    return min(1.0, 2.0 * tail)


def paired(a: np.ndarray, b: np.ndarray, higher_is_better: bool) -> dict:
    """Wins of ``a`` over ``b`` in the cases where both are finite, losses, equal cases, the sign
    test's p and the verdict: ``"a"``, ``"b"`` or ``"tie"`` (p >= ALPHA)."""
    both = np.isfinite(a) & np.isfinite(b)
    d = _oriented(a[both] - b[both], higher_is_better)
    wins, losses = int((d > 0).sum()), int((d < 0).sum())
    p = sign_test(wins, losses)
    verdict = "tie" if p >= ALPHA else ("a" if wins > losses else "b")
    return {"wins": wins, "losses": losses, "equal": int(both.sum()) - wins - losses, "p": p, "verdict": verdict}


def world_of(case: str) -> str:
    """The world of a case label (``world/seed-k``)."""
    return case.split("/", 1)[0]


def worlds(a: np.ndarray, b: np.ndarray, labels: Sequence[str], higher_is_better: bool) -> tuple[int, int]:
    """The worlds where every seed with both values favours ``a``, and those where every one favours
    ``b`` (``labels``: each case's world); a world with seeds either way, or equal, counts for neither."""
    d = _oriented(a - b, higher_is_better)
    keep = np.isfinite(d)
    by = pd.Series(d[keep]).groupby(np.asarray(labels)[keep], sort=False)
    return int(by.apply(lambda x: bool((x > 0).all())).sum()), int(by.apply(lambda x: bool((x < 0).all())).sum())


def _wide(g: pd.DataFrame) -> pd.DataFrame:
    """Cases x combinations of the chosen maps' truth values, combinations in the sweep's order."""
    order = list(dict.fromkeys(g["combination"]))
    return g.pivot(index="case", columns="combination", values="value")[order]


def across(rows: list[dict] | pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The cross-case comparison: one row per truth, selector and combination (cases, median and
    worst value, mean rank among the combinations, the sign test against the leader and the
    group: ``leader``, ``tie`` or ``behind``), and one row per truth, selector and pair of
    combinations (the sign test of the first against the second)."""
    frame = pd.DataFrame(rows)
    if frame.empty:
        return pd.DataFrame(), pd.DataFrame()
    directions = {t.key: t.higher_is_better for t in TRUTHS}
    table, pairs = [], []
    for (truth, selector), g in frame.groupby(["truth", "selector"], sort=False):
        higher = directions[truth]
        wide = _wide(g)
        values = wide.to_numpy(dtype=float)
        ranks = pd.DataFrame(_oriented(values, higher), index=wide.index, columns=wide.columns).rank(
            axis=1, ascending=False, method="average")
        mean_rank = ranks.mean(axis=0, skipna=True)
        combos = list(wide.columns)
        leader = min(combos, key=lambda c: (mean_rank[c], combos.index(c)))
        lead = wide[leader].to_numpy(dtype=float)
        labels = [world_of(c) for c in wide.index]
        kind = g["selector_kind"].iloc[0]
        for c in combos:
            v = wide[c].to_numpy(dtype=float)
            finite = v[np.isfinite(v)]
            test = paired(v, lead, higher)
            w_for, w_against = worlds(v, lead, labels, higher)
            group = "leader" if c == leader else ("tie" if test["verdict"] == "tie" else
                                                 "ahead" if test["verdict"] == "a" else "behind")
            worst = (finite.min() if higher else finite.max()) if finite.size else math.nan
            table.append({"truth": truth, "selector": selector, "selector_kind": kind, "combination": c,
                          "cases": int(finite.size), "median": float(np.median(finite)) if finite.size else math.nan,
                          "worst": float(worst), "mean_rank": float(mean_rank[c]), "leader": leader,
                          "wins_vs_leader": test["wins"], "losses_vs_leader": test["losses"],
                          "p_vs_leader": test["p"], "worlds_for_vs_leader": w_for,
                          "worlds_against_vs_leader": w_against, "group": group})
        for i, a in enumerate(combos):
            for b in combos[i + 1:]:
                va, vb = wide[a].to_numpy(dtype=float), wide[b].to_numpy(dtype=float)
                test = paired(va, vb, higher)
                w_a, w_b = worlds(va, vb, labels, higher)
                verdict = {"a": a, "b": b, "tie": "tie"}[test["verdict"]]
                pairs.append({"truth": truth, "selector": selector, "a": a, "b": b, **test, "verdict": verdict,
                              "worlds_a": w_a, "worlds_b": w_b})
    return pd.DataFrame(table), pd.DataFrame(pairs)


def claim(pairs: pd.DataFrame, first: str = CLAIM[0], second: str = CLAIM[1]) -> pd.DataFrame:
    """The paper's claim under each fusion rule with both models: per truth and selector, the sign
    test of ``first`` against ``second`` (wins are ``first``'s) and where the claim stands:
    ``holds`` (first significantly better), ``reversed`` (second significantly better) or ``tie``."""
    out = []
    if pairs.empty:
        return pd.DataFrame(out)
    for r in pairs.itertuples():
        for x, y, flip in ((r.a, r.b, False), (r.b, r.a, True)):
            mx, fx = x.split("/", 1)
            my, fy = y.split("/", 1)
            if mx == first and my == second and fx == fy:
                wins, losses = (r.losses, r.wins) if flip else (r.wins, r.losses)
                w_for, w_against = (r.worlds_b, r.worlds_a) if flip else (r.worlds_a, r.worlds_b)
                stands = "tie" if r.verdict == "tie" else ("holds" if r.verdict == x else "reversed")
                out.append({"fusion": fx, "truth": r.truth, "selector": r.selector, "wins": wins,
                            "losses": losses, "equal": r.equal, "p": r.p, "worlds_for": w_for,
                            "worlds_against": w_against, "claim": stands})
    return pd.DataFrame(out)
