"""Build the report of one sweep: compute the numbers, draw the figures, write the files.

``build_report(run_dir, out_dir)`` writes ``index.html`` (self-contained), ``figures/*.png``,
``summary.md`` and ``summary.json`` (every number the tables show). The sections follow
the paper: sensor models, standard against proposed, VSDNS (Figure 7, Tables 1 and 2,
Figure 8, tendencies), the derivative and two-run measures (Figures 9, 10), the truth,
and the run's facts.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..errors import InputError, ParameterError, SonargridError
from ..metrics import map_score, split_truth
from . import figure_cache, figures_models, figures_sweep
from .drawing import Drawer
from .timing import timed
from .document import Document, Figure, Pre, Section, Table, Text
from .explorer import explorer_section, kept_thumbnails
from .html import render_html
from .markdown import render_markdown
from .peers import combinations, peers_section
from .reproduction import reproduction_section
from .rosmap_export import export_best_maps
from .run import PARAMETER_LABELS, MapSource, Run, RunResults, open_run
from ..study.verdict import task_rows
from ..study.recommendation import read_evidence, recommend, recommendation_text
from .tables import best_by, params_text, point_params, tendencies, tendency_sentence, vsdns_tables
from .truth_analysis import CONFOUND_FRACTION, GOOD_RHO, WEAK_RHO, truth_analysis

#: Figure 6's common parameters (the paper's section 4).
FIG6_STANDARD = {"beta": 15.0, "tolerance": 1.0, "max_occupied": 0.98}
FIG6_PROPOSED = {"p1": 0.02, "p2": 0.15, "p3": 1.0, "p4": 0.98, "p5": 15.0}


@dataclass(frozen=True)
class ReportOutcome:
    out_dir: Path
    index: Path
    figures: tuple[Path, ...]
    complete: bool
    status: str
    summary: dict
    warnings: tuple[str, ...] = ()  # about the run's files, one line each (the CLI prints them)
    #: wall and CPU seconds of each phase of this process, and of each figure where it was drawn (``timing``)
    seconds: dict = dataclasses.field(default_factory=dict)
    figure_seconds: dict = dataclasses.field(default_factory=dict)
    cached_figures: tuple[str, ...] = ()  # the figures copied from the figure cache (``figure_cache``)


def _clean(value):
    """JSON-safe: NaN and infinities become None, numpy scalars plain Python numbers."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, Path):
        return str(value)
    return value


def _label(p: str) -> str:
    return PARAMETER_LABELS.get(p, p)


REPORT_MARKER = ".sonargrid-report"  # in every report directory, so a rebuild may replace it


def first_combination(run: Run) -> Run:
    """``run`` restricted to its first model x rule when the sweep holds several (else ``run`` itself)."""
    pairs = combinations(run.results)
    if len(pairs) < 2:
        return run
    model, fusion = pairs[0]
    rows = run.results[(run.results["model"] == model) & (run.results["fusion"] == fusion)]
    return dataclasses.replace(run, results=rows.reset_index(drop=True), n_points=len(rows))


def _checked_bins(bins: int | None, run: Run) -> int:
    """The histogram's bins: ``bins``, else the run config's (14 by default), in 1..MAX_BINS."""
    from ..sweep.config import MAX_BINS

    if bins is not None:
        if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or not 1 <= bins <= MAX_BINS:
            raise ParameterError(f"bins must be an integer in 1..{MAX_BINS} (got {bins!r})")
        return int(bins)
    value = (run.config.get("metrics") or {}).get("bins", 14)
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_BINS:
        raise InputError(run.dir / "config.yaml", f"metrics.bins must be an integer in 1..{MAX_BINS} "
                         f"(got {value!r})")
    return value


def _timed(section):
    """A section's method, its wall and CPU seconds kept in ``self.seconds`` under its name."""

    @functools.wraps(section)
    def method(self, *args, **kwargs):
        with timed(self.seconds, section.__name__.removesuffix("_section")):
            return section(self, *args, **kwargs)

    return method


