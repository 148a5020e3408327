"""Maps as small quantised thumbnails: what the report's explorer draws, and what a sweep keeps of
every map (``thumbs.npy``) so that the report need not rebuild them.

A thumbnail holds :data:`LEVELS` values of P(occupied) (odd, so 0.5, unknown, is a level of
its own) as palette indices, at most :data:`THUMB_CELLS` cells a side: a larger grid is
reduced by whole blocks of cells to the block's value farthest from unknown, so that a thin
wall or a free corridor stays in the picture. :data:`NOT_BUILT` marks a point without one.
"""

from __future__ import annotations

import math

import numpy as np

#: Quantisation levels of the thumbnails: odd, so that 0.5 is a level of its own.
LEVELS = 33
#: Thumbnails are at most this many cells a side (larger grids are reduced by blocks).
THUMB_CELLS = 128
#: The value of every cell of a point whose thumbnail was not built (no level reaches it).
NOT_BUILT = 255
#: A sweep of at most this many points keeps its thumbnails (``thumbs.npy``), and the
#: report's explorer embeds at most this many maps (the page would pass 10 MB).
MAX_KEPT = 5000


def quantise(maps: np.ndarray) -> np.ndarray:
    """Posterior maps in [0, 1] as palette indices 0..LEVELS-1 (uint8); 0.5 is LEVELS // 2."""
    return np.clip(np.rint(np.asarray(maps, dtype=float) * (LEVELS - 1)), 0, LEVELS - 1).astype(np.uint8)


def thumbnail_shape(ny: int, nx: int) -> tuple[int, int]:
    """The (ty, tx) of a thumbnail of an ny x nx grid."""
    step = max(1, math.ceil(max(ny, nx) / THUMB_CELLS))
    return math.ceil(ny / step), math.ceil(nx / step)


def thumbnails(maps: np.ndarray) -> np.ndarray:
    """Maps ``(K, ny, nx)`` quantised (:func:`quantise`) and reduced to :func:`thumbnail_shape`."""
    q = quantise(maps)
    k, ny, nx = q.shape
    step = math.ceil(max(ny, nx) / THUMB_CELLS)
    if step <= 1:
        return q
    ty, tx = thumbnail_shape(ny, nx)
    padded = np.full((k, ty * step, tx * step), LEVELS // 2, np.uint8)
    padded[:, :ny, :nx] = q
    blocks = padded.reshape(k, ty, step, tx, step).transpose(0, 1, 3, 2, 4).reshape(k, ty, tx, step * step)
    far = np.abs(blocks.astype(np.int16) - LEVELS // 2).argmax(axis=-1)
    return np.take_along_axis(blocks, far[..., None], axis=-1)[..., 0]
