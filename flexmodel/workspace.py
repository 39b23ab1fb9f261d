"""Singular lines in the workspace and controllable subspaces (Section 4.5).

The tip position in the vertical plane set by ``theta1`` (``x`` radial,
``y`` up; the paper's ``(x*, y*)``)::

    x = l2 sin th2 + l3 sin(th2 + th3),   y = l2 cos th2 + l3 cos(th2 + th3)

For one elbow branch (``theta3`` in (-pi, 0) or in (0, pi)) and full rotation
of ``theta2`` the map is a diffeomorphism of the branch strip onto the open
annulus ``|l2 - l3| < r < l2 + l3``; so the controllable subspaces -- the
connected regions of the workspace that the singular lines separate -- are
found in joint space.

* :func:`crossings` finds every crossing of a straight joint-space segment
  with a singular line: a scan of the signed modal reaction ``M12 phi_i``
  along the segment (eigenvector sign carried continuously), refined by
  ``casadi.rootfinder`` on the labelled system with the segment parameter as
  unknown.
* :class:`SubspaceMap` labels the regions of a branch: a grid of the branch
  strip whose neighbouring nodes are joined unless :func:`crossings` finds a
  line between them, connected components by union-find (periodic in
  ``theta2``).  A query point is joined to a grid node by a crossing-free
  segment.  Region IDs are 1, 2, ... in the order of the first node met
  scanning ``theta2`` from -pi (at the middle row of the strip), so they are
  stable for a given parameter set.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from .errors import ConfigurationError
from .model import check_angle, subsystem
from .params import PARAM_NAMES, Flebot2Params
from .singular import (
    BACKWARD_TOL,
    NEWTON_TOL,
    Line,
    _batch,
    _clamped_batch,
    backward_error,
    carry_sign,
    singular_lines,
    wrap,
)
from .util import cache_dir

__all__ = [
    "tip_position",
    "inverse_kinematics",
    "cartesian_lines",
    "Crossing",
    "crossings",
    "path_crossings",
    "SubspaceMap",
    "subspace_map",
    "BRANCHES",
]

BRANCHES = ("theta3_negative", "theta3_positive")


def tip_position(theta2, theta3, params: Flebot2Params | None = None):
    """Tip (x, y) in the vertical plane [m] (arrays broadcast)."""
    par = Flebot2Params() if params is None else params
    t2, t3 = np.asarray(theta2, float), np.asarray(theta3, float)
    x = par.l2 * np.sin(t2) + par.l3 * np.sin(t2 + t3)
    y = par.l2 * np.cos(t2) + par.l3 * np.cos(t2 + t3)
    return x, y


def inverse_kinematics(
    x: float, y: float, branch: str, params: Flebot2Params | None = None
) -> tuple[float, float]:
    """(theta2, theta3) [rad] of the tip at (x, y) [m] on an elbow branch.

    Raises
    ------
    ConfigurationError
        If (x, y) is outside the open workspace annulus or ``branch`` unknown.
    """
    par = Flebot2Params() if params is None else params
    if branch not in BRANCHES:
        raise ConfigurationError(f"branch must be one of {', '.join(BRANCHES)}, got {branch!r}")
    x, y = check_angle("x", x, "m"), check_angle("y", y, "m")
    r2 = x * x + y * y
    c3 = (r2 - par.l2**2 - par.l3**2) / (2 * par.l2 * par.l3)
    if not -1 < c3 < 1:
        lo, hi = abs(par.l2 - par.l3), par.l2 + par.l3
        raise ConfigurationError(
            f"(x, y) = ({x}, {y}) m is outside the workspace {lo:g} m < r < {hi:g} m"
        )
    t3 = math.acos(c3) * (-1 if branch == "theta3_negative" else 1)
    t2 = math.atan2(x, y) - math.atan2(par.l3 * math.sin(t3), par.l2 + par.l3 * math.cos(t3))
    return float(wrap(t2)), t3


def cartesian_lines(
    lines: list[Line], params: Flebot2Params | None = None, branch: str | None = None
) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Singular lines mapped to the tip plane: (mode, x, y) pieces [m].

    With ``branch``, only the parts with theta3 in that branch are kept.
    """
    out = []
    for ln in lines:
        for a, b in ln.pieces():
            if branch is None:
                segs = [(a, b)]
            else:
                keep = b < 0 if branch == "theta3_negative" else b > 0
                segs = []
                idx = np.flatnonzero(keep)
                if len(idx):
                    splits = np.flatnonzero(np.diff(idx) > 1) + 1
                    for part in np.split(idx, splits):
                        if len(part) > 1:
                            segs.append((a[part], b[part]))
            for sa, sb in segs:
                x, y = tip_position(sa, sb, params)
                out.append((ln.mode, x, y))
    return out


