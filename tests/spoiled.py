"""Spoiled ``.npy`` files for tests: a torn header, a header claiming more data than the file holds."""

import io

import numpy as np


def torn_header_npy() -> bytes:
    """A (3, 3) array whose header dict is cut inside its shape tuple (the bytes count kept)."""
    buf = io.BytesIO()
    np.save(buf, np.zeros((3, 3)))
    data = buf.getvalue()
    whole = b"'shape': (3, 3), }"
    assert whole in data
    return data.replace(whole, b"'shape': (3, 3".ljust(len(whole)))


def lying_header_npy() -> bytes:
    """A valid header claiming a 10^8 x 10^5 float64 array, followed by 9 values."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                                "shape": (10**8, 10**5)})
    return buf.getvalue() + np.zeros(9).tobytes()
