"""Singular lines: configurations where a vibration mode is uncontrollable.

Mode ``i`` (the ``i``-th clamped mode ``phi_i``, ascending) is lost exactly
when it produces no reaction on the actuated joints, ``M12(theta) phi_i = 0``
(DESIGN.md).  For a single-input subsystem this is one equation in the two
angles, so the singular set of each mode is a union of curves on the torus.

Root-finding uses the square Newton system that labels the mode
(``casadi.rootfinder``)::

    unknowns  (theta_free, lambda, phi)
    equations (K22 - lambda M22) phi = 0,  M12 phi = 0,  phi^T M22 phi = 1

with the other angle as a parameter.  Seeds come from a scan of the signed
reaction ``M12 phi_i`` along the cut, with the eigenvector sign carried
continuously from point to point (no global sign convention is needed, and
none that is continuous need exist on the torus).  Lines are traced by
pseudo-arclength continuation of the same system with both angles unknown,
on the torus with wrap-around, so turning points in either angle and closed
curves are followed.

Every reported point is verified independently of the Newton system:
``sigma_min/sigma_max`` of Gc below :data:`RATIO_TOL` (or, where the whole
arm lies on the vertical axis, ``B = 0``: every mode is lost), and its
clamped frequency equal to one of the free frequencies within
:data:`FREQ_TOL`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, cached_property

import casadi as ca
import numpy as np

from .compiled import BatchedFunction, batched
from .controllability import sigma_function
from .errors import ConfigurationError, FlexmodelError
from .model import Subsystem, check_angle, subsystem
from .params import PARAM_NAMES, Flebot2Params

__all__ = [
    "RATIO_TOL",
    "VerificationError",
    "FREQ_TOL",
    "SingularPoint",
    "Line",
    "singular_points",
    "singular_lines",
    "verify_point",
    "wrap",
    "CurveSystem",
    "trace_curve",
    "vertical_min_ratio",
    "distance_to_lines",
    "lines_json",
    "root_sensitivity",
]

#: A verified singular point has sigma_min/sigma_max of Gc below this.
RATIO_TOL = 1e-8
#: ... and a free frequency within this relative distance of its clamped one.
FREQ_TOL = 1e-8
#: Newton tolerance on the residual of the labelled system.
NEWTON_TOL = 1e-13
#: Accept a Newton solution when every equation's backward error
#: |F_i| / sum_j |dF_i/dx_j| max(|x_j|, 1) is below this (scale-free: the
#: eigenvalue may be 1e6 while the modal reaction is 1e-2).
BACKWARD_TOL = 1e-10
#: A configuration with ||M12|| below this times sqrt(|M11| |M22|) counts as
#: the arm on the vertical axis (B = 0 to rounding): every mode is lost there
#: and sigma_min/sigma_max of Gc, a ratio of vanishing numbers, is not tested.
AXIS_REL_TOL = 1e-6
#: Roots closer than this [rad] are the same root.
MERGE_TOL = 1e-9

TWO_PI = 2 * math.pi


def backward_error(F: np.ndarray, J: np.ndarray, x: np.ndarray) -> float:
    """max_i |F_i| / sum_j |J_ij| max(|x_j|, 1): the scale-free size of a residual.

    (The floor 1 keeps the measure meaningful for unknowns near zero, such as
    an angle at 0 rad.)
    """
    scale = np.abs(J) @ np.maximum(np.abs(x), 1.0) + 1e-300
    return float(np.max(np.abs(F) / scale))


class VerificationError(FlexmodelError):
    """A root found by Newton failed the independent check of a singular point."""


def wrap(x: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to (-pi, pi]."""
    y = np.mod(np.asarray(x, float) + math.pi, TWO_PI) - math.pi
    y = np.where(y <= -math.pi, y + TWO_PI, y) + 0.0  # no -0.0
    return float(y) if np.ndim(y) == 0 else y


@dataclass(frozen=True)
class SingularPoint:
    """A configuration where mode ``mode`` is uncontrollable (angles in rad)."""

    mode: int
    theta2: float
    theta3: float
    omega: float  # clamped (= a free) frequency of the lost mode [rad/s]
    ratio: float  # sigma_min / sigma_max of Gc there (NaN where B = 0)
    on_vertical_axis: bool  # B = 0: the whole arm on the vertical axis