class _Builder:
    def __init__(self, run: Run, out_dir: Path, bins: int | None):
        self.all_run = run  # every model x rule of the sweep: the Peers section compares them
        self.run = first_combination(run)  # the paper's sections: one model under one rule
        self.out = out_dir
        self.fig_dir = out_dir / "figures"
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        for old in self.fig_dir.glob("*.png"):
            old.unlink()
        self.bins = _checked_bins(bins, run)
        self.source = MapSource(run)
        self.summary: dict = {}
        self.notes: list[str] = []
        self.seconds: dict[str, tuple[float, float]] = {}  # per phase (``timing``)
        self.cached_figures: list[str] = []  # copied from the figure cache, not drawn

    def fig(self, name: str) -> Path:
        return self.fig_dir / f"{name}.png"

    def draw(self, fn, *args, name: str, **kwargs) -> Path:
        """Figure ``name``, drawn by ``fn`` (in a worker process where there are some: ``drawing``)."""
        return self.drawer.draw(fn, *args, path=self.fig(name), **kwargs)

    def model_figure(self, figure: figures_models.ModelFigure) -> Path:
        """A figure that is the same for every run: copied from the figure cache, else drawn and kept there."""
        path = self.fig(figure.name)
        if figure_cache.copy_or_draw(figure, path, self.drawer.draw):
            self.cached_figures.append(figure.name)
        return path

    def map_or_note(self, section: Section, what: str, get):
        """A map from ``get()``, or None with a note in the section when it cannot be had."""
        try:
            return get()
        except SonargridError as exc:
            section.add(Text(f"The map of {what} could not be built: {exc}", "warning"))
            return None

    def true_score(self, post) -> float | None:
        if self.run.truth is None or post is None:
            return None
        occupied, observable = split_truth(self.run.truth)
        return float(map_score(post, occupied, observable))

    # ------------------------------------------------------------------ sections
    @_timed
    def models_section(self) -> Section:
        s = Section("models", "1. The sensor models")
        s.add(Text("Lengths are in grid cells (the paper's units), angles in degrees; red is occupied "
                   "(P(s|O) > 0.5), blue empty, white unknown (0.5)."))
        s.add(Figure(self.model_figure(figures_models.FIGURE2),
                     "Figure 2: Murphy's standard model (eqs. 1-4) for one reading, as a 2D image (left) and a 3D "
                     "surface (right). Note the red cells at the outer corners of the empty Region 2 and the blue "
                     "cells at the corners of Region 1: the discrepancies the paper criticises."))
        s.add(Figure(self.model_figure(figures_models.FIGURE3),
                     "Figure 3: the standard model along its acoustic axis (alpha = 0) for s = 5, Max_occupied = "
                     "0.9, tolerance ±0.5. Region 1 is highest at its near edge, not at the echo, and Region 2 "
                     "starts at exactly 0, so a cell seen empty once can never be updated again."))
        s.add(Figure(self.model_figure(figures_models.FIGURE5),
                     "Figure 5: the proposed parameterised model at s = 7.5 cells with the Figure 6 parameters, "
                     "2D (left) and 3D (right): the peak is at the echo, Region 2 stays below 0.5 and Region 1 "
                     "above it everywhere in the cone."))
        s.add(Figure(self.model_figure(figures_models.PROFILES),
                     "The proposed model's parameters: along the axis (left) P1 is the lowest value at r = 0, P2 "
                     "the margin between known and unknown (0.5 ± P2), P3 the half-width of Region 1 and P4 the "
                     "peak at r = s; across the cone (right) the value falls linearly to 0.5 at alpha = P5."))
        return s

    @_timed
    def compare_section(self) -> Section:
        s = Section("compare", "2. Standard against proposed (Figure 6)")
        try:
            from ..mapping import model_for_log

            grid = self.source.grid()
            log = self.source.frame().logs["a"]
            std_model = model_for_log("standard", FIG6_STANDARD, log, grid.resolution)
            prop_model = model_for_log("proposed", FIG6_PROPOSED, log, grid.resolution)
            std, prop = self.figure6_maps(log, grid, (std_model, prop_model))
        except SonargridError as exc:
            s.add(Text(f"Figure 6 could not be built from the logs: {exc}", "warning"))
            return s
        scores = {"standard": self.true_score(std), "proposed": self.true_score(prop)}
        std_title = (f"Standard: beta={std_model.beta:g}, tolerance={std_model.tolerance:g}, "
                     f"Max_occupied={std_model.max_occupied:g}, R={std_model.max_range:.4g}")
        prop_title = "Proposed: " + params_text(FIG6_PROPOSED, "proposed")
        if scores["standard"] is not None:
            std_title += f"\ntrue map score {scores['standard']:.1f}"
            prop_title += f"\ntrue map score {scores['proposed']:.1f}"
        path = self.draw(figures_sweep.maps_figure, [(std_title, std), (prop_title, prop)], grid,
                         name="fig6_standard_vs_proposed", ncols=2, panel_inches=5.0)
        s.add(Figure(path, "Figure 6: maps of the same log (run a) by the standard model (left) and the proposed model "
                           "(right) with the same common parameters (beta = P5 = 15, tolerance = P3 = 1.0, "
                           "Max_occupied = P4 = 0.98; P1 = 0.02, P2 = 0.15). Red occupied, blue empty, white unknown."))
        facts = {
            "standard": {"params": {**FIG6_STANDARD, "max_range": std_model.max_range}, "map_score": scores["standard"],
                         "known_cells": int(np.count_nonzero(std != 0.5))},
            "proposed": {"params": FIG6_PROPOSED, "map_score": scores["proposed"],
                         "known_cells": int(np.count_nonzero(prop != 0.5))},
        }
        rows = [(name, f["known_cells"], f["map_score"]) for name, f in facts.items()]
        s.add(Table("Figure 6 in numbers: known cells (not 0.5) and the true map score where the truth is known "
                    "(higher is better).", ("model", "known cells", "true map score"), tuple(rows)))
        if scores["standard"] is not None:
            better = "proposed" if scores["proposed"] > scores["standard"] else "standard"
            s.add(Text(f"Against the true map the {better} model's map scores higher "
                       f"({scores['proposed']:.1f} proposed against {scores['standard']:.1f} standard)"
                       + (", as the paper judged by eye." if better == "proposed" else
                          ", unlike the paper's judgement by eye.")))
        self.summary["figure6"] = facts
        return s

    def figure6_maps(self, log, grid, models) -> list[np.ndarray]:
        """The maps of log a under ``models`` from one table: log a's, which every other map walks,
        where it serves them (the same maps as tables of their own extent), else one of their widest
        extent."""
        from ..geometry import build_table, sensor_readings
        from ..mapping import map_extent, map_table, serves

        table = self.source.table()
        if table.grid != grid or not all(serves(table, m) for m in models):  # a sweep narrower than Figure 6
            cone, region1 = (max(extents) for extents in zip(*(map_extent(m) for m in models)))
            table = build_table(sensor_readings(log), grid, cone, region1, self.source.config().max_range_policy)
        return [map_table(table, m).posterior for m in models]

    @_timed
    def vsdns_section(self, tables: dict | None) -> Section:
        s = Section("vsdns", "3. VSDNS over the sweep (Figures 7 and 8, Tables 1 and 2)")
        run = self.run
        if tables is None:
            s.add(Text("No point of this run has a VSDNS yet.", "warning"))
            return s
        if tables["n_missing"]:
            s.add(Text(f"{tables['n_missing']} points have no VSDNS (failed) and are left out."))
        s.add(Figure(self.draw(figures_sweep.histogram_figure, tables, name="fig7_vsdns_histogram"),
                     f"Figure 7: histogram of the VSDNS of all {tables['n_values']} maps in {tables['bins']} "
                     "equal-width bins. The lowest bin (red), the paper's \"flat interval\", holds the sets "
                     "Table 2 lists; lower VSDNS is better according to the paper."))
        s.add(Table("Figure 7's bin table: each bin's VSDNS interval and how many parameter sets fall in it.",
                    ("bin", "from", "to", "sets"),
                    tuple((r["bin"], r["from"], r["to"], r["count"]) for r in tables["histogram"])))
        # the tendencies' figure needs no map: asked for before Figure 8's maps, it is drawn while they are built
        rows_t = tendencies(run, "vsdns", [r["point"] for r in tables["table2"]])
        self.summary["tendencies"] = rows_t
        tendencies_png = (self.draw(figures_sweep.tendencies_figure, run.results, rows_t, tables["lowest_bin"]["to"],
                                    name="vsdns_tendencies") if rows_t else None)
        model_note = ("P1 = 1 - P4 is tied in the sweep; P3 is the half-width of Region 1 (the paper's Table 1 "
                      "lists 2·P3). " if run.model == "proposed" else
                      "This is a standard-model sweep: the optimum is over its own parameters. ")
        rows = [(r["label"], r["min"], r["step"] if r["step"] is not None else "listed", r["max"], r["histogram"],
                 r["minimum"], r["mean"]) for r in tables["table1"]]
        s.add(Table("Table 1: the swept range of each parameter and the optimum by three rules: the mean of the "
                    "sets in the lowest histogram bin, the set with the minimum VSDNS, and the set whose VSDNS "
                    "is nearest the mean VSDNS (the paper's \"crude method\"). " + model_note,
                    ("parameter", "min", "step", "max", "optimum (histogram)", "optimum (VSDNS minimum)",
                     "optimum (nearest mean VSDNS)"), tuple(rows)))
        cols = ("point", *[_label(p) for p in run.parameters], "VSDNS")
        t2 = tuple((r["point"], *[r[p] for p in run.parameters], r["vsdns"]) for r in tables["table2"])
        s.add(Table(f"Table 2: the {len(t2)} parameter sets in the lowest bin, by VSDNS.", cols, t2))
        # Figure 8: the maps of the three choices
        panels, choices = [], tables["choices"]
        names = {"histogram": "lowest-bin mean", "minimum": "VSDNS minimum", "mean": "nearest mean VSDNS"}
        for key in ("histogram", "minimum", "mean"):
            c = choices[key]
            get = ((lambda c=c: self.source.for_params(c["params"])) if c["point"] is None
                   else (lambda c=c: self.source.for_point(c["point"])))
            post = self.map_or_note(s, f"the {names[key]} choice", get)
            c["map_score"] = self.true_score(post)
            if post is None:
                continue
            letter = {"histogram": "d", "minimum": "e", "mean": "f"}[key]
            title = f"({letter}) {names[key]}\n" + params_text(c["params"], run.model)
            if c["map_score"] is not None:
                title += f"\ntrue map score {c['map_score']:.1f}"
            panels.append((_wrap(title), post))
        if panels:
            s.add(Figure(self.draw(figures_sweep.maps_figure, panels, self.source.grid(), name="fig8_vsdns_choices"),
                         "Figure 8: the maps of Table 1's three choices: (d) the mean of the lowest bin's sets, (e) "
                         "the set with the minimum VSDNS, (f) the set nearest the mean VSDNS (the paper's "
                         "sub-figure letters)."))
        if rows_t:
            s.add(Figure(tendencies_png,
                         "The stability test: VSDNS of every set (grey dots) against each swept parameter, with the "
                         "mean (blue) and minimum (red) at each value; the dotted line is the top of the lowest bin."))
            s.add(Text("Tendencies: " + tendency_sentence(rows_t)))
            s.add(Table("Per parameter: Spearman rank correlation of the parameter's value with VSDNS over the "
                        "sweep (positive: lower values give lower VSDNS), and how many of the lowest bin's sets "
                        "take each value.",
                        ("parameter", "Spearman", "tendency", "lowest-bin sets per value"),
                        tuple((r["label"] + (f" (= {r['tied']})" if r["tied"] else ""), r["spearman"], r["tendency"],
                               ", ".join(f"{v['value']:g}: {v['in_lowest_bin']}" for v in r["per_value"]))
                              for r in rows_t)))
        self.summary["vsdns"] = tables
        return s

    @_timed
    def measures_section(self) -> Section:
        s = Section("measures", "4. The derivative and two-run measures (Figures 9 and 10)")
        run = self.run
        noise = best_by(run, "noise_mean", higher_is_better=False)
        agree = best_by(run, "agreement", higher_is_better=True)
        self.summary["derivative_best"] = noise
        self.summary["agreement_best"] = agree
        for best, name, fig, caption in (
                (noise, "derivative noise", "fig9_derivative_best",
                 "Figure 9: the map with the lowest derivative noise (mean over the cells of the mean absolute "
                 "difference to the 8 neighbours), the second approach's optimum."),
                (agree, "two-run agreement", "fig10_agreement_best",
                 "Figure 10: the map of the set whose binary maps of the two runs agree best (Moravec-Elfes "
                 "score: equal cells over cells known in both), the third approach's optimum; the map shown is "
                 "that of run a.")):
            if best is None:
                one_log = not (run.config.get("logs") or {}).get("b")
                why = ("the sweep has only one log (no `logs.b`)" if name == "two-run agreement" and one_log
                       else "no point has this measure yet")
                s.add(Text(f"No {name} result: {why}."))
                continue
            post = self.map_or_note(s, f"the best {name} set", lambda b=best: self.source.for_point(b["point"]))
            best["map_score"] = self.true_score(post)
            s.add(Text(f"Best by {name}: {params_text(best['params'], run.model)} "
                       f"({best['measure']} = {best['value']:.5g}, point {best['point']})."))
            if post is None:
                continue
            title = f"Best by {name}: " + params_text(best["params"], run.model)
            if best["map_score"] is not None:
                title += f"\ntrue map score {best['map_score']:.1f}"
            s.add(Figure(self.draw(figures_sweep.maps_figure, [(_wrap(title, 44), post)], self.source.grid(), name=fig,
                                   ncols=1, panel_inches=5.5), caption))
        return s

    @_timed
    def truth_section(self, analysis: dict | None) -> Section:
        s = Section("truth", "5. Against the true map: which measure finds good maps?")
        run = self.run
        if analysis is None:
            s.add(Text("The true map is not known for this run (its config names no world or truth raster), so "
                       "the ground-free measures cannot be checked here."))
            rec = recommend(run.results, read_evidence())
            if rec is not None:
                self.summary["recommendation"] = {**rec, "params": point_params(run, rec["position"])}
                s.add(Text(recommendation_text(rec), "verdict"))
                post = self.map_or_note(s, "the recommended set", lambda: self.source.for_point(rec["point"]))
                if post is not None:
                    title = _wrap(f"{rec['label']}'s pick\n" + params_text(self.summary["recommendation"]["params"],
                                                                             run.model), 44)
                    s.add(Figure(self.draw(figures_sweep.maps_figure, [(title, post)], self.source.grid(),
                                                   name="recommended"), "The recommended set's map."))
            return s
        s.add(Text("Every map is scored against the true map with Martin and Moravec's map score (sum over cells "
                   "of 1 + log2(p·t + (1-p)·(1-t)); higher is better). Each ground-free measure is then judged by "
                   "its Spearman rank correlation with that score (oriented so that +1 means it orders the maps "
                   "exactly as the truth does) and by the regret of the set it picks: the best true score minus "
                   "the true score of its pick."))
        s.add(Text(analysis["verdict"], "verdict"))
        grid = self.source.grid()
        if run.truth is not None:
            panels = [("True map (white: unobservable)",
                       np.where(run.truth > 0, 1.0, np.where(run.truth < 0, 0.5, 0.0)))]
        else:
            panels = []
        best = analysis["best"]
        post = self.map_or_note(s, "the truly best set", lambda: self.source.for_point(best["point"]))
        if post is not None:
            panels.append((_wrap(f"Truly best map (score {best['map_score']:.1f})\n"
                                 + params_text(best["params"], run.model), 40), post))
        for m in analysis["measures"]:
            pick = self.map_or_note(s, f"the {m['name']} pick", lambda m=m: self.source.for_point(m["picked_point"]))
            if pick is not None:
                panels.append((_wrap(f"{m['name']}'s pick (score {m['picked_score']:.1f}, #{m['picked_rank']})\n"
                                     + params_text(m["picked_params"], run.model), 40), pick))
        if panels:
            s.add(Figure(self.draw(figures_sweep.maps_figure, panels, grid, name="truth_best_and_picks", ncols=4,
                                   panel_inches=3.6),
                         "The true map, the truly best map of the sweep, and beside them the map each ground-free "
                         "measure picks, with its true score and its rank by true score (#1 = best)."))
        coloured = "known_cells" in run.results
        s.add(Figure(self.draw(figures_sweep.scatter_figure, run.results, analysis["measures"], best["point"],
                               name="truth_scatter"),
                     "Each ground-free measure (x) against the true map score (y) over the sweep; the red star is "
                     "the set the measure picks, the green ring the truly best map. A measure that finds good maps "
                     "puts its star on the ring."
                     + (" Dots are coloured by the map's number of known cells (not 0.5): a measure whose "
                        "colours run along its x axis sorts the maps by coverage." if coloured else "")))
        rows = []
        for m in analysis["measures"]:
            others = m["oriented_spearman_other_truths"]
            rows.append((m["name"], "higher" if m["higher_is_better"] else "lower", m["spearman"],
                         m["spearman_oriented"], others.get("baron"), others.get("occupied_f1"), m["picked_point"],
                         m["picked_score"], m["best_score"], m["regret"],
                         f"{m['picked_rank']} of {m['n_scored']}" if m["picked_rank"] else None, m["verdict"]))
        s.add(Table("Each measure against the truth: Spearman with the map score (raw, and oriented: + means it "
                    "ranks like the truth), oriented Spearman with Baron's correlation and the occupied-cell F1 "
                    "(robustness), the point it picks, that map's true score, the best true score, the regret, "
                    "the pick's rank by true score, and the verdict.",
                    ("measure", "better", "Spearman", "oriented", "vs Baron", "vs F1", "pick", "pick score",
                     "best score", "regret", "pick rank", "verdict"), tuple(rows)))
        self.task_blocks(s)
        self.coverage_blocks(s, analysis)
        vs = self.summary.get("vsdns")
        if vs:
            names = {"histogram": "lowest-bin mean", "minimum": "VSDNS minimum", "mean": "nearest mean VSDNS"}
            trows = [(names[k], c["map_score"], None if c["map_score"] is None else best["map_score"] - c["map_score"])
                     for k, c in vs["choices"].items()]
            s.add(Table("Table 1's three VSDNS rules judged by the truth: the true score of each choice's map and "
                        "its regret.", ("rule", "true map score", "regret"), tuple(trows)))
        s.add(Text(f"For scale: the best map scores {best['map_score']:.1f}, the median map "
                   f"{best['median_map_score']:.1f} and the worst {best['worst_map_score']:.1f}."))
        self.summary["truth"] = analysis
        return s

    def task_blocks(self, s: Section) -> None:
        """Where the results hold the task truth: each measure and static score judged by what a robot
        does with the map (localisation, navigation), as the study judges them (``study.verdict``)."""
        rows = task_rows(self.run.ok, "this run")
        if not rows:
            return
        self.summary["task"] = rows
        table = [(r["task"], r["label"], "static truth" if r["kind"] == "static" else r["origin"], r["spearman"],
                  f"{r['pick_rank']} of {r['n_maps']}") for r in rows]
        loc = sorted((r for r in rows if r["task"] == "loc_rms_mm" and r["kind"] == "measure"
                      and r["spearman"] is not None), key=lambda r: (r["pick_rank"], -r["spearman"]))
        if loc:
            best = loc[0]
            s.add(Text(f"Judged by what a robot can do with the map (spec metrics.md, Task truth): the measure "
                       f"whose pick localises best is {best['label']} (its pick #{best['pick_rank']} of "
                       f"{best['n_maps']} by localisation error, Spearman {best['spearman']:+.2f}); the map score's "
                       "own verdict above may differ, and the task is the judge a robot would choose.", "verdict"))
        s.add(Table("Each ground-free measure and static truth score against the task truth: its Spearman with "
                    "the task score (oriented: + ranks the maps as the task does) and the task rank of the map it "
                    "picks (1 = best).", ("task", "judged", "kind", "Spearman", "pick rank"), tuple(table)))

    def coverage_blocks(self, s: Section, analysis: dict) -> None:
        """The coverage confound: each measure against known_cells, partial and within-group Spearman."""
        control = analysis.get("control")
        if control is None:
            s.add(Text("The results have no known_cells column (a sweep made before it was recorded), so the "
                       "coverage confound cannot be checked here; rerun the sweep with --new."))
            return
        group = control.get("group_parameter")
        label = _label(group) if group else None
        rho_k = control["map_score_spearman"]
        s.add(Text(
            "Coverage, a confound. A cell left unknown (0.5) scores 0 in the map score while a known cell scores "
            "between about -19 (p clipped at 1e-6) and 1, so maps with fewer known cells tend to score higher whatever their quality "
            f"(here the map score's Spearman with the number of known cells is "
            f"{'n/a' if rho_k is None else f'{rho_k:+.2f}'}; known cells range from {control['min']:.0f} to "
            f"{control['max']:.0f}). A measure that merely prefers sparse maps then correlates with the truth. "
            "The table gives each measure's Spearman with the number of known cells (raw, and oriented: + means "
            "the measure prefers maps with more known cells), its partial Spearman with the map score controlling "
            "for the number of known cells (the ranks of the measure and of the map score are each regressed "
            "linearly, with an intercept, on the ranks of known_cells, and the residuals correlated; oriented), "
            + (f"and the median, minimum and maximum over the groups of equal {label} (the cone width, which "
               "decides most of the coverage) of the oriented Spearman with the map score within the group. "
               if group else "")
            + f"A measure whose partial correlation falls below {CONFOUND_FRACTION:g} of its raw one, or below "
            f"{WEAK_RHO:g}, is flagged: it finds good maps mostly through coverage."))
        rows = []
        for m in analysis["measures"]:
            w = m.get("within_group") or {}
            rows.append((m["name"], m["spearman_oriented"], m.get("spearman_known_cells"),
                         m.get("spearman_known_cells_oriented"), m.get("partial_spearman_oriented"),
                         w.get("median_oriented"), w.get("min_oriented"), w.get("max_oriented"),
                         "mostly coverage" if m.get("coverage_confounded") else "no"))
        s.add(Table("Each measure and coverage: oriented Spearman with the map score; Spearman with the number "
                    "of known cells (raw, oriented); the partial Spearman with the map score, known cells "
                    "controlled (oriented)"
                    + (f"; the within-{label}-group oriented Spearman (median, min, max)" if group else "")
                    + "; and whether the measure is flagged.",
                    ("measure", "vs map score", "vs known cells", "vs known cells (oriented)",
                     "partial (known cells controlled)", f"median within {label}", f"min within {label}",
                     f"max within {label}", "coverage confound"), tuple(rows)))
        if group and any((m.get("within_group") or {}).get("n_groups") for m in analysis["measures"]):
            s.add(Figure(self.draw(figures_sweep.within_groups_figure, analysis["measures"], label,
                                   name="truth_within_groups", levels=(WEAK_RHO, GOOD_RHO)),
                         f"Each measure's oriented Spearman with the true map score within each group of equal "
                         f"{label} (the cone width): with the width, and so most of the coverage, held fixed, "
                         "does the measure still rank the maps like the truth? The dashed lines mark "
                         f"{WEAK_RHO:g} and {GOOD_RHO:g}."))

    @_timed
    def explorer(self) -> Section | None:
        """The explorer over every map of the paper sections' points that did not fail (``explorer``)."""
        if self.run.ok.empty:
            return None
        try:
            return explorer_section(self.run, RunResults(self.run, self.source).maps, kept_thumbnails(self.run))
        except SonargridError as exc:
            return Section("explorer", "5b. Explorer").add(Text(f"The maps could not be built: {exc}", "warning"))

    @_timed
    def facts_section(self) -> Section:
        s = Section("facts", "6. Run facts")
        run, man = self.run, self.run.manifest
        log_rows, logs = [], {}
        for key, path in (run.config.get("logs") or {}).items():
            info = {"path": path, "readings": (man.get("logs") or {}).get(key, {}).get("readings")}
            try:
                from ..logs import read_log

                log = read_log(path)
                t = log.frame["t_s"].to_numpy(dtype=float)
                info.update(readings=len(log), duration_s=float(t.max() - t.min()) if t.size else 0.0,
                            robot=log.robot, sonars=len(log.mounts), source=log.header.get("source"))
            except (SonargridError, KeyError) as exc:
                info["problem"] = str(exc)
            logs[key] = info
            log_rows.append((key, path, info.get("readings"), info.get("duration_s"), info.get("robot"),
                             info.get("sonars"), info.get("source") or info.get("problem")))
        s.add(Table("Logs: a is mapped; b, when present, is the second run for the two-run agreement.",
                    ("log", "path", "readings", "duration (s)", "robot", "sonars", "source"), tuple(log_rows)))
        g = run.config.get("grid") or {}
        build_s = None
        if "build_ms" in run.results:
            build_s = float(np.nansum(run.results["build_ms"].to_numpy(dtype=float))) / 1000
        facts = {
            "status": run.status, "n_points": run.n_points, "done": len(run.results),
            "failed": int(run.results["error"].notna().sum()) if "error" in run.results else 0,
            "model": run.model, "grid": g, "started": man.get("started"), "ended": man.get("ended"),
            "wall_s": man.get("last_wall_s"), "table_build_s": man.get("table_build_s"),
            "map_build_s_total": build_s, "backend": man.get("backend"), "jobs": man.get("jobs"),
            "resumed": man.get("resumed"), "versions": man.get("versions", {}), "machine": man.get("machine", {}),
            "logs": logs, "maps_saved": (run.dir / "maps.npy").exists(), "maps_rebuilt": self.source.rebuilt,
        }
        rows = [("status", facts["status"]), ("points done / asked", f"{facts['done']} / {facts['n_points']}"),
                ("points failed", facts["failed"]), ("model", run.model),
                ("grid", f"{g.get('size', ['?', '?'])[0]} x {g.get('size', ['?', '?'])[1]} cells of "
                         f"{g.get('resolution')} m, origin {g.get('origin')}"),
                ("started / ended", f"{facts['started']} / {facts['ended']}"),
                ("sweep wall time (s)", facts["wall_s"]), ("geometry tables (s)", facts["table_build_s"]),
                ("map building, summed over workers (s)", build_s),
                ("backend, workers", f"{facts['backend']}, {facts['jobs']}"),
                ("maps kept (--save-maps)", facts["maps_saved"]),
                ("maps rebuilt for this report", self.source.rebuilt)]
        rows += [(f"version: {k}", v) for k, v in facts["versions"].items()]
        rows += [(f"machine: {k}", v) for k, v in facts["machine"].items()]
        s.add(Table("The sweep.", ("fact", "value"), tuple(rows)))
        s.add(Text("The resolved config (config.yaml):"))
        s.add(Pre(yaml.safe_dump(run.config, sort_keys=False)))
        self.summary["facts"] = facts
        return s

    # ------------------------------------------------------------------ all
    def build(self) -> ReportOutcome:
        with Drawer() as self.drawer:
            return self._build()

    def _build(self) -> ReportOutcome:
        run = self.run
        doc = Document(f"sonargrid report: {run.config.get('name', run.dir.name)} ({run.model} model)")
        done, failed = len(run.results), int(run.results["error"].notna().sum()) if "error" in run.results else 0
        if not run.complete:
            todo = ("wait for the sweep to finish (if it was killed, run the same `sonargrid sweep` command "
                    "again)" if run.status == "running" else
                    "finish the sweep (run the same `sonargrid sweep` command again)")
            doc.banner.append(Text(
                f"This run is {run.status.upper()}: {done} of {run.n_points} points have results. The report "
                f"covers only those points; {todo} and rebuild the report for the full picture.", "warning"))
        changed = _changed_inputs(run)
        if changed:
            doc.banner.append(Text(
                f"Inputs changed since the sweep ran ({', '.join(changed)}): the maps this report rebuilds and "
                "Figure 6 use the current files and may not match the sweep's numbers. Rerun the sweep with --new.",
                "warning"))
        for warning in self.all_run.warnings:
            doc.banner.append(Text(warning, "warning"))
        if failed:
            doc.banner.append(Text(f"{failed} of {done} points failed (see the results' error column); they are "
                                   "left out of every table and figure.", "warning"))
        self.summary["run"] = {"dir": str(run.dir), "name": run.config.get("name"), "model": run.model,
                               "status": run.status, "complete": run.complete, "n_points": run.n_points,
                               "done": done, "failed": failed, "parameters": list(run.parameters),
                               "bins": self.bins}
        with timed(self.seconds, "numbers"):
            tables = vsdns_tables(run, self.bins) if done else None
            analysis = truth_analysis(run) if done else None
            reproduced = reproduction_section(run.results, self.bins) if done else None
        if reproduced is not None:
            self.summary["reproduction"] = [
                {"caption": b.caption, "columns": list(b.columns), "rows": [list(r) for r in b.rows]}
                if isinstance(b, Table) else {"text": b.text} for b in reproduced.blocks]
        # computed in this order, shown in the page's: Section 3 asks for two figures that need no map
        # before it builds the first maps (numba loading its kernels, log a's table: about a second of
        # CPU), so the drawing workers are busy meanwhile
        models, vsdns = self.models_section(), self.vsdns_section(tables)
        doc.sections = [models, self.compare_section(), vsdns, *([reproduced] if reproduced is not None else []),
                        self.measures_section(), self.truth_section(analysis),
                        *[e for e in [self.explorer()] if e is not None], self.facts_section()]
        with timed(self.seconds, "peers"):
            doc.sections += [p for p in [peers_section(self.all_run, self.source, self.fig, self.drawer.draw)]
                             if p is not None]
        if run is not self.all_run:
            model, fusion = combinations(self.all_run.results)[0]
            doc.banner.append(Text(f"This sweep holds {len(combinations(self.all_run.results))} model x rule runs: "
                                   f"sections 1 to 5 cover the first ({model} under {fusion}, {len(run.results)} "
                                   "points); the Peers section compares them all."))
        if analysis is not None:
            doc.banner.append(Text(analysis["verdict"], "verdict"))
        figures = tuple(f.path for f in doc.figures())
        self.summary["figures"] = [f"figures/{p.name}" for p in figures]
        self.summary["notes"] = run.notes
        self.summary["warnings"] = list(self.all_run.warnings)
        with timed(self.seconds, "ros maps"):
            self.summary["ros_maps"] = export_best_maps(self.source, self.summary, self.out)  # map_server pairs
        summary = _clean(_in_page_order(self.summary))
        with timed(self.seconds, "waiting for the figures"):
            self.drawer.wait()  # the pages embed or link the figures
        with timed(self.seconds, "writing"):
            (self.out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False))
            (self.out / "summary.md").write_text(render_markdown(doc, self.out))
            index = self.out / "index.html"
            index.write_text(render_html(doc), encoding="utf-8")
        return ReportOutcome(self.out, index, figures, run.complete, run.status, summary,
                             tuple(self.all_run.warnings), self.seconds, dict(self.drawer.seconds),
                             tuple(self.cached_figures))


