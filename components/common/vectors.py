"""Small 3-vector helpers shared by every component."""
from __future__ import annotations

import numpy as np


def cross(a, b):
    """Cross product a x b of 3-vectors, or column-wise of (3, N) arrays (np.cross costs
    ~15 us on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])