# ---------------------------------------------------------------------------
# Crossings of a joint-space segment
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Crossing:
    """A crossing of a segment with a line of mode ``mode`` at ``s`` in [0, 1]."""

    s: float
    theta2: float
    theta3: float
    mode: int


@cache
def _segment_solver(name: str) -> ca.Function:
    """Newton on (s, lambda, phi) with theta = a + s (b - a); returns (y, F(y), dF/dy)."""
    sub = subsystem(name)
    m, nj = sub.n_elastic, sub.n_joints
    s, lam = ca.SX.sym("s"), ca.SX.sym("lam")
    phi = ca.SX.sym("phi", m)
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    p = ca.SX.sym("p", len(PARAM_NAMES))
    ang = a + s * (b - a)
    theta = ca.vertcat(0, ang)
    M, K = sub.M(theta, p), sub.K(theta, p)
    M12, M22, K22 = M[:nj, nj:], M[nj:, nj:], K[nj:, nj:]
    F = ca.vertcat((K22 - lam * M22) @ phi, M12 @ phi, ca.dot(phi, M22 @ phi) - 1)
    y, par = ca.vertcat(s, lam, phi), ca.vertcat(a, b, p)
    G = ca.Function("G", [y, par], [F])
    opts = {"abstol": NEWTON_TOL, "max_iter": 30, "error_on_fail": False}
    solver = ca.rootfinder(f"segment_{name}", "newton", G, opts)
    # the solution with its residual and Jacobian, for the backward-error check
    ym, pm = ca.MX.sym("y", y.shape[0]), ca.MX.sym("par", par.shape[0])
    sol = solver(ym, pm)
    FJ = ca.Function("FJ", [y, par], [F, ca.jacobian(F, y)])
    Fs, Js = FJ(sol, pm)
    return ca.Function(f"segment_step_{name}", [ym, pm], [sol, Fs, Js])


