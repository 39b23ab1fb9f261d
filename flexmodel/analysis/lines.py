"""What a singular line is: a polyline on the torus, its pieces, distances, JSON.

A :class:`Line` is a traced curve of one mode in the two angles ``(a, b)``
of a :class:`~flexmodel.core.model.Plane` (for FLEBOT II ``(theta2, theta3)``),
stored unwrapped; :meth:`Line.pieces` splits it at the +-pi seams.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from flexmodel.core.errors import NumericalError
from flexmodel.numerics.continuation import CurveSystem, curve_tangent, project, wrap

__all__ = [
    "Line",
    "distance_to_lines",
    "nearest_point",
    "nearest_segment",
    "foot_point",
    "exact_nearest",
    "lines_json",
]

TWO_PI = 2 * math.pi


@dataclass
class Line:
    """A traced singular line of one mode, as an unwrapped polyline [rad].

    ``a``, ``b`` hold the plane's first and second angles (the joints
    ``names``; for FLEBOT II theta2 and theta3), continuous (not wrapped); ``closed`` says the
    curve returned to its start on the torus.  :meth:`pieces` splits it at
    the +-pi seams for display.  ``unknowns``, where the tracer provides it,
    holds every unknown of the traced system at each point (rows ``(a, b,
    lam, phi...)`` of the labelled system), from which a nearby parameter set
    can continue the line.  ``failure`` says why a branch could not be
    followed to its end (None when it was).

    Parameters
    ----------
    mode : int
        The mode lost on the line.
    a : ndarray
        The plane's first angle of every point, unwrapped [rad].
    b : ndarray
        Its second angle [rad].
    closed : bool
        Whether the curve returned to its start on the torus.
    names : (str, str), optional
        The joints of the two angles.
    unknowns : ndarray, optional
        The traced system's unknowns at each point.
    failure : str, optional
        Why the branch could not be followed to its end (None when it was).
    """

    mode: int
    a: np.ndarray  # the plane's first angle [rad], unwrapped
    b: np.ndarray  # the plane's second angle [rad], unwrapped
    closed: bool
    names: tuple[str, str] = ("a", "b")
    unknowns: np.ndarray | None = field(default=None, repr=False, compare=False)
    #: None for a line traced to its end (closed, or as far as ``max_points``); else why and
    #: where the continuation stopped (the line is then the part traced from its seed both ways).
    failure: str | None = field(default=None, compare=False)

    @cached_property
    def segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The polyline's steps ``(da, db)`` and their squared lengths (1 where zero) [rad, rad^2].

        Computed once (a line is not changed after it is traced): the distance of a
        point to the line (:func:`nearest_segment`) is asked at every control period
        of a scheduled run.
        """
        sa, sb = np.diff(self.a), np.diff(self.b)
        L2 = sa**2 + sb**2
        return sa, sb, np.where(L2 > 0, L2, 1)

    def pieces(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The polyline wrapped to (-pi, pi]^2, split where it crosses a seam.

        A piece that ends on a seam ends exactly at +-pi in that angle, and
        the next one starts there at -+pi (the crossing is interpolated
        linearly inside a segment of the polyline; both seams crossed in one
        segment near a corner are split in order).

        Returns
        -------
        list of (ndarray, ndarray)
            The pieces' first and second angles, wrapped to (-pi, pi] [rad].
        """
        a, b = self.a, self.b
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


def distance_to_lines(lines: list[Line], a: float, b: float, mode: int | None = None) -> float:
    """Euclidean distance on the torus from the plane's angles (a, b) to the polylines [rad].

    Point-to-segment distances; the chord error of the polyline is below
    ``step^2 * curvature / 8`` (about 1e-6 rad for the default step).

    Parameters
    ----------
    lines : list of Line
        The traced lines.
    a, b : float
        The plane's two angles of the point [rad].
    mode : int, optional
        Only the lines of this mode (default: all).

    Returns
    -------
    float
        The distance [rad] (``inf`` without a line).
    """
    return nearest_point(lines, a, b, mode)[0]


def nearest_segment(
    lines: list[Line], a: float, b: float, mode: int | None = None
) -> tuple[float, int, int, float]:
    """(distance, line index, segment k, t in [0, 1]) of the nearest polyline point on the torus.

    The point is ``P[k] + t (P[k+1] - P[k])`` of line ``lines[index]``;
    ``(inf, -1, -1, nan)`` if no line (of ``mode``) is given.

    Parameters
    ----------
    lines : list of Line
        The traced lines.
    a, b : float
        The plane's two angles of the point [rad].
    mode : int, optional
        Only the lines of this mode (default: all).

    Returns
    -------
    tuple of (float, int, int, float)
        The distance [rad], the line's index, the segment ``k`` and ``t`` in [0, 1].
    """
    best = (math.inf, -1, -1, math.nan)
    for i, ln in enumerate(lines):
        if mode is not None and ln.mode != mode:
            continue
        da = np.asarray(wrap(ln.a - a))
        db = np.asarray(wrap(ln.b - b))
        sa, sb, L2 = ln.segments
        a0, b0 = da[:-1], db[:-1]
        t = np.clip(-(a0 * sa + b0 * sb) / L2, 0, 1)
        d = np.hypot(a0 + t * sa, b0 + t * sb)
        k = int(np.argmin(d))
        if d[k] < best[0]:
            best = (float(d[k]), i, k, float(t[k]))
    return best


def nearest_point(
    lines: list[Line], a: float, b: float, mode: int | None = None
) -> tuple[float, float, float, int]:
    """(distance, a*, b*, mode) of the nearest point of the polylines on the torus [rad].

    Parameters
    ----------
    lines : list of Line
        The traced lines.
    a, b : float
        The plane's two angles of the point [rad].
    mode : int, optional
        Only the lines of this mode (default: all).

    Returns
    -------
    tuple of (float, float, float, int)
        The distance [rad], the nearest point's two angles [rad] and its line's mode.
    """
    d, i, k, t = nearest_segment(lines, a, b, mode)
    if i < 0:
        return (math.inf, math.nan, math.nan, 0)
    ln = lines[i]
    pa = float(wrap(ln.a[k] + t * (ln.a[k + 1] - ln.a[k])))
    pb = float(wrap(ln.b[k] + t * (ln.b[k + 1] - ln.b[k])))
    return (d, pa, pb, ln.mode)


def foot_point(
    sys_: CurveSystem, ln: Line, k: int, t: float, c: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The exact foot point on the curve of ``c`` near point ``t`` of segment ``k`` of ``ln``.

    ``sys_``: the curve system ``ln`` was traced on (``ln.unknowns`` its
    rows), ``c``: the plane's two angles [rad], ``p``: the parameter vector.
    The polyline point is projected onto the curve and moved along it by
    secant steps until the curve's tangent is orthogonal to ``x - c`` (to
    1e-12 rad).  Returns the curve's unknowns ``x`` there and the image of
    ``c`` on the torus nearest to it (``|x[:2] - c|`` is the distance).

    Parameters
    ----------
    sys_ : CurveSystem
        The curve system ``ln`` was traced on.
    ln : Line
        The line.
    k : int
        The segment of the polyline.
    t : float
        The position in the segment, in [0, 1].
    c : ndarray
        The point: the plane's two angles [rad].
    p : ndarray
        The parameter vector (SI units).

    Returns
    -------
    x : ndarray
        The curve's unknowns at the foot point (its first two: the angles [rad]).
    c : ndarray
        The image of ``c`` on the torus nearest to it [rad].

    Raises
    ------
    NumericalError
        If the projection or the secant iteration fails.
    """
    U = ln.unknowns
    if U is None:
        raise ValueError("the line carries no unknowns: trace it with singular_lines")
    x0 = U[k] + t * (U[k + 1] - U[k])
    c = x0[:2] - np.asarray(wrap(x0[:2] - c))  # the image of c nearest the foot
    seg = U[k + 1, :2] - U[k, :2]
    X, ok = project(sys_, x0[None], (seg / np.linalg.norm(seg))[None], p)
    if not ok[0]:
        raise NumericalError("could not project the nearest polyline point onto the line")
    x = X[0]
    T = curve_tangent(np.array(sys_.J(x, p)))
    t0 = T[:2] / np.linalg.norm(T[:2])

    def at(s: float) -> tuple[np.ndarray, float]:
        Y, ok = project(sys_, (x + s * T)[None], t0[None], p)
        if not ok[0]:
            raise NumericalError("the foot-point iteration left the line")
        y = Y[0]
        ty = curve_tangent(np.array(sys_.J(y, p)), T)
        return y, float(np.dot(ty[:2], y[:2] - c) / np.linalg.norm(ty[:2]))

    s0, (y0, g0) = 0.0, (x, float(np.dot(t0, x[:2] - c)))
    if abs(g0) <= 1e-12:
        return y0, c
    s1 = -g0
    y1, g1 = at(s1)
    for _ in range(30):
        if abs(g1) <= 1e-12:
            return y1, c
        if g1 == g0:
            break
        s0, s1, g0 = s1, s1 - g1 * (s1 - s0) / (g1 - g0), g1
        y1, g1 = at(s1)
    raise NumericalError("the foot point on the line did not converge")


def exact_nearest(
    sys_: CurveSystem, lines: list[Line], a: float, b: float, p: np.ndarray, mode: int | None = None
) -> tuple[float, int, np.ndarray]:
    """(distance [rad], line index, unknowns at the foot) of the nearest point on the curves.

    The nearest polyline point (:func:`nearest_segment`) refined to the
    exact foot point on the curve (:func:`foot_point`): free of the
    polyline's chord error.  ``(inf, -1, empty)`` if no line (of ``mode``).

    Parameters
    ----------
    sys_ : CurveSystem
        The curve system the lines were traced on.
    lines : list of Line
        The traced lines.
    a, b : float
        The plane's two angles of the point [rad].
    p : ndarray
        The parameter vector (SI units).
    mode : int, optional
        Only the lines of this mode (default: all).

    Returns
    -------
    tuple of (float, int, ndarray)
        The distance [rad], the line's index and the unknowns at the foot point.

    Raises
    ------
    NumericalError
        If the foot point cannot be found (as :func:`foot_point`).
    """
    _, i, k, t = nearest_segment(lines, a, b, mode)
    if i < 0:
        return math.inf, -1, np.empty(0)
    x, c = foot_point(sys_, lines[i], k, t, np.array([a, b]), p)
    return float(np.hypot(*(x[:2] - c))), i, x


def lines_json(lines: list[Line]) -> list[dict[str, object]]:
    """Polylines for JSON: one entry per seam-split piece, angles in degrees.

    Keys ``mode`` and ``<angle>_deg`` for the plane's two angles.

    Parameters
    ----------
    lines : list of Line
        The traced lines.

    Returns
    -------
    list of dict
        One per seam-split piece: ``mode`` and the two angles' lists in degrees.
    """
    out: list[dict[str, object]] = []
    for ln in lines:
        ka, kb = (f"{n}_deg" for n in ln.names)
        for a, b in ln.pieces():
            out.append({"mode": ln.mode, ka: np.degrees(a), kb: np.degrees(b)})
    return out
