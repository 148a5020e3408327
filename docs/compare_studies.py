"""The verdict of the calibrated study beside the bundled one: does the fitted echo model change it?

Reads the tables the two studies' reports wrote (``docs/study/`` and ``docs/study-calibrated/``:
``task.csv`` against the task truth, ``measures.csv`` against the map score) and writes
``docs/study/calibrated.md``: per task, each ground-free measure's Spearman median and how
many cases its pick lies in the best 5 %, in both studies, and which measure comes first in
each. Nothing is recomputed: rerun the studies (``docs/make_study_report.py``) to change it.

    python docs/compare_studies.py [--out docs/study/calibrated.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

DOCS = Path(__file__).resolve().parent
STUDIES = {"present": DOCS / "study", "calibrated": DOCS / "study-calibrated"}
TASKS = {"loc_rms_mm": "localisation RMS error", "loc_lost": "localisation time lost",
         "nav_success": "navigation success"}


def ranked(table: pd.DataFrame) -> pd.DataFrame:
    """Measures best first: most cases with the pick in the best 5 %, then the higher Spearman median."""
    return table.sort_values(["cases_within_top", "spearman_median"], ascending=False, kind="stable")


def side_by_side(present: pd.DataFrame, calibrated: pd.DataFrame, key: str) -> pd.DataFrame:
    columns = [key, "label", "spearman_median", "cases_within_top", "cases"]
    both = present[columns].merge(calibrated[columns], on=[key, "label"], suffixes=("", "_cal"))
    return ranked(both)


def _row(r) -> str:
    return (f"| {r.label} | {r.spearman_median:+.2f} | {r.spearman_median_cal:+.2f} | "
            f"{r.cases_within_top} of {r.cases} | {r.cases_within_top_cal} of {r.cases_cal} |")


def _first(table: pd.DataFrame) -> str:
    best = ranked(table).iloc[0]
    return f"{best.label} ({best.cases_within_top} of {best.cases}, Spearman {best.spearman_median:+.2f})"


def section(title: str, present: pd.DataFrame, calibrated: pd.DataFrame, key: str) -> list[str]:
    both = side_by_side(present, calibrated, key)
    same = ranked(present).iloc[0][key] == ranked(calibrated).iloc[0][key]
    lines = [f"## {title}", "",
             (f"First in the present study: {_first(present)}; in the calibrated one: {_first(calibrated)}. "
             f"{'The same measure comes first.' if same else 'A different measure comes first.'}"),
             "", "| measure | Spearman median, present | calibrated | cases in best 5 %, present | calibrated |",
             "|---|---|---|---|---|"]
    return lines + [_row(r) for r in both.itertuples()] + [""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DOCS / "study" / "calibrated.md")
    out = parser.parse_args().out
    task = {name: pd.read_csv(d / "task.csv") for name, d in STUDIES.items()}
    static = {name: pd.read_csv(d / "measures.csv") for name, d in STUDIES.items()}
    lines = ["# The calibrated study beside the present one", "",
             "<!-- Written by `python docs/compare_studies.py`; do not edit by hand, rerun it. -->", "",
             ("The same 15 cases (5 worlds x 3 seeds, the paper's sweep), once with the worlds' "
             "materials as bundled (`docs/study/`) and once with them replaced by `real-wall`, the "
             "material fitted to a real Pioneer 3-DX's sonar (`configs/study-calibrated.yaml`, "
             "`docs/study-calibrated/`, `docs/real-logs/`). Ground-free measures only; the "
             "measures are ranked by the present study."), ""]
    tables = [(f"{title} ({name})", *(t[(t.task == name) & (t.kind == "measure")]
                                        for t in (task["present"], task["calibrated"])), "judged")
              for name, title in TASKS.items()]
    tables.append(("the map score (the static truth of the paper's question)", static["present"],
                   static["calibrated"], "measure"))
    lines += ["| judged against | first, present | first, calibrated | in the best 5 % in every case |",
              "|---|---|---|---|"]
    for title, present, calibrated, _ in tables:
        every = [", ".join(t.loc[t.cases_within_top == t.cases, "label"]) or "none" for t in (present, calibrated)]
        lines.append(f"| {title} | {_first(present)} | {_first(calibrated)} | present: {every[0]}; "
                     f"calibrated: {every[1]} |")
    lines.append("")
    for title, present, calibrated, key in tables:
        lines += section(f"Against {title}", present, calibrated, key)
    out.write_text("\n".join(lines))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
