"""Per-sonar facts of a sonar log: how often each transducer hears nothing, and how far.

Pure functions over a :class:`~sonargrid_cli.logs.SonarLog` (no I/O beyond reading a
world file when asked), for ``sonargrid stats`` and for comparing a simulated log with
a real one:

* :func:`sonar_stats`: per sonar its mount angle, readings, rate, share of no-echo
  readings, the echoes' range quantiles and the most frequent echo range;
* :func:`straight_mask`: the readings taken on straight stretches;
* :func:`incidence_stats`: the echo share against the angle of incidence on the
  nearest wall along each sonar's axis, where the log can be placed in a world;
* :func:`compare`: two such tables side by side with their difference.

Definitions (also in the command's help):

* a **no-echo** reading is one at or beyond the header's ``max_range_mm`` (the
  simulator writes exactly that, RosAria 5000 mm, recorded logs the firmware's maximum);
* the **range quantiles** (5/25/50/75/95 %) are over the echoes only (no-echo readings
  left out; they are counted by the no-echo share), linear interpolation;
* the **rate** is a sonar's readings per second over its own first to last reading, on
  the whole log (a RosAria import repeats each transducer's latest reading in every
  point cloud, so its rate is the cloud rate, not the firing rate);
* a reading is on a **straight stretch** when the odometry heading (``th_deg``,
  unwrapped) changes by less than ``max_turn_deg`` (2 deg) over the ``window`` (16)
  consecutive readings of the log centred on it (readings i-8 .. i+7 of the whole log,
  every sonar; cut short at the log's ends). A robot standing still counts as straight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..logs import SonarLog

QUANTILES = (5, 25, 50, 75, 95)
STRAIGHT_WINDOW = 16
STRAIGHT_MAX_TURN_DEG = 2.0
INCIDENCE_BIN_DEG = 10.0

QUANTILE_COLUMNS = tuple(f"q{q:02d}_mm" for q in QUANTILES)
#: The per-sonar table's columns, in order (``sonar`` is the index).
STAT_COLUMNS = ("mount_deg", "readings", "rate_hz", "no_echo", *QUANTILE_COLUMNS, "mode_mm", "mode_share")
#: Columns compared as a ratio ((b - a) / a) rather than a difference.
RELATIVE_COLUMNS = QUANTILE_COLUMNS + ("mode_mm",)


def no_echo(log: SonarLog) -> np.ndarray:
    """True where a reading is at or beyond the header's maximum range (nothing heard)."""
    return log.frame["range_mm"].to_numpy(dtype=float) >= log.max_range_mm


