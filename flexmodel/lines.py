"""What a singular line is: a polyline on the torus, its pieces, distances, JSON.

A :class:`Line` is a traced curve of one mode in the two angles ``(a, b)``
of a :class:`~flexmodel.model.Plane` (for FLEBOT II ``(theta2, theta3)``),
stored unwrapped; :meth:`Line.pieces` splits it at the +-pi seams.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .continuation import wrap

__all__ = ["Line", "distance_to_lines", "nearest_point", "nearest_segment", "lines_json"]

TWO_PI = 2 * math.pi


@dataclass
class Line:
    """A traced singular line of one mode, as an unwrapped polyline [rad].

    ``theta2``, ``theta3`` hold the plane's first and second angles (named
    ``names``; for FLEBOT II theta2 and theta3), continuous (not wrapped); ``closed`` says the
    curve returned to its start on the torus.  :meth:`pieces` splits it at
    the +-pi seams for display.  ``unknowns``, where the tracer provides it,
    holds every unknown of the traced system at each point (rows ``(a, b,
    lam, phi...)`` of the labelled system), from which a nearby parameter set
    can continue the line.
    """

    mode: int
    theta2: np.ndarray  # the plane's first angle, a
    theta3: np.ndarray  # the plane's second angle, b
    closed: bool
    names: tuple[str, str] = ("theta2", "theta3")
    unknowns: np.ndarray | None = field(default=None, repr=False, compare=False)

    def pieces(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The polyline wrapped to (-pi, pi]^2, split where it crosses a seam.

        A piece that ends on a seam ends exactly at +-pi in that angle, and
        the next one starts there at -+pi (the crossing is interpolated
        linearly inside a segment of the polyline; both seams crossed in one
        segment near a corner are split in order).
        """
        a, b = self.theta2, self.theta3
        k = lambda x: np.ceil((x - math.pi) / TWO_PI)  # noqa: E731  x - 2 pi k in (-pi, pi]
        ka, kb = k(a), k(b)
        pieces: list[tuple[np.ndarray, np.ndarray]] = []
        off = [ka[0], kb[0]]
        cur = [[a[0] - TWO_PI * off[0]], [b[0] - TWO_PI * off[1]]]
        for j in range(1, len(a)):
            seg = (a[j - 1], b[j - 1]), (a[j], b[j])
            crossings = []
            for axis, kk in ((0, ka), (1, kb)):
                lo, hi = kk[j - 1], kk[j]
                for n in range(int(min(lo, hi)), int(max(lo, hi))):
                    seam = math.pi + TWO_PI * n
                    x0, x1 = seg[0][axis], seg[1][axis]
                    crossings.append(((seam - x0) / (x1 - x0), axis, n, hi > lo))
            for t, axis, n, up in sorted(crossings):
                pt = [seg[0][i] + t * (seg[1][i] - seg[0][i]) for i in (0, 1)]
                end = [pt[i] - TWO_PI * off[i] for i in (0, 1)]
                end[axis] = math.pi if up else -math.pi
                cur[0].append(end[0])
                cur[1].append(end[1])
                pieces.append((np.array(cur[0]), np.array(cur[1])))
                off[axis] = n + 1 if up else n
                start = [pt[i] - TWO_PI * off[i] for i in (0, 1)]
                start[axis] = -math.pi if up else math.pi
                cur = [[start[0]], [start[1]]]
            cur[0].append(a[j] - TWO_PI * off[0])
            cur[1].append(b[j] - TWO_PI * off[1])
        pieces.append((np.array(cur[0]), np.array(cur[1])))
        return [p for p in pieces if len(p[0]) > 1]


def distance_to_lines(
    lines: list[Line], theta2: float, theta3: float, mode: int | None = None
) -> float:
    """Euclidean distance on the torus from (a, b) = (theta2, theta3) to the polylines [rad].

    Point-to-segment distances; the chord error of the polyline is below
    ``step^2 * curvature / 8`` (about 1e-6 rad for the default step).
    """
    return nearest_point(lines, theta2, theta3, mode)[0]


def nearest_segment(
    lines: list[Line], a: float, b: float, mode: int | None = None
) -> tuple[float, int, int, float]:
    """(distance, line index, segment k, t in [0, 1]) of the nearest polyline point on the torus.

    The point is ``P[k] + t (P[k+1] - P[k])`` of line ``lines[index]``;
    ``(inf, -1, -1, nan)`` if no line (of ``mode``) is given.
    """
    best = (math.inf, -1, -1, math.nan)
    for i, ln in enumerate(lines):
        if mode is not None and ln.mode != mode:
            continue
        da = np.asarray(wrap(ln.theta2 - a))
        db = np.asarray(wrap(ln.theta3 - b))
        sa, sb = np.diff(ln.theta2), np.diff(ln.theta3)
        a0, b0 = da[:-1], db[:-1]
        L2 = sa**2 + sb**2
        t = np.clip(-(a0 * sa + b0 * sb) / np.where(L2 > 0, L2, 1), 0, 1)
        d = np.hypot(a0 + t * sa, b0 + t * sb)
        k = int(np.argmin(d))
        if d[k] < best[0]:
            best = (float(d[k]), i, k, float(t[k]))
    return best


def nearest_point(
    lines: list[Line], a: float, b: float, mode: int | None = None
) -> tuple[float, float, float, int]:
    """(distance, a*, b*, mode) of the nearest point of the polylines on the torus [rad]."""
    d, i, k, t = nearest_segment(lines, a, b, mode)
    if i < 0:
        return (math.inf, math.nan, math.nan, 0)
    ln = lines[i]
    pa = float(wrap(ln.theta2[k] + t * (ln.theta2[k + 1] - ln.theta2[k])))
    pb = float(wrap(ln.theta3[k] + t * (ln.theta3[k + 1] - ln.theta3[k])))
    return (d, pa, pb, ln.mode)


def lines_json(lines: list[Line]) -> list[dict[str, object]]:
    """Polylines for JSON: one entry per seam-split piece, angles in degrees.

    Keys ``mode`` and ``<angle>_deg`` for the plane's two angles.
    """
    out: list[dict[str, object]] = []
    for ln in lines:
        ka, kb = (f"{n}_deg" for n in ln.names)
        for a, b in ln.pieces():
            out.append({"mode": ln.mode, ka: np.degrees(a), kb: np.degrees(b)})
    return out