#: summary.json's keys in the order of the page's sections (which are computed in another order)
SUMMARY_KEYS = ("run", "reproduction", "figure6", "tendencies", "vsdns", "derivative_best", "agreement_best",
                "recommendation", "task", "truth", "facts", "figures", "notes", "warnings", "ros_maps")


def _in_page_order(summary: dict) -> dict:
    """``summary`` with :data:`SUMMARY_KEYS` first, in their order, then any other key as it came."""
    rank = {key: i for i, key in enumerate(SUMMARY_KEYS)}
    return dict(sorted(summary.items(), key=lambda item: rank.get(item[0], len(rank))))


def _changed_inputs(run: Run) -> list[str]:
    """Which of the sweep's logs and truth differ now from the hashes in its manifest."""
    from ..sweep.store import file_hash

    recorded = (run.manifest.get("fingerprint") or {}).get("logs") or {}
    paths = dict(run.config.get("logs") or {})
    if run.config.get("truth"):
        paths["truth"] = run.config["truth"]
    changed = []
    for key, digest in recorded.items():
        path = paths.get(key)
        try:
            if path is None or file_hash(Path(path)) != digest:
                changed.append(f"log {key}" if key != "truth" else "truth")
        except OSError:
            changed.append(f"log {key} (missing)" if key != "truth" else "truth (missing)")
    return changed


