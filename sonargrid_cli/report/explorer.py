"""The report's explorer: every map of the sweep behind a scatter, to judge the maps by eye.

A scatter of any ground-free measure (x) against any other column of the results (y:
the truth scores where known, the parameters, the counts); hovering or clicking a point
shows its map and parameters, beside the map the x measure picks and the truly best one
(by the y column when it is a truth score, else by the map score).

Plain JavaScript over embedded data, no plotting library: Bokeh's or Plotly's standalone
page inlines about 1 and 3.5 MB of script, and neither holds the maps, which are the bulk
and would need this same encoding anyway. The maps are quantised to :data:`LEVELS` values
(odd, so 0.5, unknown, stays exactly white) and packed as one palette PNG sprite sheet
whose palette is the report's colour map (red occupied, blue empty, white unknown): the
browser's own PNG decoder unpacks it, the page draws a map by copying its tile onto a
canvas, and PNG's row filters and deflate shrink a sweep of 1440 maps of 100 x 100 to
about 1.5 KB a map. The results' columns travel as JSON (4 significant digits). Nothing
is fetched at view time.
"""

from __future__ import annotations

import base64
import io
import json
import math
from html import escape
from typing import Callable

import numpy as np
import pandas as pd

from ..render.thumbnails import LEVELS, MAX_KEPT, NOT_BUILT, thumbnails
from .document import Html, Section, Text
from .run import PARAMETER_LABELS, Run

#: Columns that are no property of a map (or the same for every map of a run).
SKIPPED = ("point", "build_ms", "error")
#: Significant digits of the columns' values on the page.
DIGITS = 4
#: Maps asked for at a time.
CHUNK = 256


