"""The numbers of the paper's tables from a sweep's results: Figure 7's bins, Tables 1 and 2,
the parameters' tendencies, and the best sets by the derivative and two-run measures.

Every function returns plain data (dicts and lists of floats), which the report
prints as tables and writes unchanged to ``summary.json``.
"""

from __future__ import annotations

import math

import numpy as np

from ..metrics import histogram_choice, mean_choice, minimum_choice, spearman
from .run import PARAMETER_LABELS, Run

#: |Spearman| of VSDNS against a parameter's values from which the report calls it a tendency.
TENDENCY_RHO = 0.3


def _f(v) -> float | None:
    """A JSON-safe float: None for NaN."""
    v = float(v)
    return None if math.isnan(v) else v


def value_range(values: np.ndarray) -> dict:
    """Min, step (None unless the values are equally spaced) and max of a parameter's values."""
    u = np.unique([float(f"{v:.12g}") for v in values[np.isfinite(values)]])
    if u.size == 0:
        return {"min": None, "step": None, "max": None, "values": []}
    step = None
    if u.size > 1:
        d = np.diff(u)
        if np.allclose(d, d[0], rtol=1e-6, atol=1e-12):
            step = float(f"{d[0]:.12g}")
    return {"min": float(u[0]), "step": step, "max": float(u[-1]), "values": [float(x) for x in u]}


def point_params(run: Run, position: int) -> dict:
    row = run.results.iloc[position]
    return {p: float(row[p]) for p in run.parameters}


def vsdns_tables(run: Run, bins: int) -> dict:
    """Figure 7's histogram, Table 1 (three choices) and Table 2 (the lowest bin's sets).

    Returns ``None`` when no point has a finite VSDNS.
    """
    frame = run.results
    if "vsdns" not in frame or not np.isfinite(frame["vsdns"].to_numpy(dtype=float)).any():
        return None
    values = frame["vsdns"].to_numpy(dtype=float)
    params = frame[list(run.parameters)].astype(float).reset_index(drop=True)
    choice = histogram_choice(values, params, bins)
    lowest = list(choice.rows)
    pos_min, pos_mean = minimum_choice(values), mean_choice(values)
    table1 = []
    for p in run.parameters:
        rng = value_range(params[p].to_numpy())
        table1.append({"parameter": p, "label": PARAMETER_LABELS.get(p, p), "min": rng["min"], "step": rng["step"],
                       "max": rng["max"], "histogram": choice.optimum[p],
                       "minimum": float(params[p].iloc[pos_min]), "mean": float(params[p].iloc[pos_mean])})
    bin_table = [{"bin": i + 1, "from": float(choice.bin_edges[i]), "to": float(choice.bin_edges[i + 1]),
                  "count": int(choice.counts[i])} for i in range(len(choice.counts))]
    t2 = frame.iloc[lowest][["point", *run.parameters, "vsdns"]].sort_values(["vsdns", "point"])
    table2 = [{"point": int(r["point"]), **{p: float(r[p]) for p in run.parameters}, "vsdns": float(r["vsdns"])}
              for _, r in t2.iterrows()]
    finite = values[np.isfinite(values)]
    return {
        "bins": int(bins),
        "n_values": int(finite.size),
        "n_missing": int(values.size - finite.size),
        "vsdns_min": float(finite.min()), "vsdns_max": float(finite.max()), "vsdns_mean": float(finite.mean()),
        "histogram": bin_table,
        "lowest_bin": {"from": float(choice.bin_edges[0]), "to": float(choice.bin_edges[1]),
                       "count": len(lowest)},
        "table1": table1,
        "choices": {
            "histogram": {"params": dict(choice.optimum), "point": None,
                          "vsdns": None},
            "minimum": {"params": point_params(run, pos_min), "point": int(frame["point"].iloc[pos_min]),
                        "vsdns": float(values[pos_min])},
            "mean": {"params": point_params(run, pos_mean), "point": int(frame["point"].iloc[pos_mean]),
                     "vsdns": float(values[pos_mean])},
        },
        "table2": table2,
    }