def crossings(
    start: tuple[float, float],
    end: tuple[float, float],
    params: Flebot2Params | None = None,
    name: str = "horizontal",
    step: float = math.radians(0.05),
) -> list[Crossing]:
    """Every crossing of the straight joint-space segment start -> end [rad].

    Linear interpolation of the given angle values (no wrap-around), results
    in order along the segment.  Each crossing is refined by Newton to about
    1e-13 rad; where the whole arm lies on the vertical axis both modes are
    reported at the same point.  The vertical subsystem has none.
    """
    a = np.array([check_angle("theta2", start[0]), check_angle("theta3", start[1])])
    b = np.array([check_angle("theta2", end[0]), check_angle("theta3", end[1])])
    sub = subsystem(name)
    if sub.n_joints != 1:
        return []
    par = Flebot2Params() if params is None else params
    p = par.vector()
    length = float(np.hypot(*(b - a)))
    if length == 0:
        return []
    n = max(8, int(math.ceil(length / step)) + 1)
    s = np.linspace(0.0, 1.0, n)
    pts = a[None, :] + s[:, None] * (b - a)[None, :]
    M, K = _batch(sub, pts[:, 0], pts[:, 1], p)
    nj = sub.n_joints
    M12, M22, K22 = M[:, :nj, nj:], M[:, nj:, nj:], K[:, nj:, nj:]
    lam, phi = _clamped_batch(M22, K22)
    phi = carry_sign(phi, M22)
    f = np.einsum("ja,jai->ij", M12[:, 0, :], phi)
    solver = _segment_solver(name)
    par_vec = np.concatenate([a, b, p])
    found: list[Crossing] = []
    h = s[1] - s[0]
    for i in range(sub.n_elastic):
        fi = f[i]
        scale = np.abs(fi).max()
        cand = []
        for j in range(n - 1):
            u, v = fi[j], fi[j + 1]
            if u == 0 or u * v < 0:
                cand.append(s[j] + (0.0 if u == 0 else u / (u - v)) * h)
            elif 0 < j and abs(u) <= abs(fi[j - 1]) and abs(u) <= abs(v) and abs(u) < 1e-3 * scale:
                cand += [s[j] - h / 2, s[j], s[j] + h / 2]
        if fi[-1] == 0:
            cand.append(1.0)
        for c in cand:
            j = min(int(round(c / h)), n - 1)
            y0 = np.concatenate([[c, lam[j, i]], phi[j, :, i]])
            sol, Fy, Jy = solver(y0, par_vec)
            y = np.array(sol).ravel()
            if not np.all(np.isfinite(y)) or abs(y[0] - c) > 2 * h:
                continue
            if backward_error(np.array(Fy).ravel(), np.array(Jy), y) > BACKWARD_TOL:
                continue
            if not -1e-12 <= y[0] <= 1 + 1e-12:
                continue
            ang = a + y[0] * (b - a)
            Mb, Kb = _batch(sub, ang[:1], ang[1:], p)
            lc, _ = _clamped_batch(Mb[:, nj:, nj:], Kb[:, nj:, nj:])
            if abs(lc[0, i] - y[1]) > 1e-9 * abs(y[1]):
                continue
            si = float(min(max(y[0], 0.0), 1.0))
            if any(cr.mode == i + 1 and abs(cr.s - si) * length < 1e-9 for cr in found):
                continue
            found.append(Crossing(si, float(ang[0]), float(ang[1]), i + 1))
    found.sort(key=lambda c: (c.s, c.mode))
    return found