@dataclass
class Line:
    """A traced singular line of one mode, as an unwrapped polyline [rad].

    ``theta2``, ``theta3`` are continuous (not wrapped); ``closed`` says the
    curve returned to its start on the torus.  :meth:`pieces` splits it at
    the +-pi seams for display.
    """

    mode: int
    theta2: np.ndarray
    theta3: np.ndarray
    closed: bool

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


# ---------------------------------------------------------------------------
# The labelled Newton system
# ---------------------------------------------------------------------------


class CurveSystem:
    """Solvers for a curve ``F(x; p) = 0`` on the torus, ``x = (theta2, theta3, y...)``.

    ``F`` has one equation fewer than ``x`` has unknowns, so its regular
    solution set is a curve.  Provides Newton on the cuts of constant
    ``theta2`` or ``theta3`` and the pseudo-arclength corrector.  Generic: the
    labelled singular-line system is one instance, a synthetic curve another.
    """

    def __init__(self, x: ca.SX, p: ca.SX, F: ca.SX) -> None:
        n = x.shape[0]
        if F.shape[0] != n - 1:
            raise ValueError(f"F must have {n - 1} equations for {n} unknowns, got {F.shape[0]}")
        self.n = n
        self.F = ca.Function("F", [x, p], [F])
        self.J = ca.Function("J", [x, p], [ca.jacobian(F, x)])
        opts = {"abstol": NEWTON_TOL, "max_iter": 30, "error_on_fail": False}
        self.solvers = {}
        rest = x[2:]
        for free, fixed in ((1, 0), (0, 1)):
            G = ca.Function("G", [ca.vertcat(x[free], rest), ca.vertcat(x[fixed], p)], [F])
            self.solvers[free] = ca.rootfinder(f"cut{free}", "newton", G, opts)
        # the arclength hyperplane is taken in the angle plane only: the other
        # unknowns (e.g. an eigenvalue ~1e3) would otherwise dominate it
        xp, t = ca.SX.sym("xp", n), ca.SX.sym("t", n)
        H = ca.Function(
            "H", [x, ca.vertcat(xp, t, p)], [ca.vertcat(F, ca.dot(t[:2], x[:2] - xp[:2]))]
        )
        self.corrector = ca.rootfinder("arclength", "newton", H, opts)
        # one call per continuation step: the corrected point, its residual
        # and the Jacobian there (for the next tangent)
        xpm, tm, pm = ca.MX.sym("xp", n), ca.MX.sym("t", n), ca.MX.sym("p", p.shape[0])
        sol = self.corrector(xpm, ca.vertcat(xpm, tm, pm))
        self.step = ca.Function("step", [xpm, tm, pm], [sol, self.F(sol, pm), self.J(sol, pm)])
        self._F_expr, self._x, self._p = F, x, p

    @cached_property
    def residual_rows(self) -> BatchedFunction:
        """Compiled batch evaluator x (rows) -> [F(x); vec(dF/dx)] (for densification)."""
        J = ca.jacobian(self._F_expr, self._x)
        out = ca.densify(ca.vertcat(self._F_expr, ca.vec(J)))
        return batched(ca.Function("curve_FJ", [self._x, self._p], [out]))

    def converged(self, x: np.ndarray, p: np.ndarray) -> bool:
        """Backward error of every equation below :data:`BACKWARD_TOL`."""
        if not np.all(np.isfinite(x)):
            return False
        return (
            backward_error(np.array(self.F(x, p)).ravel(), np.array(self.J(x, p)), x)
            <= BACKWARD_TOL
        )

    def solve_cut(self, free: int, fixed_value: float, guess: np.ndarray, p: np.ndarray):
        """Newton on a cut; returns (y, ok) with y = (angle, rest...)."""
        sol = self.solvers[free](guess, np.concatenate([[fixed_value], p]))
        y = np.array(sol).ravel()
        return y, self.converged(self.full(free, fixed_value, y), p)

    @staticmethod
    def full(free: int, fixed_value: float, y: np.ndarray) -> np.ndarray:
        ang = [0.0, 0.0]
        ang[free] = y[0]
        ang[1 - free] = fixed_value
        return np.concatenate([ang, y[1:]])