def _wrap(text: str, width: int = 48) -> str:
    """Break long title lines at '; ' so panel titles stay inside their map."""
    out = []
    for line in text.split("\n"):
        current = ""
        for part in line.split("; "):
            candidate = part if not current else current + "; " + part
            if len(candidate) > width and current:
                out.append(current + ";")
                current = part
            else:
                current = candidate
        out.append(current)
    return "\n".join(out)


def build_report(run_dir: str | Path, out_dir: str | Path | None = None, bins: int | None = None,
                 force: bool = False) -> ReportOutcome:
    """Write the report of the sweep in ``run_dir`` to ``out_dir`` (default ``run_dir/report``).

    A report replaces the ``index.html`` and ``figures/*.png`` of an earlier one; another
    existing, non-empty directory is refused unless ``force``.

    Raises
    ------
    InputError
        When ``run_dir`` is not a run directory, or ``out_dir`` is a directory this did not write.
    """
    run = open_run(run_dir)
    bins = _checked_bins(bins, run)  # before anything is written
    default = run.dir / "report"
    out = Path(out_dir) if out_dir is not None else default
    if not force:
        _check_replaceable(out, default)
    out.mkdir(parents=True, exist_ok=True)
    (out / REPORT_MARKER).write_text("written by `sonargrid report`: it may replace this directory's report\n")
    from ..metrics._validate import MetricInputError

    try:
        return _Builder(run, out, bins).build()
    except MetricInputError as exc:  # open_run checks the results; a value it let through, at least located
        raise InputError(run.dir, f"a value in this run's results or true map the report cannot use: {exc}") \
            from None


def _check_replaceable(out: Path, default: Path) -> None:
    """Refuse an existing, non-empty directory that is not a report (the run's own report
    directory is always one, so reports written before the marker existed are rebuilt too)."""
    if not out.is_dir() or out.resolve() == default.resolve() or (out / REPORT_MARKER).exists():
        return
    if any(out.iterdir()):
        raise InputError(out, "exists and is not a report written by `sonargrid report` (its index.html "
                         "and figures/*.png would be replaced): use --force, or another --out")
