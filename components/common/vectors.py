"""Small 3-vector helpers shared by every component."""
from __future__ import annotations

import numpy as np


def cross(a, b):
    """Cross product a x b of 3-vectors, or column-wise of (3, N) arrays (np.cross costs
    ~15 us on 3-vectors; float 3-vectors go through Python floats, 0.5 instead of 1.1 us,
    the same IEEE products)."""
    if (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == (3,)
            and b.shape == (3,) and a.dtype == np.float64 and b.dtype == np.float64):
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])