def path_crossings(
    path,  # type: ignore[no-untyped-def]
    params: Flebot2Params | None = None,
    space: str = "joint",
    branch: str = "theta3_negative",
    max_step: float = 0.002,
) -> list[Crossing]:
    """Every singular-line crossing of a polyline, in order along it.

    ``path``: (N, 2) vertices, joint angles [rad] (``space="joint"``, straight
    segments in joint space) or tip positions [m] (``space="cartesian"``,
    straight segments in the plane, mapped to joint space on ``branch`` after
    densifying to at most ``max_step`` metres).  ``Crossing.s`` is the
    fraction of the path's vertex sequence (segment index + position in it).
    """
    pts = np.asarray(path, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ConfigurationError("path must be an (N, 2) array with N >= 2")
    if space == "cartesian":
        dense = [pts[0]]
        for a, b in zip(pts[:-1], pts[1:]):
            k = max(1, int(math.ceil(np.hypot(*(b - a)) / max_step)))
            dense += [a + (b - a) * (i / k) for i in range(1, k + 1)]
        joint = np.array([inverse_kinematics(x, y, branch, params) for x, y in dense])
        # keep theta2 continuous along the path
        joint[:, 0] = joint[0, 0] + np.concatenate([[0], np.cumsum(wrap(np.diff(joint[:, 0])))])
    elif space == "joint":
        joint = pts
    else:
        raise ConfigurationError(f"space must be 'joint' or 'cartesian', got {space!r}")
    out = []
    nseg = len(joint) - 1
    for k in range(nseg):
        for c in crossings(tuple(joint[k]), tuple(joint[k + 1]), params):
            if k > 0 and c.s == 0.0:
                continue  # reported as the end of the previous segment
            out.append(Crossing((k + c.s) / nseg, c.theta2, c.theta3, c.mode))
    return out


# ---------------------------------------------------------------------------
# Controllable subspaces
# ---------------------------------------------------------------------------


class SubspaceMap:
    """Connected regions of one elbow branch separated by the singular lines.

    Parameters
    ----------
    params : Flebot2Params, optional
    branch : {"theta3_negative", "theta3_positive"}
    n2, n3 : int
        Grid nodes in theta2 (periodic) and across the branch strip.
    margin : float
        Distance [rad] of the first and last grid rows from the branch
        edges theta3 = 0 and +-pi (where lines of both modes meet).
    """

    def __init__(
        self,
        params: Flebot2Params | None = None,
        branch: str = "theta3_negative",
        n2: int = 120,
        n3: int = 40,
        margin: float = math.radians(1.0),
    ) -> None:
        if branch not in BRANCHES:
            raise ConfigurationError(f"branch must be one of {', '.join(BRANCHES)}, got {branch!r}")
        self.params = Flebot2Params() if params is None else params
        self.branch = branch
        sign = -1.0 if branch == "theta3_negative" else 1.0
        self.theta2 = -math.pi + 2 * math.pi * np.arange(n2) / n2
        self.theta3 = sign * np.linspace(margin, math.pi - margin, n3)
        key = _cache_key(self.params, branch, n2, n3, margin)
        if not self._load(key):
            self._build(n2, n3)
            self._save(key)

    def _build(self, n2: int, n3: int) -> None:
        self.lines = singular_lines("horizontal", self.params)
        parent = list(range(n2 * n3))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        def node(i: int, j: int) -> int:
            return (i % n2) * n3 + j

        self._walls: list[tuple[tuple[float, float], tuple[float, float], list[Crossing]]] = []
        # one crossing search per grid line (a row along theta2, periodic, or a
        # column across the strip); the edges between consecutive nodes that a
        # crossing falls on are walls, the others join their nodes
        for j in range(n3):
            t3 = float(self.theta3[j])
            pts = [(float(t), t3) for t in self.theta2] + [
                (float(self.theta2[0]) + 2 * math.pi, t3)
            ]
            self._join_along(find, parent, pts, [node(i, j) for i in range(n2)] + [node(0, j)])
        for i in range(n2):
            t2 = float(self.theta2[i])
            pts = [(t2, float(t)) for t in self.theta3]
            self._join_along(find, parent, pts, [node(i, j) for j in range(n3)])
        # stable IDs: order of first appearance along the middle row, then the rest
        roots: dict[int, int] = {}
        mid = n3 // 2
        order = [node(i, mid) for i in range(n2)] + list(range(n2 * n3))
        for k in order:
            r = find(k)
            if r not in roots:
                roots[r] = len(roots) + 1
        self._label = np.array([roots[find(k)] for k in range(n2 * n3)]).reshape(n2, n3)
        self.count = len(roots)
        bounds: set[tuple[int, int, int]] = set()
        for pa, pb, crs in self._walls:
            for region in {self._node_label(pa), self._node_label(pb)}:
                for c in crs:
                    bounds.add((region, c.mode, self._line_index(c)))
        self._bounds = np.array(sorted(bounds), dtype=int).reshape(-1, 3)

    def _save(self, key: str) -> None:
        path = cache_dir() / f"subspaces-{key}.npz"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
            np.savez(tmp, label=self._label, bounds=self._bounds)
            os.replace(tmp, path)
        except OSError:
            pass  # a cache only

    def _load(self, key: str) -> bool:
        path = cache_dir() / f"subspaces-{key}.npz"
        try:
            with np.load(path) as data:
                label, bounds = data["label"], data["bounds"]
        except (OSError, KeyError, ValueError):
            return False
        if label.shape != (len(self.theta2), len(self.theta3)):
            return False
        self._label, self._bounds = label, bounds
        self.count = int(label.max())
        return True

    def _join_along(self, find, parent, pts, nodes) -> None:  # type: ignore[no-untyped-def]
        """Join consecutive nodes of a straight grid line unless a line separates them."""
        cr = crossings(pts[0], pts[-1], self.params, step=math.radians(0.25))
        nseg = len(pts) - 1
        cut: dict[int, list[Crossing]] = {}
        for c in cr:
            k = min(int(c.s * nseg), nseg - 1)
            cut.setdefault(k, []).append(c)
        for k in range(nseg):
            if k in cut:
                self._walls.append((pts[k], pts[k + 1], cut[k]))
                continue
            ra, rb = find(nodes[k]), find(nodes[k + 1])
            if ra != rb:
                parent[ra] = rb

    def _in_branch(self, theta3: float) -> bool:
        t3 = float(wrap(theta3))
        return t3 < 0 if self.branch == "theta3_negative" else t3 > 0

    def subspace_of_joint(self, theta2: float, theta3: float) -> int | None:
        """Region ID of a configuration on this branch; None on a singular line.

        Raises
        ------
        ConfigurationError
            If theta3 is not on this branch.
        """
        t2 = float(wrap(check_angle("theta2", theta2)))
        t3 = float(wrap(check_angle("theta3", theta3)))
        if not self._in_branch(t3) or t3 in (0.0, math.pi):
            raise ConfigurationError(f"theta3 = {t3} rad is not on the branch {self.branch}")
        if any(
            abs(float(wrap(c.theta3 - t3))) < 1e-12
            for c in crossings((t2 - 1e-9, t3), (t2 + 1e-9, t3), self.params)
        ):
            return None
        # nearest grid nodes first; accept the first reachable without crossing a line
        d2 = np.abs(wrap(self.theta2 - t2))
        i_near = np.argsort(d2)[:4]
        j_near = np.argsort(np.abs(self.theta3 - t3))[:4]
        cands = sorted(
            (d2[i] ** 2 + (self.theta3[j] - t3) ** 2, i, j) for i in i_near for j in j_near
        )
        for _, i, j in cands:
            target = (t2 + float(wrap(self.theta2[i] - t2)), float(self.theta3[j]))
            if not crossings((t2, t3), target, self.params):
                return int(self._label[i, j])
        # near a branch edge: walk along theta3 towards the middle of the strip
        mid = float(self.theta3[len(self.theta3) // 2])
        cr = crossings((t2, t3), (t2, mid), self.params)
        i = int(np.argmin(d2))
        if not cr:
            return int(self._label[i, len(self.theta3) // 2])
        raise ConfigurationError(
            f"cannot locate (theta2, theta3) = ({t2}, {t3}) rad: closer to a branch edge "
            "than the grid resolves; use a finer SubspaceMap"
        )

    def representative(self, region: int) -> tuple[float, float]:
        """A grid configuration (theta2, theta3) [rad] inside ``region`` (its median node)."""
        ii, jj = np.nonzero(self._label == region)
        k = len(ii) // 2
        order = np.lexsort((jj, ii))
        return float(self.theta2[ii[order[k]]]), float(self.theta3[jj[order[k]]])

    def subspace_of(self, x: float, y: float) -> int | None:
        """Region ID of the tip position (x, y) [m] on this branch."""
        t2, t3 = inverse_kinematics(x, y, self.branch, self.params)
        return self.subspace_of_joint(t2, t3)

    def bounded_by(self, region: int) -> list[dict[str, int]]:
        """The lines that bound a region: mode and index in ``singular_lines(...)``."""
        rows = self._bounds[self._bounds[:, 0] == region]
        return [{"mode": int(m), "line": int(k)} for _, m, k in rows]

    def _node_label(self, pt: tuple[float, float]) -> int:
        i = int(np.argmin(np.abs(wrap(self.theta2 - pt[0]))))
        j = int(np.argmin(np.abs(self.theta3 - pt[1])))
        return int(self._label[i, j])

    def _line_index(self, c: Crossing) -> int:
        best, arg = math.inf, -1
        for k, ln in enumerate(self.lines):
            if ln.mode != c.mode:
                continue
            d = np.min(np.hypot(wrap(ln.theta2 - c.theta2), wrap(ln.theta3 - c.theta3)))
            if d < best:
                best, arg = d, k
        return arg


def _cache_key(params: Flebot2Params, branch: str, n2: int, n3: int, margin: float) -> str:
    from . import __version__

    text = repr((__version__, _CACHE_FORMAT, branch, n2, n3, margin, params.vector().tolist()))
    return hashlib.sha256(text.encode()).hexdigest()[:20]


#: Bump when the labelling changes, so that old cache files are not used.
_CACHE_FORMAT = 1


@cache
def _cached_map(params: Flebot2Params, branch: str) -> SubspaceMap:
    return SubspaceMap(params, branch)


def subspace_map(
    params: Flebot2Params | None = None, branch: str = "theta3_negative"
) -> SubspaceMap:
    """The (cached) :class:`SubspaceMap` of a parameter set and branch."""
    return _cached_map(Flebot2Params() if params is None else params, branch)