class _System(CurveSystem):
    """The labelled system ``(K22 - lam M22) phi = 0, M12 phi = 0, phi^T M22 phi = 1``."""

    def __init__(self, sub: Subsystem) -> None:
        if sub.n_joints != 1:
            raise ConfigurationError(
                f"singular lines are curves only for single-input subsystems; "
                f"the {sub.name} subsystem has {sub.n_joints} inputs"
            )
        self.sub = sub
        m = sub.n_elastic
        self.m = m
        th2, th3, lam = ca.SX.sym("th2"), ca.SX.sym("th3"), ca.SX.sym("lam")
        phi = ca.SX.sym("phi", m)
        p = ca.SX.sym("p", len(PARAM_NAMES))
        theta = ca.vertcat(0, th2, th3)
        M = sub.M(theta, p)
        K = sub.K(theta, p)
        nj = sub.n_joints
        M12, M22, K22 = M[:nj, nj:], M[nj:, nj:], K[nj:, nj:]
        F = ca.vertcat((K22 - lam * M22) @ phi, M12 @ phi, ca.dot(phi, M22 @ phi) - 1)
        super().__init__(ca.vertcat(th2, th3, lam, phi), p, F)


@cache
def _system(name: str) -> _System:
    return _System(subsystem(name))


# ---------------------------------------------------------------------------
# Scans: clamped modes and the signed reaction along a cut
# ---------------------------------------------------------------------------


@cache
def _mk_batch(name: str) -> BatchedFunction:
    """Compiled batch evaluator theta -> [vec(M); vec(K)] of a subsystem."""
    sub = subsystem(name)
    theta, p = ca.SX.sym("theta", 3), ca.SX.sym("p", len(PARAM_NAMES))
    out = ca.densify(ca.vertcat(ca.vec(sub.M(theta, p)), ca.vec(sub.K(theta, p))))
    return batched(ca.Function(f"MK_{name}", [theta, p], [out]))


def _batch(sub: Subsystem, theta2: np.ndarray, theta3: np.ndarray, p: np.ndarray):
    """M and K over a batch of configurations, arrays (N, n, n) (compiled)."""
    nq = len(sub.coordinates)
    out = _mk_batch(sub.name)(np.ravel(theta2), np.ravel(theta3), p)
    N = out.shape[0]
    M = out[:, : nq * nq].reshape(N, nq, nq).transpose(0, 2, 1)
    K = out[:, nq * nq :].reshape(N, nq, nq).transpose(0, 2, 1)
    return M, K


def carry_sign(phi: np.ndarray, M22: np.ndarray) -> np.ndarray:
    """Flip eigenvectors along a path so that consecutive ones have M22-dot > 0.

    ``phi`` (N, m, m), columns = modes; vectorised: the sign of point j is the
    product of the signs of the consecutive dots up to j.
    """
    dots = np.einsum("jai,jab,jbi->ji", phi[1:], M22[1:], phi[:-1])
    sign = np.concatenate(
        [np.ones((1, phi.shape[2])), np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)]
    )
    return phi * sign[:, None, :]


def _clamped_batch(M22: np.ndarray, K22: np.ndarray):
    """Batched generalised eigenproblem (K22, M22): (lam (N, m), phi (N, m, m))."""
    L = np.linalg.cholesky(M22)
    Linv = np.linalg.inv(L)
    Kt = Linv @ K22 @ np.swapaxes(Linv, 1, 2)
    lam, V = np.linalg.eigh((Kt + np.swapaxes(Kt, 1, 2)) / 2)
    phi = np.swapaxes(Linv, 1, 2) @ V
    return lam, phi


def _scan(sub: Subsystem, free: int, fixed_value: float, grid: np.ndarray, p: np.ndarray):
    """Signed reaction f[i, j] = M12 phi_i at grid[j], sign carried continuously."""
    other = np.full_like(grid, fixed_value)
    t2, t3 = (other, grid) if free == 1 else (grid, other)
    M, K = _batch(sub, t2, t3, p)
    nj = sub.n_joints
    M12, M22, K22 = M[:, :nj, nj:], M[:, nj:, nj:], K[:, nj:, nj:]
    lam, phi = _clamped_batch(M22, K22)
    # carry the eigenvector sign continuously along the scan (M22-inner product)
    phi = carry_sign(phi, M22)
    f = np.einsum("ja,jai->ij", M12[:, 0, :], phi)
    return f, lam, phi


