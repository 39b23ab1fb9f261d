"""Brute-force nearest singular point of the independent reference (det C2 on cuts)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def brute_force_distance(ref, a0, b0, half=3.0, h=0.1, sample=0.1, block="horizontal"):
    """Nearest root of the reference's det C2 to (a0, b0) [rad], by cuts of both kinds.

    Cuts of fixed a and of fixed b, ``h`` deg apart over +-``half`` deg; on
    each, det C2 is sampled every ``sample`` deg over the same window and every
    sign change refined by brentq.  Cuts of both kinds keep the samples of any
    line direction at most ``h * sqrt(2)`` apart along it.
    """
    offs = np.radians(np.arange(-half, half + 1e-9, h))
    grid = np.radians(np.arange(-half, half + 1e-9, sample))
    best = math.inf
    for axis in (0, 1):
        for off in offs:

            def det(x, off=off, axis=axis):
                a, b = (a0 + off, b0 + x) if axis == 0 else (a0 + x, b0 + off)
                return ref.det_c2([0.0, a, b], block)

            v = np.array([det(x) for x in grid])
            for k in np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0):
                x = brentq(det, grid[k], grid[k + 1], xtol=1e-13)
                best = min(best, math.hypot(off, x))
    return best