def tendencies(run: Run, column: str = "vsdns", lowest_points: list[int] | None = None) -> list[dict]:
    """How VSDNS moves with each free parameter: the paper's "stability test".

    For each parameter that takes several values: the mean and minimum VSDNS at each
    value, how many of the lowest bin's sets have it, and the Spearman correlation
    of the parameter with VSDNS over the sweep, read as a plain-language tendency.
    """
    frame = run.results
    out = []
    lowest = set(lowest_points or [])
    v = frame[column].to_numpy(dtype=float)
    for p in run.free_parameters:
        x = frame[p].to_numpy(dtype=float)
        per_value = []
        for value in np.unique(x[np.isfinite(x)]):
            sel = (x == value) & np.isfinite(v)
            in_low = int(sum(1 for pt in frame["point"][x == value] if int(pt) in lowest))
            per_value.append({"value": float(value), "n": int(sel.sum()),
                              "mean": _f(v[sel].mean()) if sel.any() else None,
                              "min": _f(v[sel].min()) if sel.any() else None, "in_lowest_bin": in_low})
        rho = spearman(x, v)
        if not math.isfinite(rho) or abs(rho) < TENDENCY_RHO:
            says = "no clear pattern"
        elif rho > 0:
            says = "lower values give lower VSDNS"
        else:
            says = "higher values give lower VSDNS"
        tied = run.tied_parameters.get(p)
        out.append({"parameter": p, "label": PARAMETER_LABELS.get(p, p), "spearman": _f(rho), "tendency": says,
                    "tied": tied, "per_value": per_value})
    return out


def tendency_sentence(rows: list[dict]) -> str:
    """The paper's style: "Lower values of P3, P5 and higher values of P2 give less VSDNS; ...". """
    lower = [r["label"] for r in rows if r["tendency"].startswith("lower") and not r["tied"]]
    higher = [r["label"] for r in rows if r["tendency"].startswith("higher") and not r["tied"]]
    none = [r["label"] for r in rows if r["tendency"] == "no clear pattern" and not r["tied"]]
    parts = []
    if lower:
        parts.append(f"lower values of {', '.join(lower)}")
    if higher:
        parts.append(f"higher values of {', '.join(higher)}")
    text = (" and ".join(parts) + " give lower VSDNS") if parts else "no parameter moves VSDNS clearly"
    if none:
        text += f", whereas {', '.join(none)} show{'s' if len(none) == 1 else ''} no clear pattern"
    tied = [f"{r['label']} (= {r['tied']})" for r in rows if r["tied"]]
    if tied:
        text += f"; tied: {', '.join(tied)}"
    text = text[0].upper() + text[1:]
    return text + f" (|Spearman| >= {TENDENCY_RHO} counts as a tendency)."


def best_by(run: Run, column: str, higher_is_better: bool) -> dict | None:
    """The set a ground-free measure calls best (Figure 9: noise; Figure 10: agreement)."""
    if column not in run.results:
        return None
    v = run.results[column].to_numpy(dtype=float)
    if not np.isfinite(v).any():
        return None
    pos = int(np.nanargmax(v) if higher_is_better else np.nanargmin(v))
    return {"measure": column, "higher_is_better": higher_is_better, "point": int(run.results["point"].iloc[pos]),
            "value": float(v[pos]), "params": point_params(run, pos)}


def params_text(params: dict, model: str) -> str:
    """``P1=0.02; P2=0.15; 2P3=2; P4=0.98; P5=15`` (the paper's captions), or the standard model's."""
    parts = []
    for k, v in params.items():
        if k == "p3" and model == "proposed":
            parts.append(f"P3={_g(v)} (2P3={_g(2 * v)})")
        else:
            parts.append(f"{PARAMETER_LABELS.get(k, k)}={_g(v)}")
    return "; ".join(parts)


def _g(v: float) -> str:
    return f"{float(v):.4g}"
