"""Regenerate docs/study/ from the cross-world study (configs/study.yaml).

    python docs/make_study_report.py          # runs (or resumes) `sonargrid study` into runs/study
    python docs/make_study_report.py --new    # starts the study over
    python docs/make_study_report.py --config configs/study-calibrated.yaml   # -> docs/study-calibrated/

The study's own files are copied here (verdict.md, measures.csv, cases.csv, picks.png)
and README.md is written around verdict.md with the wall time this script measured
around the study command; every number comes from those files.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from sonargrid_cli.study.runner import SIMULATION

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "study.yaml"
RUN = ROOT / "runs" / "study"
OUT = ROOT / "docs" / "study"
FILES = ("verdict.md", "measures.csv", "cases.csv", "picks.png")
TASK_FILES = ("task.csv", "task_cases.csv")  # where the results hold the task truth


def main(argv=None) -> int:
    global CONFIG, RUN, OUT
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--new", action="store_true", help="start the study over")
    parser.add_argument("--config", type=Path, default=CONFIG, help="the study config (default configs/study.yaml)")
    args = parser.parse_args(argv)
    CONFIG = args.config.resolve()
    if CONFIG != ROOT / "configs" / "study.yaml":  # another study: its own run and docs folder
        RUN, OUT = ROOT / "runs" / CONFIG.stem, ROOT / "docs" / CONFIG.stem
    os.chdir(ROOT)
    cmd = [sys.executable, "-m", "sonargrid_cli", "study", str(CONFIG.relative_to(ROOT)),
           "--out", str(RUN.relative_to(ROOT)), "--quiet", *(["--new"] if args.new else [])]
    print("$ sonargrid " + " ".join(cmd[3:]), flush=True)
    start = time.perf_counter()
    if subprocess.run(cmd, cwd=ROOT).returncode != 0:
        sys.exit("make_study_report: the study failed")
    wall = time.perf_counter() - start
    OUT.mkdir(parents=True, exist_ok=True)
    for name in FILES + tuple(n for n in TASK_FILES if (RUN / n).exists()):
        shutil.copy2(RUN / name, OUT / name)
    verdict = (RUN / "verdict.md").read_text()
    seconds = json.loads((RUN / "study.json").read_text()).get("case_seconds") or {}
    simulation = seconds.pop(SIMULATION, 0.0)  # the runs of every case, simulated at once
    readme = "\n".join([
        f"# The cross-world study{'' if CONFIG.stem == 'study' else ' (' + CONFIG.stem + ')'}: "
        "does a ground-free measure find good maps everywhere?",
        "",
        "<!-- Written by `python docs/make_study_report.py`; do not edit by hand, rerun it. -->",
        "",
        f"`sonargrid study {CONFIG.relative_to(ROOT)}`: the paper's 1440-point sweep in every world of the study, "
        f"three seeds each, two simulated runs per seed. Computing its {len(seconds)} cases took "
        f"{sum(seconds.values()) + simulation:.0f} s of wall time in all on {os.cpu_count()} cores "
        f"({simulation:.0f} s simulating the runs, all cases at once, and each case's sweep timed as it "
        f"was computed; this invocation of the script: {wall:.0f} s, on "
        f"{datetime.now(timezone.utc).isoformat(timespec='seconds')}). "
        "Truth scores count only the cells a sonar could have seen.",
        "",
        verdict,
        "![Each measure's pick in every case](picks.png)",
        "",
        "Files: `measures.csv` (the table against the map score), `cases.csv` (one row per case and measure, "
        "with the Spearman against Baron's correlation and the occupied F1 too)"
        + ("; `task.csv` (the tables against the task truth) and `task_cases.csv` (one row per case, task and "
           "measure or static score)." if (RUN / "task.csv").exists() else "."),
        "",
    ])
    (OUT / "README.md").write_text(readme, encoding="utf-8")
    print(f"wrote {OUT.relative_to(ROOT)}/README.md", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