def straight_mask(log: SonarLog, window: int = STRAIGHT_WINDOW,
                  max_turn_deg: float = STRAIGHT_MAX_TURN_DEG) -> np.ndarray:
    """True for readings on straight stretches (see the module's definition).

    The heading change over a window is the spread (max - min) of the unwrapped
    odometry heading over readings ``i - window//2 .. i + window - window//2 - 1``.
    """
    if window < 1:
        raise ValueError(f"window must be at least 1 reading, got {window}")
    if not max_turn_deg > 0:
        raise ValueError(f"max_turn_deg must be > 0, got {max_turn_deg}")
    th = log.frame["th_deg"].to_numpy(dtype=float)
    if th.size == 0:
        return np.zeros(0, dtype=bool)
    unwrapped = np.degrees(np.unwrap(np.radians(th)))
    before = window // 2
    after = window - before - 1
    padded = np.concatenate([np.full(before, np.nan), unwrapped, np.full(after, np.nan)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, window)  # row i: readings i-before .. i+after
    spread = np.nanmax(windows, axis=1) - np.nanmin(windows, axis=1)
    return spread < max_turn_deg


def _rates(log: SonarLog) -> dict[int, float]:
    """Readings per second of each sonar over its own first..last reading, whole log."""
    out = {}
    for s, t in log.frame.groupby("sonar")["t_s"]:
        t = t.to_numpy(dtype=float)
        span = t[-1] - t[0] if t.size else 0.0
        out[int(s)] = (t.size - 1) / span if span > 0 else float("nan")
    return out


def sonar_stats(log: SonarLog, mask: np.ndarray | None = None, sonars=None, set_aside=()) -> pd.DataFrame:
    """The per-sonar table of ``log`` (index ``sonar``, columns :data:`STAT_COLUMNS`).

    ``mask`` (a bool per reading) restricts every column but ``rate_hz`` to the readings
    it keeps (e.g. :func:`straight_mask`). ``set_aside`` lists ranges (mm) that are a
    device's code rather than an echo (e.g. a fixed value many sonars report at the same
    instant): readings at exactly one of them are left out of every other column and
    counted in an added column ``set_aside`` (their share of the sonar's readings, before
    leaving them out; ``readings`` counts the rest). ``sonars`` lists the sonars to report
    (default: the header's ``used_sonars``, else every sonar with a reading); a sonar
    without readings gets 0 readings and NaN elsewhere.
    """
    frame = log.frame
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (len(frame),):
            raise ValueError(f"mask has shape {mask.shape}, the log has {len(frame)} readings")
    silent = no_echo(log)
    if sonars is None:
        used = log.header.get("used_sonars")
        sonars = list(used) if isinstance(used, list) and used else sorted(frame["sonar"].unique().tolist())
    sonars = [int(s) for s in sonars]
    rates = _rates(log)
    mounts = log.mounts
    keep = np.ones(len(frame), dtype=bool) if mask is None else mask
    sonar_col = frame["sonar"].to_numpy()
    ranges = frame["range_mm"].to_numpy(dtype=float)
    coded = np.isin(ranges, np.asarray(list(set_aside), dtype=float))
    rows = []
    for s in sonars:
        if not 0 <= s < len(mounts):
            raise InputError(log.path, f"sonar {s} is not in the log's header (it has sonars 0-{len(mounts) - 1})")
        before = keep & (sonar_col == s)
        sel = before & ~coded
        n = int(sel.sum())
        echoes = ranges[sel & ~silent]
        row = {"sonar": s, "mount_deg": float(mounts[s, 2]), "readings": n,
               "rate_hz": rates.get(s, float("nan")),
               "no_echo": float(silent[sel].mean()) if n else float("nan")}
        if echoes.size:
            for col, v in zip(QUANTILE_COLUMNS, np.percentile(echoes, QUANTILES)):
                row[col] = float(v)
            values, counts = np.unique(echoes, return_counts=True)
            k = int(np.argmax(counts))  # the smallest of equally frequent values
            row["mode_mm"] = float(values[k])
            row["mode_share"] = float(counts[k] / n)
        else:
            row.update({c: float("nan") for c in QUANTILE_COLUMNS + ("mode_mm", "mode_share")})
        if set_aside:
            total = int(before.sum())
            row["set_aside"] = float(coded[before].mean()) if total else float("nan")
        rows.append(row)
    columns = ["sonar", *STAT_COLUMNS] + (["set_aside"] if set_aside else [])
    table = pd.DataFrame(rows, columns=columns).set_index("sonar")
    table["readings"] = table["readings"].astype(np.int64)
    return table


# ---------------------------------------------------------------------------- world


@dataclass(frozen=True)
class Placement:
    """Where each reading's transducer was in a world, and what its axis points at."""

    incidence_deg: np.ndarray  # angle between the axis and the normal of the first wall it meets (0..90)
    wall_m: np.ndarray  # distance along the axis to that wall (inf: none)


def world_for_log(log: SonarLog, world: str | Path | None = None):
    """The :class:`~sonargrid_cli.formats.world.World` of ``world`` (a path or bundled name),
    else of the log header's ``world`` (relative to the log's folder, then its
    ``world_source``); None when neither names one."""
    from ..resources import find_config
    from ..formats.world import load_world

    if world is not None:
        return load_world(find_config(world, "world"))
    names = [log.header.get("world"), log.header.get("world_source")]
    for name in names:
        if not isinstance(name, str) or not name:
            continue
        beside = (log.path.parent if log.path is not None else Path(".")) / name
        if beside.is_file():
            return load_world(beside)
        if Path(name).is_file():
            return load_world(name)
    if any(isinstance(n, str) and n for n in names):
        shown = next(n for n in names if isinstance(n, str) and n)
        raise InputError(log.path, f"header 'world': {shown} not found (beside the log or from here); "
                         "give --world")
    return None


def place_readings(log: SonarLog, world, start_pose=None) -> Placement:
    """Cast each reading's acoustic axis into ``world``: incidence and distance of the first wall.

    The robot pose is the truth (``true_*`` columns) where the log has it, else the
    odometry, in the log's start frame, placed in the world by ``start_pose`` (default:
    the header's ``start_pose``).
    """
    from ..se2 import out_of_frame
    from ..sim.sonar import build_scene, first_hit

    if start_pose is None:
        start_pose = log.header.get("start_pose")
    if start_pose is None:
        raise InputError(log.path, "the header has no start_pose to place the log in the world; "
                         "give --start-pose X,Y,TH")
    f = log.frame
    cols = ("true_x_mm", "true_y_mm", "true_th_deg") if log.has_truth else ("x_mm", "y_mm", "th_deg")
    x, y, th = (f[c].to_numpy(dtype=float) for c in cols)
    x0, y0, th0 = float(start_pose[0]), float(start_pose[1]), math.radians(float(start_pose[2]))
    mounts = log.mounts[f["sonar"].to_numpy()]
    th_w = th0 + np.radians(th)
    rx, ry = out_of_frame((x0, y0, th0), x / 1000, y / 1000)
    sx, sy = out_of_frame((rx, ry, th_w), mounts[:, 0] / 1000, mounts[:, 1] / 1000)
    heading = th_w + np.radians(mounts[:, 2])
    scene = build_scene(world)
    incidence = np.full(len(f), np.nan)
    dist = np.full(len(f), np.inf)
    if len(scene.length) == 0 or len(f) == 0:
        return Placement(incidence, dist)
    for lo in range(0, len(f), 4096):
        S = np.stack([sx[lo:lo + 4096], sy[lo:lo + 4096]], axis=1)
        d = np.stack([np.cos(heading[lo:lo + 4096]), np.sin(heading[lo:lo + 4096])], axis=1)
        best, k = first_hit(S, d, scene)
        cos = np.abs(d[:, 0] * scene.normal[k, 0] + d[:, 1] * scene.normal[k, 1])
        found = np.isfinite(best)
        incidence[lo:lo + len(S)] = np.where(found, np.degrees(np.arccos(np.clip(cos, 0, 1))), np.nan)
        dist[lo:lo + len(S)] = best
    return Placement(incidence, dist)


def incidence_stats(log: SonarLog, placement: Placement, mask: np.ndarray | None = None,
                    bin_deg: float = INCIDENCE_BIN_DEG) -> pd.DataFrame:
    """Echo share against the angle of incidence on the first wall along the axis.

    Only readings whose axis meets a wall within the log's maximum range count (beyond
    it nothing can echo along the axis). Index: the bin's lower edge ``incidence_deg``
    (0, 10, ... 80); columns ``readings``, ``echo_share`` (1 - no-echo share) and
    ``median_wall_mm`` (median axis distance to the wall).
    """
    keep = np.isfinite(placement.wall_m) & (placement.wall_m * 1000 < log.max_range_mm)
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    heard = ~no_echo(log)
    edges = np.arange(0.0, 90.0 + 1e-9, bin_deg)
    which = np.clip(np.floor(placement.incidence_deg / bin_deg + 1e-9), 0, len(edges) - 2)  # 30 - 1e-14 is 30
    rows = []
    for b, lo in enumerate(edges[:-1]):
        sel = keep & (which == b)
        n = int(sel.sum())
        rows.append({"incidence_deg": float(lo), "readings": n,
                     "echo_share": float(heard[sel].mean()) if n else float("nan"),
                     "median_wall_mm": float(np.median(placement.wall_m[sel]) * 1000) if n else float("nan")})
    table = pd.DataFrame(rows).set_index("incidence_deg")
    table["readings"] = table["readings"].astype(np.int64)
    return table


# ---------------------------------------------------------------------------- two logs


def compare(a: pd.DataFrame, b: pd.DataFrame, names=("a", "b")) -> pd.DataFrame:
    """Two tables of the same columns side by side: ``COL_<a>``, ``COL_<b>`` and their difference.

    The difference is ``COL_rel = (b - a) / a`` for ranges (:data:`RELATIVE_COLUMNS`),
    else ``COL_diff = b - a``. Rows are the union of both indexes (NaN where one has none).
    """
    na, nb = names
    index = a.index.union(b.index)
    a, b = a.reindex(index), b.reindex(index)
    out = pd.DataFrame(index=index)
    for col in a.columns:
        if col == "mount_deg":
            out[col] = a[col].where(a[col].notna(), b[col])
            continue
        out[f"{col}_{na}"] = a[col]
        out[f"{col}_{nb}"] = b[col]
        va, vb = a[col].astype(float), b[col].astype(float)
        if col in RELATIVE_COLUMNS:
            out[f"{col}_rel"] = (vb - va) / va
        else:
            out[f"{col}_diff"] = vb - va
    return out


def format_table(table: pd.DataFrame, title: str | None = None) -> str:
    """A per-sonar (or per-bin) table as text, one metric per row and one column per sonar."""
    shown = table.T
    lines = [] if title is None else [title]

    def fmt(col: str, v) -> str:
        if isinstance(v, float) and math.isnan(v):
            return "-"
        if col.startswith(("no_echo", "mode_share", "echo_share", "set_aside")) or col.endswith("_rel"):
            return f"{v:+.3f}" if col.endswith(("_diff", "_rel")) else f"{v:.3f}"
        if col.startswith("rate_hz"):
            return f"{v:+.2f}" if col.endswith("_diff") else f"{v:.2f}"
        if col.startswith("readings"):
            return f"{int(v):+d}" if col.endswith("_diff") else f"{int(v)}"
        if col.endswith("_diff"):
            return f"{v:+.0f}"
        return f"{v:.0f}"

    header = [str(table.index.name or "")] + [f"{i:g}" if isinstance(i, float) else str(i) for i in table.index]
    body = [[str(col)] + [fmt(str(col), v) for v in shown.loc[col]] for col in shown.index]
    widths = [max(len(r[j]) for r in [header] + body) for j in range(len(header))]
    for r in [header] + body:
        lines.append("  ".join(c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(r)))
    return "\n".join(lines)
