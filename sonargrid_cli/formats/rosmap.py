"""ROS ``map_server`` (and nav2) map files, both ways: a YAML beside a PGM or PNG image.

The YAML (as map_server documents it) names the ``image`` (relative to the YAML's folder),
its ``resolution`` (metres per pixel), the ``origin`` ``[x, y, yaw]`` (the pose of the
lower-left pixel's lower-left corner in the map frame; yaw counter-clockwise, radians),
``negate`` (0/1: swap white and black), ``occupied_thresh``, ``free_thresh`` and the
optional ``mode`` (``trinary``, the default, or ``scale``). A pixel of value v (0..255, the
colour channels averaged) has occupancy p = (255 - v) / 255, or v / 255 when ``negate``;
p > occupied_thresh is occupied, p < free_thresh free, anything between unknown. The
image's top row is the map's highest row. (``scale`` mode would grade the cells between
the thresholds; a true map has three states, so they are unknown here too. ``raw`` mode
stores occupancy numbers, not a picture, and is refused.)

Maps are written as ``map_saver`` writes them, so every consumer (map_server, nav2, RViz)
reads them alike: a trinary P5 PGM, 0 occupied, 254 free, 205 unknown, under a YAML with
``occupied_thresh: 0.65`` and ``free_thresh: 0.196``.

Formats layer: numpy, pydantic and (for PNG only) Pillow, which matplotlib depends on.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import AfterValidator, BeforeValidator, model_validator

from ..atomic import write_atomically
from ..errors import InputError
from ..validation import Positive, Schema, fail, numbers, validate
from ..yamlfile import YamlDocument, load_yaml

#: Cell states, as a run's ``truth.npy`` holds them (there ``-1`` is "unobservable").
OCCUPIED, FREE, UNKNOWN = 1, 0, -1
#: map_saver's pixel values and the thresholds it writes with them.
PIXEL = {OCCUPIED: 0, FREE: 254, UNKNOWN: 205}
SAVER_OCCUPIED_THRESH, SAVER_FREE_THRESH = 0.65, 0.196
#: map_saver's classification of an occupancy probability: >= 0.65 occupied, <= 0.25 free.
EXPORT_OCCUPIED_P, EXPORT_FREE_P = 0.65, 0.25
MAX_IMAGE_BYTES = 256 * 1024 * 1024  # a 10 km x 10 km floor at 1 m, or a large lab at 1 cm
MAX_PIXELS = 100_000_000
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _threshold(v: float) -> float:
    if not 0.0 <= v <= 1.0:
        raise fail(f"must lie in [0, 1] (an occupancy probability; got {v:g})")
    return v


def _negate(v):
    if isinstance(v, bool) or v in (0, 1) and isinstance(v, int):
        return int(v)
    raise fail(f"must be 0 or 1 (got {v!r})")


def _mode(v):
    if v == "raw":
        raise fail("mode raw holds occupancy numbers, not a thresholded picture: sonargrid reads trinary and "
                   "scale maps")
    return v


def _image(v):
    if not isinstance(v, str) or not v.strip():
        raise fail(f"expected the image's file name (a PGM or PNG, relative to this file), got {v!r}")
    return v


Threshold = Annotated[float, AfterValidator(_threshold)]


class MapYaml(Schema):
    """The keys of a map_server YAML (all but ``mode`` required, as map_server has them)."""

    what: ClassVar[str] = "map_server"
    image: Annotated[str, BeforeValidator(_image)]
    resolution: Positive
    origin: numbers(3, "[x, y, yaw] (metres, metres, radians)")
    negate: Annotated[int, BeforeValidator(_negate)]
    occupied_thresh: Threshold
    free_thresh: Threshold
    mode: Annotated[Literal["trinary", "scale"], BeforeValidator(_mode)] = "trinary"

    @model_validator(mode="after")
    def _ordered(self):
        if not self.free_thresh < self.occupied_thresh:
            raise fail(f"must be below occupied_thresh ({self.occupied_thresh:g}; got {self.free_thresh:g})",
                       "free_thresh")
        return self


@dataclass(frozen=True)
class RosMap:
    """A map_server map: ``cells[iy, ix]`` (``OCCUPIED``, ``FREE``, ``UNKNOWN``; ``iy`` 0 the lowest
    row), ``resolution`` (m), ``origin`` (x_m, y_m, yaw_rad) of the lower-left corner."""

    cells: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    path: Path | None = None

    def pixel_centres(self, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The map-frame (x, y) of the centres of the cells where ``mask`` holds."""
        iy, ix = np.nonzero(mask)
        return self.to_map_frame((ix + 0.5) * self.resolution, (iy + 0.5) * self.resolution)

    def to_map_frame(self, u, v):
        """Points of the image's own frame (metres right and up from its lower-left corner) in the map frame."""
        x0, y0, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        return x0 + c * u - s * v, y0 + s * u + c * v

    def state_at(self, x, y) -> np.ndarray:
        """The state of the cell under each map-frame point; ``UNKNOWN`` off the image."""
        x0, y0, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = np.asarray(x, float) - x0, np.asarray(y, float) - y0
        with np.errstate(invalid="ignore", over="ignore"):
            ix = np.floor((c * dx + s * dy) / self.resolution)
            iy = np.floor((-s * dx + c * dy) / self.resolution)
        ny, nx = self.cells.shape
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        out = np.full(np.shape(ix), UNKNOWN, dtype=np.int8)
        out[inside] = self.cells[iy[inside].astype(np.int64), ix[inside].astype(np.int64)]
        return out