def _palette() -> list[int]:
    """The report's map colour map (``render.maps.MAP_CMAP``) at the levels, as a PNG palette."""
    from matplotlib import colormaps

    from ..render.maps import MAP_CMAP

    rgb = colormaps[MAP_CMAP](np.linspace(0.0, 1.0, LEVELS))[:, :3]
    rgb[LEVELS // 2] = 1.0  # unknown: white exactly
    return [int(round(255 * c)) for c in rgb.reshape(-1)]


def sprite_sheet(tiles: np.ndarray) -> tuple[bytes, int]:
    """Thumbnails ``(K, ty, tx)`` (:func:`thumbnails`) as one palette PNG, ``columns`` tiles a row,
    each drawn north up (row 0 of a map is the grid's bottom row); returns the PNG and ``columns``."""
    from PIL import Image

    k, ny, nx = tiles.shape
    columns = max(1, math.ceil(math.sqrt(k * ny / nx)))
    rows = math.ceil(k / columns)
    sheet = np.full((rows * ny, columns * nx), LEVELS // 2, np.uint8)
    for i in range(k):
        r, c = divmod(i, columns)
        sheet[r * ny:(r + 1) * ny, c * nx:(c + 1) * nx] = tiles[i][::-1]
    image = Image.fromarray(sheet, mode="P")
    image.putpalette(_palette())
    out = io.BytesIO()
    image.save(out, format="PNG")  # zlib level 6: within 5% of level 9 and optimize, five times faster
    return out.getvalue(), columns


def _values(series) -> list:
    v = np.asarray(pd.to_numeric(series, errors="coerce"), dtype=float)
    return [float(f"{x:.{DIGITS}g}") if math.isfinite(x) else None for x in v]


def _best(values, higher_is_better: bool) -> int:
    """Position of the best finite value (the first of equals), -1 when none is finite."""
    v = np.asarray(pd.to_numeric(values, errors="coerce"), dtype=float) * (1.0 if higher_is_better else -1.0)
    return int(np.nanargmax(v)) if np.isfinite(v).any() else -1


def explorer_data(run: Run, frame: pd.DataFrame) -> dict:
    """What the page's script reads: the columns, which are measures and truths (with their
    direction), the parameters and the x and y to show first."""
    from ..study.verdict import STATIC_TRUTHS, TASK_TRUTHS, available

    measures = [m for m in available(frame) if np.isfinite(m.values(frame)).any()]
    columns = {m.key: _values(m.values(frame)) for m in measures}
    truths = [t for t in (*STATIC_TRUTHS, *TASK_TRUTHS) if t.key in frame
              and np.isfinite(pd.to_numeric(frame[t.key], errors="coerce")).any()]
    others = []  # the parameters (shown with every map), then any column that tells the maps apart
    parameters = [p for p in run.parameters if p in frame]
    for name in [*parameters, *frame.columns]:
        if name in SKIPPED or name in columns:
            continue
        values = pd.to_numeric(frame[name], errors="coerce")
        if name in parameters or (values.notna().any() and values.nunique() > 1):
            columns[name] = _values(values)
            others.append(name)
    truth_keys = [t.key for t in truths]
    return {
        "points": [int(p) for p in frame["point"]],
        "model": [str(v) for v in frame["model"]] if "model" in frame else [run.model] * len(frame),
        "fusion": [str(v) for v in frame["fusion"]] if "fusion" in frame else ["bayes"] * len(frame),
        "parameters": parameters,
        "labels": {**{p: PARAMETER_LABELS.get(p, p) for p in run.parameters},
                   **{m.key: m.label for m in measures}, **{t.key: t.label for t in truths}},
        "measures": [m.key for m in measures],
        "truths": truth_keys,
        "others": [c for c in others if c not in truth_keys],
        "columns": columns,
        # each measure's pick and each truth's best, at full precision (the columns are rounded)
        "best": {**{m.key: _best(m.values(frame), m.higher_is_better) for m in measures},
                 **{t.key: _best(frame[t.key], t.higher_is_better) for t in truths}},
        "x": measures[0].key if measures else None,
        "y": "map_score" if "map_score" in truth_keys else (truth_keys or [None])[0],
    }


def kept_thumbnails(run: Run):
    """The sweep's ``thumbs.npy`` (memory-mapped), or None: absent (a run of before it, or of more
    than :data:`MAX_KEPT` points), unreadable, or not of this run's points and grid (a note says so)."""
    path = run.dir / "thumbs.npy"
    if not path.exists():
        return None
    from ..errors import InputError
    from ..npyfile import load_npy
    from ..render.thumbnails import thumbnail_shape

    try:
        kept = load_npy(path, mmap=True)
    except InputError as exc:
        run.notes.append(f"thumbs.npy is unreadable ({exc.reason}); the explorer's maps were rebuilt")
        return None
    grid = run.grid
    points = int(run.results["point"].max()) + 1 if len(run.results) else 0
    if kept.dtype != np.uint8 or kept.ndim != 3 or kept.shape[0] < points or (
            grid is not None and kept.shape[1:] != thumbnail_shape(grid.ny, grid.nx)):
        run.notes.append(f"thumbs.npy has shape {kept.shape}, not this run's: the explorer's maps were rebuilt")
        return None
    return kept


def tiles_of(points: np.ndarray, maps_of: Callable[[np.ndarray], np.ndarray], kept=None) -> np.ndarray:
    """The thumbnails of ``points``: the sweep's own (``kept``, its ``thumbs.npy``) where it built
    them, the others from ``maps_of(points)`` (asked for :data:`CHUNK` at a time, so a large
    grid's stack never sits in memory whole)."""
    out = []
    for i in range(0, len(points), CHUNK):
        chunk = points[i:i + CHUNK]
        tiles = None if kept is None else np.asarray(kept[chunk])
        missing = np.arange(len(chunk)) if tiles is None else np.flatnonzero((tiles == NOT_BUILT).any(axis=(1, 2)))
        if len(missing):
            built = thumbnails(maps_of(chunk[missing]))
            tiles = built if tiles is None else tiles.copy()
            tiles[missing] = built
        out.append(tiles)
    return np.concatenate(out)


def explorer_section(run: Run, maps_of: Callable[[np.ndarray], np.ndarray], kept=None) -> Section | None:
    """The explorer over ``run``'s rows without an error; ``maps_of(points)`` gives the maps of
    points whose thumbnail the sweep did not keep (``kept``: its ``thumbs.npy``, or None).
    None when no ground-free measure has a value."""
    frame = run.ok.reset_index(drop=True)
    data = explorer_data(run, frame)
    if data["x"] is None:
        return None
    s = Section("explorer", "5b. Explorer: every map of the sweep, by eye")
    if len(frame) > MAX_KEPT:
        s.add(Text(f"This run has {len(frame)} maps, more than the {MAX_KEPT} the explorer embeds in a page: "
                   "open the run from Python instead (sonargrid_cli.api.open_run(RUN).map(point)).", "warning"))
        return s
    points = frame["point"].to_numpy()
    tiles = tiles_of(points, maps_of, kept)
    png, columns = sprite_sheet(tiles)
    data.update(nx=int(tiles.shape[2]), ny=int(tiles.shape[1]), tiles=columns, canvas=CANVAS,
                sprite="data:image/png;base64," + base64.b64encode(png).decode("ascii"))
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    caption = (f"Each dot is one of the {len(frame)} maps: choose a ground-free measure (x) and any other column "
               "(y). Hover over or click a dot to see its map and parameters (left), beside the map the x "
               "measure picks (red ring) and the truly best map by the y column when it is a truth score, "
               "else by the map score (green ring). Maps are shown at "
               f"{LEVELS} levels of P(occupied) (red occupied, blue empty, white unknown).")
    s.add(Html(_page(payload, caption), caption + " (Interactive: in index.html only.)"))
    return s


def _page(payload: str, caption: str) -> str:
    panels = "".join(
        f'<figure class="ex-panel"><canvas id="ex-map-{key}" width="{CANVAS}" height="{CANVAS}"></canvas>'
        f'<figcaption id="ex-cap-{key}">{escape(title)}</figcaption></figure>'
        for key, title in (("point", "hover over or click a dot"), ("pick", "the measure's pick"),
                           ("best", "the truly best map")))
    return (f'<div id="explorer"><style>{STYLE}</style>'
            '<p class="ex-controls"><label>x <select id="ex-x"></select></label> '
            '<label>y <select id="ex-y"></select></label></p>'
            f'<svg id="ex-plot" width="{PLOT_W}" height="{PLOT_H}" role="img" aria-label="scatter"></svg>'
            f'<div class="ex-panels">{panels}</div><table id="ex-params"></table>'
            f'<p class="ex-caption">{escape(caption)}</p>'
            f'<script id="ex-data" type="application/json">{payload}</script>'
            f"<script>{SCRIPT}</script></div>")


CANVAS = 220
PLOT_W, PLOT_H = 640, 420
STYLE = """
#explorer{border:1px solid #ccc;padding:.6em;margin:1em 0}#explorer select{max-width:320px}
.ex-panels{display:flex;gap:10px;flex-wrap:wrap}.ex-panel{margin:0;text-align:center;width:230px}
.ex-panel canvas{border:1px solid #bbb;image-rendering:pixelated}.ex-panel figcaption{font-size:.8em}
#ex-plot circle{cursor:pointer}#ex-plot text{font-size:11px}.ex-caption{font-size:.9em;color:#333}
"""

SCRIPT = r"""
(function () {
  var D = JSON.parse(document.getElementById('ex-data').textContent);
  var N = D.points.length, SVG = 'http://www.w3.org/2000/svg';
  var plot = document.getElementById('ex-plot'), W = +plot.getAttribute('width'), H = +plot.getAttribute('height');
  var M = {l: 70, r: 15, t: 12, b: 42}, sheet = new Image(), current = null;
  var xs = document.getElementById('ex-x'), ys = document.getElementById('ex-y');
  function label(k) { return D.labels[k] || k; }
  function option(sel, k) { var o = document.createElement('option'); o.value = k; o.textContent = label(k); sel.appendChild(o); }
  D.measures.forEach(function (k) { option(xs, k); });
  D.truths.concat(D.measures).forEach(function (k) { option(ys, k); });
  D.others.forEach(function (k) { option(ys, k); });
  xs.value = D.x; ys.value = D.y || D.measures[D.measures.length > 1 ? 1 : 0];
  function isTruth(k) { return D.truths.indexOf(k) >= 0; }
  function best(k) { return k in D.best ? D.best[k] : -1; }  // a measure's pick, a truth's best
  function truthKey() { return isTruth(ys.value) ? ys.value : (D.columns.map_score ? 'map_score' : null); }
  function draw(canvas, i) {
    var s = Math.max(1, Math.floor(D.canvas / Math.max(D.nx, D.ny)));  // whole pixels per cell
    canvas.width = D.nx * s; canvas.height = D.ny * s;
    var ctx = canvas.getContext('2d');
    ctx.fillStyle = '#eee'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    canvas.removeAttribute('data-point');
    if (i < 0) return;
    var col = i % D.tiles, row = Math.floor(i / D.tiles);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(sheet, col * D.nx, row * D.ny, D.nx, D.ny, 0, 0, D.nx * s, D.ny * s);
    canvas.setAttribute('data-point', D.points[i]);
    canvas.setAttribute('data-scale', s);
  }
  function fmt(v) { return v === null || v === undefined ? '–' : String(v); }
  function params(i) {
    return D.parameters.map(function (p) { return label(p) + '=' + fmt(D.columns[p] ? D.columns[p][i] : null); }).join(', ');
  }
  function caption(key, i, what) {
    var el = document.getElementById('ex-cap-' + key);
    el.textContent = i < 0 ? what + ': none' : what + ': point ' + D.points[i] + ' (' + D.model[i] + ', ' + D.fusion[i] + '; ' + params(i) + '); ' +
      label(xs.value) + ' ' + fmt(D.columns[xs.value][i]) + ', ' + label(ys.value) + ' ' + fmt(D.columns[ys.value][i]);
  }
  function show(i) {
    current = i;
    draw(document.getElementById('ex-map-point'), i);
    caption('point', i, 'this map');
    var rows = '<tr><th>point</th><td>' + D.points[i] + '</td></tr><tr><th>model, fusion</th><td>' + D.model[i] + ', ' + D.fusion[i] + '</td></tr>';
    var keys = D.parameters.concat([xs.value, ys.value]).concat(D.truths);
    keys.filter(function (k, j) { return keys.indexOf(k) === j; }).forEach(function (k) {
      rows += '<tr><th>' + label(k) + '</th><td>' + fmt(D.columns[k] ? D.columns[k][i] : null) + '</td></tr>';
    });
    document.getElementById('ex-params').innerHTML = rows;
    mark('ex-current', i, '#000', 7);
  }
  function mark(id, i, colour, r) {
    var old = document.getElementById(id); if (old) old.remove();
    var dot = i >= 0 && plot.querySelector('circle[data-i="' + i + '"]');
    if (!dot) return;
    var c = document.createElementNS(SVG, 'circle');
    c.setAttribute('id', id); c.setAttribute('cx', dot.getAttribute('cx')); c.setAttribute('cy', dot.getAttribute('cy'));
    c.setAttribute('r', r); c.setAttribute('fill', 'none'); c.setAttribute('stroke', colour); c.setAttribute('stroke-width', 2);
    c.setAttribute('pointer-events', 'none'); plot.appendChild(c);
  }
  function ticks(lo, hi) {
    var step = Math.pow(10, Math.floor(Math.log10((hi - lo) / 4 || 1))), out = [];
    while ((hi - lo) / step > 6) step *= 2;
    for (var t = Math.ceil(lo / step) * step; t <= hi + 1e-12 * Math.abs(hi); t += step) out.push(+t.toPrecision(6));
    return out;
  }
  function text(x, y, s, anchor, rotate) {
    var t = document.createElementNS(SVG, 'text'); t.setAttribute('x', x); t.setAttribute('y', y);
    t.setAttribute('text-anchor', anchor); if (rotate) t.setAttribute('transform', 'rotate(-90 ' + x + ' ' + y + ')');
    t.textContent = s; plot.appendChild(t);
  }
  function render() {
    while (plot.firstChild) plot.removeChild(plot.firstChild);
    var xv = D.columns[xs.value], yv = D.columns[ys.value], keep = [];
    for (var i = 0; i < N; i++) if (xv[i] !== null && yv[i] !== null) keep.push(i);
    if (!keep.length) { text(W / 2, H / 2, 'no map has both values', 'middle'); return; }
    var x0 = Math.min.apply(null, keep.map(function (i) { return xv[i]; })), x1 = Math.max.apply(null, keep.map(function (i) { return xv[i]; }));
    var y0 = Math.min.apply(null, keep.map(function (i) { return yv[i]; })), y1 = Math.max.apply(null, keep.map(function (i) { return yv[i]; }));
    if (x1 === x0) { x0 -= 1; x1 += 1; } if (y1 === y0) { y0 -= 1; y1 += 1; }
    function px(v) { return M.l + (v - x0) / (x1 - x0) * (W - M.l - M.r); }
    function py(v) { return H - M.b - (v - y0) / (y1 - y0) * (H - M.t - M.b); }
    ticks(x0, x1).forEach(function (t) { text(px(t), H - M.b + 14, t, 'middle'); });
    ticks(y0, y1).forEach(function (t) { text(M.l - 4, py(t) + 4, t, 'end'); });
    text((M.l + W - M.r) / 2, H - 6, label(xs.value), 'middle');
    text(14, (M.t + H - M.b) / 2, label(ys.value), 'middle', true);
    keep.forEach(function (i) {
      var c = document.createElementNS(SVG, 'circle');
      c.setAttribute('cx', px(xv[i]).toFixed(1)); c.setAttribute('cy', py(yv[i]).toFixed(1)); c.setAttribute('r', 3);
      c.setAttribute('fill', '#4a6fa5'); c.setAttribute('fill-opacity', 0.55); c.setAttribute('data-i', i);
      c.setAttribute('data-point', D.points[i]);
      c.addEventListener('mouseenter', function () { show(i); });
      c.addEventListener('click', function () { show(i); });
      plot.appendChild(c);
    });
    var pick = best(xs.value), tk = truthKey(), top = tk ? best(tk) : -1;
    draw(document.getElementById('ex-map-pick'), pick);
    caption('pick', pick, label(xs.value) + "'s pick");
    draw(document.getElementById('ex-map-best'), top);
    caption('best', top, tk ? 'best by ' + label(tk) : 'no truth known');
    mark('ex-pick', pick, '#d62728', 6); mark('ex-best', top, '#2ca02c', 9);
    if (current !== null) show(current);
  }
  xs.addEventListener('change', render); ys.addEventListener('change', render);
  sheet.onload = function () { render(); document.getElementById('explorer').setAttribute('data-ready', '1'); };
  sheet.src = D.sprite;
})();
"""
