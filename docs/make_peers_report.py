"""Regenerate docs/peers/: the peers across the study's worlds and seeds, then in the one bundled room.

    python docs/make_peers_report.py          # runs (or resumes) both; reuses results already computed
    python docs/make_peers_report.py --new    # starts both over: after any change to a model or fusion rule

A run directory is reused as long as its config and sonargrid's version are the same, so results
computed before a model changed would be reused: after a change to `models/` or `fusion/`, pass
`--new`.

1. `sonargrid study configs/study-peers.yaml --out runs/study-peers`: every model x fusion rule
   of configs/peers.yaml in every world and seed; its peers.md (the cross-world comparison,
   ties named), peers.csv, peers_pairs.csv, peers_claim.csv and peers.png are copied here.
2. `sonargrid sweep configs/peers.yaml` and `sonargrid report runs/peers`: the report's Peers
   section for the bundled paper room alone and its figure of the best maps.

README.md is written around them with the wall and CPU time this script measured around each
command; every number comes from those files.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from sonargrid_cli.study.runner import SIMULATION

ROOT = Path(__file__).resolve().parent.parent
STUDY_CONFIG = Path("configs") / "study-peers.yaml"
STUDY_RUN = Path("runs") / "study-peers"
RUN = Path("runs") / "peers"
OUT = ROOT / "docs" / "peers"
STUDY_FILES = ("peers.md", "peers.csv", "peers_pairs.csv", "peers_claim.csv", "peers.png")


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sonargrid(*args: str) -> tuple[float, float]:
    """Run one sonargrid command from the repository's root; its wall and CPU seconds (user + system,
    its worker processes included)."""
    print("$ sonargrid " + " ".join(args), flush=True)
    wall, cpu = time.perf_counter(), _children_cpu()
    if subprocess.run([sys.executable, "-m", "sonargrid_cli", *args], cwd=ROOT).returncode != 0:
        sys.exit(f"make_peers_report: `sonargrid {' '.join(args)}` failed")
    return time.perf_counter() - wall, _children_cpu() - cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--new", action="store_true", help="start the study and the sweep over")
    args = parser.parse_args(argv)
    new = ["--new"] if args.new else []
    study_wall, study_cpu = sonargrid("study", str(STUDY_CONFIG), "--out", str(STUDY_RUN), "--quiet", *new)
    sweep_wall, _ = sonargrid("sweep", "configs/peers.yaml", "--out", str(RUN), "--quiet", *new)
    sonargrid("report", str(RUN))
    OUT.mkdir(parents=True, exist_ok=True)
    for name in STUDY_FILES:
        shutil.copy2(ROOT / STUDY_RUN / name, OUT / name)
    summary = (ROOT / RUN / "report" / "summary.md").read_text()
    section = summary[summary.index("## Peers"):]
    shutil.copy2(ROOT / RUN / "report" / "figures" / "peers_best_maps.png", OUT / "peers_best_maps.png")
    section = section.replace("figures/peers_best_maps.png", "peers_best_maps.png")
    section = section.replace("## Peers: every", "## In the bundled paper room alone: every", 1)
    when = datetime.now(timezone.utc).isoformat(timespec="seconds")
    seconds = json.loads((ROOT / STUDY_RUN / "study.json").read_text()).get("case_seconds") or {}
    simulation = seconds.pop(SIMULATION, 0.0)  # the runs of every case, simulated at once
    (OUT / "README.md").write_text(
        "# Peers: the paper's model among the sonar models other tools use\n\n"
        "<!-- Written by `python docs/make_peers_report.py`; do not edit by hand, rerun it. -->\n\n"
        "The models: the paper's proposed P1..P5 model, Murphy's standard model, Moravec and Elfes (1985), ROS "
        "range_sensor_layer and MRPT's cone insertion; the rules: Bayes, Dempster-Shafer (pignistic readout) and "
        "HIMM (its own sensor model, so run once, with and without GRO). Every model's grid is the one in "
        "`configs/peers.yaml`. Static truth is scored over the cells a sonar could see; the task truth is Monte "
        "Carlo localisation of run b in the map of run a and navigation planned on the map and driven in the "
        "truth.\n\n"
        f"## Across the worlds and seeds\n\n`sonargrid study {STUDY_CONFIG}` (the study's five worlds x three "
        f"seeds with `sweep: peers.yaml`). Computing its {len(seconds)} cases took "
        f"{sum(seconds.values()) + simulation:.0f} s of wall time in all ({simulation:.0f} s simulating the runs, "
        "all cases at once, and each case's sweep timed as it was computed, in `runs/study-peers/study.json`; "
        "on a machine shared with other work these include its waits). This invocation of the script: "
        f"{study_wall:.0f} s of wall time and {study_cpu:.0f} s of CPU time on {os.cpu_count()} cores ({when}; "
        "results already computed are reused). Files: "
        "`peers.csv` (per truth, selector and combination), `peers_pairs.csv` (the sign test of every pair), "
        "`peers_claim.csv` (proposed against standard).\n\n"
        + (ROOT / STUDY_RUN / "peers.md").read_text() + "\n![Mean rank of each combination](peers.png)\n\n"
        f"`sonargrid sweep configs/peers.yaml && sonargrid report runs/peers` (the sweep: {sweep_wall:.0f} s "
        "of wall time, measured by this script).\n\n" + section, encoding="utf-8")
    print(f"wrote {(OUT / 'README.md').relative_to(ROOT)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