def is_map_yaml(data) -> bool:
    """Whether parsed YAML is a map_server map (it names an ``image``) rather than, say, a world."""
    return isinstance(data, dict) and "image" in data


def load_rosmap(path: str | Path | YamlDocument) -> RosMap:
    """Read a map_server YAML and its image into a :class:`RosMap`.

    Raises
    ------
    InputError
        ``FILE:LINE: key: reason`` for the YAML; ``IMAGE: reason`` for an image that is
        missing, of another format, torn or of the wrong size.
    """
    doc = path if isinstance(path, YamlDocument) else load_yaml(path, "map_server map")
    meta = validate(MapYaml, doc)
    image_path = Path(doc.path).parent / meta.image
    if not image_path.is_file():
        raise doc.error(("image",), f"{image_path}: no such image file")
    gray = read_gray(image_path)
    p = gray / 255.0 if meta.negate else (255.0 - gray) / 255.0
    cells = np.full(p.shape, UNKNOWN, dtype=np.int8)
    cells[p > meta.occupied_thresh] = OCCUPIED
    cells[p < meta.free_thresh] = FREE
    return RosMap(np.flipud(cells).copy(), float(meta.resolution), tuple(float(v) for v in meta.origin),
                  Path(doc.path))


def read_gray(path: Path) -> np.ndarray:
    """The image's pixels as gray levels 0..255 (float64, shape (rows, columns), top row first)."""
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_IMAGE_BYTES + 1)
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_IMAGE_BYTES:
        raise InputError(path, f"larger than {MAX_IMAGE_BYTES // 2**20} MiB: not a map image")
    if raw[:2] in (b"P5", b"P2"):
        return _pgm(path, raw)
    if raw.startswith(_PNG_SIGNATURE):
        return _png(path)
    raise InputError(path, "not a PGM (P5 or P2) or PNG image")


_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n]*\n?)*(\S+)")