# ---------------------------------------------------------------------------
# Verification
# ---------------------------------------------------------------------------


def verify_point(
    name: str, mode: int, theta2: float, theta3: float, params: Flebot2Params | None = None
) -> SingularPoint:
    """Check independently that mode ``mode`` is lost at (theta2, theta3).

    Raises
    ------
    VerificationError
        If sigma_min/sigma_max >= RATIO_TOL (and the arm is not on the
        vertical axis, see :data:`AXIS_REL_TOL`) or no free frequency equals
        the clamped frequency of ``mode``.
    """
    sub = subsystem(name)
    par = Flebot2Params() if params is None else params
    theta, p = sub._args(theta2, theta3, par)
    out = sigma_function(name)(theta, p)
    smax, ratio = float(out[0][0]), float(out[1])
    # B = 0 (to rounding) where the whole arm lies on the vertical axis
    mats = sub.matrices(theta2, theta3, par)
    scale = np.sqrt(np.abs(mats["M11"]).max() * np.abs(mats["M22"]).max())
    on_axis = bool(np.abs(mats["M12"]).max() <= AXIS_REL_TOL * scale)
    modes = sub.modes(theta2, theta3, par)
    w = modes.clamped_rad_s[mode - 1]
    close = np.min(np.abs(modes.free_rad_s - w)) / w
    if not on_axis and not ratio < RATIO_TOL:
        raise VerificationError(
            f"mode {mode} at theta2={theta2!r}, theta3={theta3!r} rad: "
            f"sigma_min/sigma_max = {ratio:.3e} >= {RATIO_TOL:g}"
        )
    if not close <= FREQ_TOL:
        raise VerificationError(
            f"mode {mode} at theta2={theta2!r}, theta3={theta3!r} rad: clamped "
            f"frequency {w} rad/s matches no free frequency (rel. gap {close:.3e})"
        )
    del smax
    return SingularPoint(mode, float(theta2), float(theta3), float(w), ratio, on_axis)


# ---------------------------------------------------------------------------
# Roots on a cut
# ---------------------------------------------------------------------------


def _roots_on_cut(
    name: str, free: int, fixed_value: float, p: np.ndarray, n_scan: int
) -> list[tuple[int, float, np.ndarray]]:
    """All roots (mode, angle in (-pi, pi], y) on the cut, angle ``free`` unknown."""
    sys = _system(name)
    sub = sys.sub
    # one step past the seam, so that a root at +-pi is bracketed
    h = TWO_PI / (n_scan - 1)
    grid = -math.pi + h * np.arange(n_scan + 1)
    f, lam, phi = _scan(sub, free, fixed_value, grid, p)
    found: list[tuple[int, float, np.ndarray]] = []
    for i in range(sys.m):
        fi = f[i]
        scale = np.abs(fi).max()
        cand = []
        for j in range(len(grid) - 1):
            a, b = fi[j], fi[j + 1]
            if a == 0 or a * b < 0:
                t = 0.0 if a == 0 else a / (a - b)
                cand.append(j + t)
            elif j > 0 and abs(a) <= abs(fi[j - 1]) and abs(a) <= abs(b) and abs(a) < 1e-3 * scale:
                # near-tangency: a local minimum of |f| may hide two close roots
                cand += [j - 0.5, float(j), j + 0.5]
        if fi[-1] == 0:
            cand.append(float(len(grid) - 1))
        for c in cand:
            j = min(int(math.floor(c)), len(grid) - 2)
            t = c - j
            x0 = grid[j] + t * h
            phi0 = phi[j, :, i] if t < 0.5 else phi[j + 1, :, i]
            lam0 = lam[j, i] if t < 0.5 else lam[j + 1, i]
            y, ok = sys.solve_cut(free, fixed_value, np.concatenate([[x0], [lam0], phi0]), p)
            if not ok or abs(y[0] - x0) > 2 * h:
                continue
            # the converged eigenvalue must still be mode i's
            ang = sys.full(free, fixed_value, y)[:2]
            Mb, Kb = _batch(sub, np.array([ang[0]]), np.array([ang[1]]), p)
            lam_c, _ = _clamped_batch(Mb[:, 1:, 1:], Kb[:, 1:, 1:])
            if abs(lam_c[0, i] - y[1]) > 1e-9 * abs(y[1]):
                continue
            y = y.copy()
            y[0] = wrap(y[0])
            if y[0] <= -math.pi + MERGE_TOL:
                y[0] = math.pi
            if any(md == i + 1 and abs(float(wrap(r - y[0]))) < MERGE_TOL for md, r, _ in found):
                continue
            found.append((i + 1, float(y[0]), y))
    found.sort(key=lambda r: (r[0], r[1]))
    return found


