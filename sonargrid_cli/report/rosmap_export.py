"""The report's best maps as ROS map_server pairs (``report/ros_maps/NAME.yaml`` + ``.pgm``),
so the map a measure recommends opens in RViz or serves nav2 as it stands."""

from __future__ import annotations

from pathlib import Path

from ..errors import SonargridError
from ..formats.rosmap import cells_from_posterior, write_rosmap
from .run import MapSource

#: The report's choices that name one point, as (summary path, file name, what it is).
CHOICES = (
    (("truth", "best"), "truly_best", "the truly best map by the observable map score"),
    (("recommendation",), "recommended", "the recommended set (no truth known)"),
    (("derivative_best",), "derivative_best", "the lowest derivative noise (Figure 9)"),
    (("agreement_best",), "agreement_best", "the best two-run agreement (Figure 10)"),
)


def export_best_maps(source: MapSource, summary: dict, out_dir: Path) -> list[dict]:
    """Write each choice the summary holds; returns ``{name, point, yaml, pgm}`` per map written
    (paths relative to ``out_dir``), or ``{name, point, error}`` where a map could not be built."""
    folder = Path(out_dir) / "ros_maps"
    folder.mkdir(parents=True, exist_ok=True)
    for old in (*folder.glob("*.yaml"), *folder.glob("*.pgm")):  # a rebuilt report keeps no stale choice
        old.unlink()
    written = []
    for keys, name, what in CHOICES:
        choice = summary
        for k in keys:
            choice = choice.get(k) if isinstance(choice, dict) else None
        if not isinstance(choice, dict) or choice.get("point") is None:
            continue
        point = int(choice["point"])
        try:
            posterior = source.for_point(point)
        except SonargridError as exc:
            written.append({"name": name, "point": point, "error": str(exc)})
            continue
        grid = source.grid()
        yaml_path, pgm_path = write_rosmap(folder / f"{name}.yaml", cells_from_posterior(posterior),
                                           grid.resolution, (grid.x0, grid.y0),
                                           f"sonargrid report: {what}, point {point}\n"
                                           "frame: log a's (its start pose is the origin)")
        written.append({"name": name, "point": point, "yaml": str(yaml_path.relative_to(out_dir)),
                        "pgm": str(pgm_path.relative_to(out_dir))})
    return written