def _pgm(path: Path, raw: bytes) -> np.ndarray:
    """Netpbm's gray map: magic, width, height, maxval (comments allowed), one whitespace, pixels."""
    pos, fields = 2, []
    for _ in range(3):
        m = _PGM_TOKEN.match(raw, pos)
        if m is None or not m.group(1).isdigit():
            raise InputError(path, "a torn PGM header: expected width, height and maxval")
        fields.append(int(m.group(1)))
        pos = m.end()
    width, height, maxval = fields
    if width < 1 or height < 1 or width * height > MAX_PIXELS:
        raise InputError(path, f"a PGM of {width} x {height} pixels: expected 1..{MAX_PIXELS:,} pixels")
    if not 1 <= maxval <= 65535:
        raise InputError(path, f"PGM maxval {maxval}: must be 1..65535")
    if raw[:2] == b"P2":
        try:
            values = np.array(raw[pos:].split(), dtype=np.int64)
        except ValueError:
            raise InputError(path, "a P2 PGM's pixels must be whole numbers") from None
        if values.size != width * height:
            raise InputError(path, f"a P2 PGM of {width} x {height} needs {width * height} pixel values, "
                             f"found {values.size}")
    else:
        if pos >= len(raw) or not raw[pos:pos + 1].isspace():
            raise InputError(path, "a torn PGM header: no whitespace before the pixels")
        data = raw[pos + 1:]
        size = 1 if maxval < 256 else 2
        need = width * height * size
        if len(data) != need:
            raise InputError(path, f"a P5 PGM of {width} x {height} (maxval {maxval}) needs {need} bytes of "
                             f"pixels, found {len(data)}")
        values = np.frombuffer(data, dtype=np.uint8 if size == 1 else ">u2").astype(np.int64)
    if values.max(initial=0) > maxval or values.min(initial=0) < 0:
        raise InputError(path, f"a PGM pixel beyond its maxval {maxval}")
    return values.reshape(height, width) * (255.0 / maxval)


def _png(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError  # matplotlib's own dependency

    try:
        with Image.open(path) as image:
            if image.width * image.height > MAX_PIXELS:
                raise InputError(path, f"a PNG of {image.width} x {image.height} pixels: at most {MAX_PIXELS:,}")
            if image.mode in ("I;16", "I;16B", "I"):
                return np.asarray(image, dtype=np.float64) * (255.0 / 65535.0)
            rgba = np.asarray(image.convert("RGBA"), dtype=np.float64)
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise InputError(path, f"not a readable PNG: {exc}") from None
    if (rgba[..., 3] < 255).any():
        raise InputError(path, "the PNG has transparent pixels: map_server and nav2 read transparency "
                         "differently, so flatten the image onto white or black first")
    return rgba[..., :3].mean(axis=2)


def cells_from_posterior(posterior: np.ndarray) -> np.ndarray:
    """A map's occupancy probabilities as map_saver classifies them (>= 0.65 occupied, <= 0.25 free)."""
    p = np.asarray(posterior, dtype=float)
    cells = np.full(p.shape, UNKNOWN, dtype=np.int8)
    cells[p >= EXPORT_OCCUPIED_P] = OCCUPIED
    cells[p <= EXPORT_FREE_P] = FREE
    return cells


def image_path_for(yaml_path: Path) -> Path:
    """The PGM written beside ``out.yaml``: ``out.pgm``."""
    return Path(yaml_path).with_suffix(".pgm")


def write_rosmap(yaml_path: str | Path, cells: np.ndarray, resolution: float,
                 origin: tuple[float, float], note: str = "") -> tuple[Path, Path]:
    """Write ``cells[iy, ix]`` (iy 0 the lowest row) as ``NAME.pgm`` + ``NAME.yaml``, each whole.

    ``origin`` is the (x, y) of the lower-left corner (yaw 0); ``note`` becomes a YAML comment.
    Returns the (yaml, pgm) paths.
    """
    yaml_path = Path(yaml_path)
    pgm_path = image_path_for(yaml_path)
    cells = np.asarray(cells)
    pixels = np.full(cells.shape, PIXEL[UNKNOWN], dtype=np.uint8)
    pixels[cells == OCCUPIED] = PIXEL[OCCUPIED]
    pixels[cells == FREE] = PIXEL[FREE]
    height, width = cells.shape
    header = f"P5\n# written by sonargrid\n{width} {height}\n255\n".encode("ascii")
    write_atomically(pgm_path, lambda out: out.write(header + np.flipud(pixels).tobytes()))
    comment = "".join(f"# {line}\n" for line in note.splitlines())
    text = (f"{comment}image: {pgm_path.name}\nmode: trinary\nresolution: {float(resolution)!r}\n"
            f"origin: [{float(origin[0])!r}, {float(origin[1])!r}, 0.0]\nnegate: 0\n"
            f"occupied_thresh: {SAVER_OCCUPIED_THRESH}\nfree_thresh: {SAVER_FREE_THRESH}\n")
    write_atomically(yaml_path, lambda out: out.write(text.encode("utf-8")))
    return yaml_path, pgm_path