def singular_points(
    name: str,
    theta2: float,
    params: Flebot2Params | None = None,
    n_scan: int = 1441,
    verify: bool = True,
) -> list[SingularPoint]:
    """Every theta3 in (-pi, pi] where a mode is uncontrollable, at ``theta2`` [rad].

    Returns an empty list for a subsystem with more than one input (the
    vertical subsystem: a mode is lost only where two equations hold, and
    none is, see :func:`vertical_min_ratio`).
    """
    t2 = check_angle("theta2", theta2)
    sub = subsystem(name)
    if sub.n_joints != 1:
        return []
    par = Flebot2Params() if params is None else params
    roots = _roots_on_cut(name, 1, t2, par.vector(), n_scan)
    out = []
    for mode, t3, _ in roots:
        out.append(
            verify_point(name, mode, t2, t3, par)
            if verify
            else SingularPoint(mode, t2, t3, math.nan, math.nan, False)
        )
    return out


# ---------------------------------------------------------------------------
# Continuation
# ---------------------------------------------------------------------------


def _tangent_from(J: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    _, _, vt = np.linalg.svd(J)
    t = vt[-1]
    t = t / np.linalg.norm(t[:2])
    if prev is not None and np.dot(t[:2], prev[:2]) < 0:
        t = -t
    return t


def densify(
    sys: CurveSystem, arr: np.ndarray, p: np.ndarray, step: float, iterations: int = 8
) -> np.ndarray:
    """Insert points so that consecutive ones are at most ``step`` apart (angles).

    Each inserted point starts on the chord between two traced points and is
    projected onto the curve by batched Newton on ``F(x) = 0`` with the
    chord-normal hyperplane through its start (compiled residuals and
    Jacobians for all points at once).  Raises if a point does not converge.
    """
    seg = np.hypot(*(np.diff(arr[:, :2], axis=0).T))
    k = np.maximum(1, np.ceil(seg / step).astype(int))
    if np.all(k == 1):
        return arr
    starts, dirs, owner = [], [], []
    for i in np.flatnonzero(k > 1):
        a, b = arr[i], arr[i + 1]
        for j in range(1, k[i]):
            starts.append(a + (b - a) * (j / k[i]))
            dirs.append((b - a)[:2] / seg[i])
            owner.append(i)
    X0 = np.array(starts)
    X = X0.copy()
    D = np.array(dirs)
    n = X.shape[1]
    f = sys.residual_rows
    for _ in range(iterations):
        out = f.rows(X, p)
        F, J = out[:, : n - 1], out[:, n - 1 :].reshape(-1, n, n - 1).transpose(0, 2, 1)
        G = np.concatenate([F, np.einsum("ij,ij->i", D, X[:, :2] - X0[:, :2])[:, None]], axis=1)
        JJ = np.concatenate(
            [J, np.concatenate([D, np.zeros((len(X), n - 2))], axis=1)[:, None, :]], axis=1
        )
        X = X - np.linalg.solve(JJ, G[..., None])[..., 0]
    out = f.rows(X, p)
    F, J = out[:, : n - 1], out[:, n - 1 :].reshape(-1, n, n - 1).transpose(0, 2, 1)
    scale = np.einsum("kij,kj->ki", np.abs(J), np.maximum(np.abs(X), 1.0)) + 1e-300
    if not np.all(np.abs(F) / scale <= BACKWARD_TOL):
        raise RuntimeError("densification did not converge")
    # merge in order
    pieces: list[np.ndarray] = []
    owner_arr = np.array(owner)
    for seg_i in range(len(arr) - 1):
        pieces.append(arr[seg_i : seg_i + 1])
        if k[seg_i] > 1:
            pieces.append(X[owner_arr == seg_i])
    pieces.append(arr[-1:])
    return np.vstack(pieces)


def _tangent(sys: CurveSystem, x: np.ndarray, p: np.ndarray, prev: np.ndarray | None) -> np.ndarray:
    return _tangent_from(np.array(sys.J(x, p)), prev)


def trace_curve(
    sys: CurveSystem, x0: np.ndarray, p: np.ndarray, step: float, max_points: int
) -> tuple[np.ndarray, bool]:
    """Pseudo-arclength continuation from x0 until the curve closes on the torus.

    Returns the points (rows ``x``, angles unwrapped) and whether the curve
    closed.  The step is measured in the (theta2, theta3) plane and never
    exceeds ``1.2 step`` [rad]; it is halved when the corrector fails or
    lands farther than that.
    """
    pts = [x0.copy()]
    t = _tangent(sys, x0, p, None)
    x = x0.copy()
    h = step
    travelled: float = 0.0
    closed = False
    while len(pts) < max_points:
        xp = x + h * t
        out = sys.step(xp, t, p)
        sol = np.array(out[0]).ravel()
        dist = np.linalg.norm(sol[:2] - x[:2])
        ok = np.all(np.isfinite(sol)) and (
            backward_error(np.array(out[1]).ravel(), np.array(out[2]), sol) <= BACKWARD_TOL
        )
        if not ok or dist > 1.2 * h:
            h /= 2
            if h < step * 1e-4:
                raise RuntimeError("continuation failed: step size underflow")
            continue
        t = _tangent_from(np.array(out[2]), t)
        x = sol
        pts.append(x.copy())
        travelled += float(dist)
        h = min(step, 2 * h)
        # closed on the torus: back at the start (mod 2 pi) after a real excursion
        d0 = np.abs(wrap(x[:2] - x0[:2]))
        if travelled > 4 * step and np.hypot(*d0) < 0.75 * step:
            closed = True
            break
    if closed:
        # end exactly on the start point (the same point of the torus,
        # unwrapped), dropping a last point that overshot it
        shift = x[:2] - wrap(x[:2] - x0[:2]) - x0[:2]
        end = x0.copy()
        end[:2] += shift
        while len(pts) > 2 and np.dot(pts[-1][:2] - end[:2], t[:2]) > 0:
            pts.pop()
        pts.append(end)
    return np.array(pts), closed


def singular_lines(
    name: str,
    params: Flebot2Params | None = None,
    step_deg: float = 0.2,
    n_cuts: int = 6,
    n_scan: int = 721,
    max_points: int = 100_000,
) -> list[Line]:
    """Trace every singular line of ``name`` on the torus (-pi, pi]^2.

    Seeds are the roots on ``n_cuts`` cuts of constant theta2 and of
    constant theta3 (so a closed curve is found if it crosses any of them);
    each seed not already on a traced line of the same mode is continued by
    pseudo-arclength until the curve closes.  Consecutive points are at most
    ``1.2 step_deg`` degrees apart in (theta2, theta3) (0.24 deg by default).
    Results are cached per argument set (the Line objects are shared: do not
    modify them).

    Returns an empty list for a multi-input subsystem.
    """
    par = Flebot2Params() if params is None else params
    return list(_singular_lines(name, par, step_deg, n_cuts, n_scan, max_points))


@cache
def _singular_lines(
    name: str,
    params: Flebot2Params,
    step_deg: float,
    n_cuts: int,
    n_scan: int,
    max_points: int,
) -> tuple[Line, ...]:
    sub = subsystem(name)
    if sub.n_joints != 1:
        return ()
    p = params.vector()
    sys = _system(name)
    step = math.radians(step_deg)
    # trace with steps of up to 1.5 deg, then densify to step_deg by batched Newton
    trace_step = max(step, math.radians(1.5))
    seeds: list[tuple[int, np.ndarray]] = []
    cuts = -math.pi + (np.arange(n_cuts) + 0.5) * TWO_PI / n_cuts
    for free in (1, 0):
        for c in cuts:
            for mode, _, y in _roots_on_cut(name, free, float(c), p, n_scan):
                seeds.append((mode, sys.full(free, float(c), y)))
    lines: list[Line] = []
    for mode, x0 in seeds:
        if any(ln.mode == mode and _near_polyline(x0[:2], ln, 3 * trace_step) for ln in lines):
            continue
        arr, closed = trace_curve(sys, x0, p, trace_step, max_points)
        arr = densify(sys, arr, p, step)
        lines.append(Line(mode, arr[:, 0], arr[:, 1], closed))
    lines.sort(key=lambda ln: (ln.mode, float(wrap(ln.theta2[0]))))
    return tuple(lines)


def _near_polyline(pt: np.ndarray, line: Line, tol: float) -> bool:
    d2 = wrap(line.theta2 - pt[0])
    d3 = wrap(line.theta3 - pt[1])
    return bool(np.min(np.hypot(d2, d3)) < tol)


def vertical_min_ratio(
    params: Flebot2Params | None = None, n: int = 181
) -> tuple[float, float, float]:
    """Minimum of sigma_min/sigma_max of the vertical subsystem over a grid.

    Returns (ratio, theta2, theta3) at the minimising grid point [rad].  The
    vertical subsystem depends on theta3 only (gravity compensated).
    """
    from .controllability import sigma_grid

    t3 = np.linspace(-math.pi, math.pi, n)
    g = sigma_grid("vertical", np.zeros_like(t3), t3, params)
    j = int(np.nanargmin(g["ratio"]))
    return float(g["ratio"][j]), 0.0, float(t3[j])


def distance_to_lines(
    lines: list[Line], theta2: float, theta3: float, mode: int | None = None
) -> float:
    """Euclidean distance on the torus from (theta2, theta3) to the polylines [rad].

    Point-to-segment distances; the chord error of the polyline is below
    ``step^2 * curvature / 8`` (about 1e-6 rad for the default step).
    """
    best = math.inf
    for ln in lines:
        if mode is not None and ln.mode != mode:
            continue
        a = np.asarray(wrap(ln.theta2 - theta2))
        b = np.asarray(wrap(ln.theta3 - theta3))
        # segments between consecutive points (unwrapped differences)
        da, db = np.diff(ln.theta2), np.diff(ln.theta3)
        a0, b0 = a[:-1], b[:-1]
        L2 = da**2 + db**2
        t = np.clip(-(a0 * da + b0 * db) / np.where(L2 > 0, L2, 1), 0, 1)
        d = np.hypot(a0 + t * da, b0 + t * db)
        best = min(best, float(d.min()))
    return best


def lines_json(lines: list[Line]) -> list[dict[str, object]]:
    """Polylines for JSON: one entry per seam-split piece, angles in degrees."""
    out: list[dict[str, object]] = []
    for ln in lines:
        for a, b in ln.pieces():
            out.append({"mode": ln.mode, "theta2_deg": np.degrees(a), "theta3_deg": np.degrees(b)})
    return out


def root_sensitivity(
    name: str, mode: int, theta2: float, theta3: float, params: Flebot2Params | None = None
) -> dict[str, float]:
    """d theta3* / d p of a singular point at fixed theta2 [rad per unit of p].

    Implicit function theorem on the labelled system ``F(y; theta2, p) = 0``,
    ``y = (theta3, lambda, phi)``: ``dy/dp = -F_y^-1 F_p``, with both
    Jacobians from CasADi.  Returns one entry per parameter name (SI units).
    """
    sys = _system(name)
    par = Flebot2Params() if params is None else params
    pt = verify_point(name, mode, theta2, theta3, par)
    sub = subsystem(name)
    phi = sub.modes(pt.theta2, pt.theta3, par).clamped_shapes[:, mode - 1]
    x = np.concatenate([[pt.theta2, pt.theta3, pt.omega**2], phi])
    xs = ca.SX.sym("x", sys.n)
    ps = ca.SX.sym("p", len(PARAM_NAMES))
    F = sys.F(xs, ps)
    Jy = ca.Function("Jy", [xs, ps], [ca.jacobian(F, xs[1:])])
    Jp = ca.Function("Jp", [xs, ps], [ca.jacobian(F, ps)])
    dy = -np.linalg.solve(np.array(Jy(x, par.vector())), np.array(Jp(x, par.vector())))
    return {n: float(dy[0, k]) for k, n in enumerate(PARAM_NAMES)}
