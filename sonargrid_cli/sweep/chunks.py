"""One result chunk on disk: written with its digest and page checksums, read back only whole and valid.

A chunk counts as done only when every check passes, so resume never takes a damaged
or foreign file for finished work:

- it decodes completely, every data page matching its CRC (pages are written with one);
- the digest written in its metadata matches its content (any edit of a value, e.g. a
  NaN put into ``vsdns``, or a Parquet file written by another program, fails here);
- it has the columns the sweep writes: ``point``, the parameters, ``error``, and every
  measure the evaluator wrote in this run's first chunk (the manifest's ``columns``),
  each of the same kind (integer, float, string);
- its values: points are distinct integers of the sweep, each with exactly the
  model, fusion rule and parameter values of that point (NaN for a parameter of
  another model); in every row whose ``error`` is not set the integer
  measures (counts) are whole finite numbers and no measure is infinite. (A float
  measure may be NaN where it is undefined, e.g. VSDNS of a map with no evidence; the
  digest guarantees the evaluator wrote it.)
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

DIGEST_KEY = b"sonargrid.digest"
BASE = ("point", "error")  # the columns every chunk has, besides the parameters


class BadChunk(Exception):
    """Why a chunk cannot count as done (one line)."""


def digest(frame: pd.DataFrame) -> str:
    """SHA-256 of a chunk's column names and values, in order."""
    h = hashlib.sha256("\0".join(map(str, frame.columns)).encode())
    h.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    return h.hexdigest()


def kind(series: pd.Series) -> str:
    """A column's kind for the schema: ``integer``, ``float``, ``string`` or its dtype's name."""
    dtype = series.dtype
    if pd.api.types.is_bool_dtype(dtype):
        return "bool"
    if pd.api.types.is_integer_dtype(dtype):
        return "integer"
    if pd.api.types.is_float_dtype(dtype):
        return "float"
    if pd.api.types.is_string_dtype(dtype):
        return "string"
    return str(dtype)


def column_kinds(frame: pd.DataFrame) -> dict[str, str]:
    return {str(name): kind(frame[name]) for name in frame.columns}


def to_frame(rows: list[dict]) -> pd.DataFrame:
    frame = pd.DataFrame(rows)
    for name in ("model", "fusion", "error"):
        if name in frame:
            frame[name] = frame[name].astype("string")
    return frame


def write(path: Path, frame: pd.DataFrame) -> None:
    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), DIGEST_KEY: digest(frame).encode()})
    pq.write_table(table, path, write_page_checksum=True)


def read(path: Path) -> pd.DataFrame:
    """A chunk's rows, decoded whole with page checksums verified and its digest checked."""
    try:
        table = pq.read_table(path, page_checksum_verification=True)
        frame = table.to_pandas()
    except Exception as exc:  # pyarrow's errors are not all OSError/ValueError
        detail = str(exc).splitlines()[0] if str(exc) else ""
        raise BadChunk(f"unreadable: {type(exc).__name__}: {detail}") from None
    written = (table.schema.metadata or {}).get(DIGEST_KEY)
    if written is None:
        raise BadChunk("no digest: not written by this sonargrid")
    if written.decode(errors="replace") != digest(frame):
        raise BadChunk("its content does not match its digest")
    return frame


def check(frame: pd.DataFrame, points: pd.DataFrame, measures: dict[str, str] | None) -> None:
    """Raise :class:`BadChunk` unless ``frame`` has the schema and values of the sweep of ``points``.

    ``points`` is the sweep's points (index = point, one float column per parameter,
    and text columns such as ``model`` and ``fusion``);
    ``measures`` the kinds of the evaluator's other columns (None: not known yet).
    """
    text = [str(c) for c in points.columns if not pd.api.types.is_float_dtype(points[c].dtype)]
    params = [str(c) for c in points.columns if str(c) not in text]
    expected = {"point": "integer", **{c: "string" for c in text}, **{c: "float" for c in params},
                "error": "string"}
    for name, want in {**expected, **(measures or {})}.items():
        if name not in frame.columns:
            raise BadChunk(f"no column {name!r}")
        got = kind(frame[name])
        if got != want and not (want == "integer" and got == "float" and name in (measures or {})):
            raise BadChunk(f"column {name!r} is {got}, expected {want}")  # (a failed row makes counts float)
    if len(frame) == 0:
        raise BadChunk("no rows")
    point = frame["point"].to_numpy()
    if point.min() < 0 or point.max() >= len(points) or len(np.unique(point)) != len(point):
        raise BadChunk(f"points must be distinct, in 0..{len(points) - 1}")
    if params and not np.array_equal(frame[params].to_numpy(float), points.loc[point, params].to_numpy(float),
                                     equal_nan=True):
        raise BadChunk("parameter values differ from the sweep's points")
    for name in text:
        if not (frame[name].astype(str).to_numpy() == points.loc[point, name].astype(str).to_numpy()).all():
            raise BadChunk(f"{name} differs from the sweep's points")
    ok = frame["error"].isna().to_numpy()
    errors = frame.loc[~ok, "error"]
    if (errors.str.len() == 0).any():
        raise BadChunk("an empty 'error'")
    numeric = [name for name, want in (measures or {}).items() if want in ("integer", "float")]
    block = frame.loc[ok, numeric].to_numpy(float)  # one selection: a .loc per column took most of a resume
    for i, name in enumerate(numeric):
        values = block[:, i]
        if np.isinf(values).any():
            raise BadChunk(f"an infinite {name!r}")
        if measures[name] == "integer" and not (np.isfinite(values).all() and (values == np.round(values)).all()):
            raise BadChunk(f"{name!r} is not a whole number in a row without 'error'")
