"""Vibration controllability: Gc of Eq. (11), its singular values, per-mode measures.

For every model of the form of Eq. (9) (undamped), with ``P = (M^-1)_21``,
``S = (M^-1)_22``::

    Gc = [B, AB, ..., A^(2m-1) B]
       = column permutation of blockdiag(C2, C2),
    C2 = [P, -S K P, (S K)^2 P, ..., (-S K)^(m-1) P]      (m x m*nj)

since ``A^(2k) B = [(-SK)^k P; 0]`` and ``A^(2k+1) B = [0; (-SK)^k P]``.  So
the singular values of Gc are those of the small matrix C2, each twice.
They are computed in SX, exactly and without forming ``C2 C2^T`` for the
small singular value (which would square its conditioning):

* ``sigma_max^2`` is the largest eigenvalue of the 2x2 Gram matrix
  ``C2 C2^T`` (accurate to relative rounding for the *largest* value);
* ``sigma_min = sqrt(sum of squared 2x2 minors) / sigma_max`` by
  Cauchy-Binet, ``det(C2 C2^T) = sum_J det(C2[:, J])^2``; each minor is
  accurate to ``eps * sigma_max^2``, hence ``sigma_min`` to ``eps *
  sigma_max``.

Both subsystems of FLEBOT II have ``m = 2`` elastic coordinates and use these
closed forms; a model with ``m > 2`` gets :func:`jacobi_singular_values`, an
unrolled one-sided Jacobi SVD in SX (same accuracy, any ``m``).

Scaled variant: ``A^k`` grows like ``omega^k``, so the raw Gc mixes scales.
``sigma_scaled`` are the singular values of Gc for Eq. (9) written in the
dimensionless time ``tau = omega_ref t`` with the state ``[de/dtau; e]``,
where ``omega_ref = sqrt(trace(S K) / m)`` is the RMS of the free
frequencies at that configuration: ``A -> [[0, -SK/omega_ref^2], [I, 0]]``,
``B -> [P; 0]`` (the common factor ``1/omega_ref^2`` of B is dropped), so
block ``k`` of C2 is divided by ``omega_ref^(2k)``.  Its ratio
``sigma_min/sigma_max`` is dimensionless and O(0.1-1) away from the lines.
"""

from __future__ import annotations

import itertools
from functools import cache

import casadi as ca
import numpy as np

from .model import Subsystem, subsystem
from .params import PARAM_NAMES, Flebot2Params

__all__ = [
    "controllability_matrix",
    "krylov_matrix",
    "sigma_function",
    "sigma",
    "sigma_grid",
    "modal_coupling",
]


def _symbols() -> tuple[ca.SX, ca.SX]:
    return ca.SX.sym("theta", 3), ca.SX.sym("p", len(PARAM_NAMES))


def _C2(sub: Subsystem, theta: ca.SX, p: ca.SX, omega_ref: ca.SX | float = 1.0) -> ca.SX:
    b = sub.blocks(theta, p)
    SK = b["S"] @ b["K22"]
    blocks, cur = [], b["P"]
    for k in range(sub.n_elastic):
        blocks.append(cur / omega_ref ** (2 * k))
        cur = -SK @ cur
    return ca.horzcat(*blocks)


@cache
def controllability_matrix(name: str) -> ca.Function:
    """Gc(theta, p) = [B, AB, ..., A^(2m-1) B] of Eq. (11), undamped model."""
    sub = subsystem(name)
    theta, p = _symbols()
    A, B = sub.state_space(theta, p)
    cols, cur = [], B
    for _ in range(2 * sub.n_elastic):
        cols.append(cur)
        cur = A @ cur
    return ca.Function(f"Gc_{name}", [theta, p], [ca.horzcat(*cols)], ["theta", "p"], ["Gc"])


@cache
def krylov_matrix(name: str) -> ca.Function:
    """C2(theta, p) = [P, -SKP, ..., (-SK)^(m-1) P], whose singular values are Gc's."""
    sub = subsystem(name)
    theta, p = _symbols()
    return ca.Function(f"C2_{name}", [theta, p], [_C2(sub, theta, p)], ["theta", "p"], ["C2"])


#: Sweeps of the unrolled one-sided Jacobi SVD used for m > 2.
JACOBI_SWEEPS = 10


def jacobi_singular_values(C: ca.SX, sweeps: int = JACOBI_SWEEPS) -> ca.SX:
    """Singular values (descending) of an m x k SX matrix, k >= m, any m.

    One-sided Jacobi on the rows, unrolled for a fixed number of sweeps: each
    rotation makes a pair of rows orthogonal; at convergence the row norms
    are the singular values.  Accurate to rounding relative to each value,
    small ones included (no C C^T is formed).  A pair that is already
    orthogonal is left alone (no division by zero).
    """
    m = C.shape[0]
    rows = [C[i, :] for i in range(m)]
    for _ in range(sweeps):
        for i in range(m - 1):
            for j in range(i + 1, m):
                a = ca.dot(rows[i], rows[i])
                b = ca.dot(rows[j], rows[j])
                g = ca.dot(rows[i], rows[j])
                zeta = (b - a) / ca.if_else(g == 0, 1, 2 * g)
                t = ca.sign(zeta) / (ca.fabs(zeta) + ca.sqrt(1 + zeta**2))
                t = ca.if_else(zeta == 0, 1, t)
                cs = ca.if_else(g == 0, 1, 1 / ca.sqrt(1 + t**2))
                sn = ca.if_else(g == 0, 0, cs * t)
                ri, rj = rows[i], rows[j]
                rows[i], rows[j] = cs * ri - sn * rj, sn * ri + cs * rj
    sv = [ca.norm_2(r.T) for r in rows]
    # sorting network (descending)
    for i in range(m):
        for j in range(m - 1 - i):
            hi, lo = ca.fmax(sv[j], sv[j + 1]), ca.fmin(sv[j], sv[j + 1])
            sv[j], sv[j + 1] = hi, lo
    return ca.vertcat(*sv)


def _sv_small(C: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(sigma_max, sigma_min) of an m x k matrix, k >= m (closed form for m <= 2)."""
    m, k = C.shape
    if m == 1:
        s = ca.norm_2(C.T)
        return s, s
    if m > 2:
        sv = jacobi_singular_values(C)
        return sv[0], sv[m - 1]
    G = C @ C.T
    half_tr = (G[0, 0] + G[1, 1]) / 2
    rad = ca.sqrt(((G[0, 0] - G[1, 1]) / 2) ** 2 + G[0, 1] ** 2)
    smax = ca.sqrt(half_tr + rad)
    minors = [C[0, i] * C[1, j] - C[0, j] * C[1, i] for i, j in itertools.combinations(range(k), 2)]
    vol = ca.norm_2(ca.vertcat(*minors))
    smin = ca.if_else(smax > 0, vol / smax, 0)
    return smax, smin


@cache
def sigma_function(name: str) -> ca.Function:
    """CasADi Function (theta, p) -> singular values and derived measures.

    Outputs
    -------
    sigma : (2m,)  singular values of Gc, descending (each value of C2 twice)
    ratio : sigma_min / sigma_max (NaN where B = 0: arm on the vertical axis)
    sigma_scaled : (2m,)  singular values in the time scaled by omega_ref
    ratio_scaled : sigma_min / sigma_max of the scaled matrix
    omega_ref : the reference frequency [rad/s]
    det_C2 : det C2 for single-input subsystems (signed, eigenvector-free;
        changes sign at every singular line), NaN otherwise
    """
    sub = subsystem(name)
    theta, p = _symbols()
    b = sub.blocks(theta, p)
    m = sub.n_elastic
    omega_ref = ca.sqrt(ca.trace(b["S"] @ b["K22"]) / m)
    C2 = _C2(sub, theta, p)
    C2s = _C2(sub, theta, p, omega_ref)
    outs = []
    for C in (C2, C2s):
        if m <= 2:
            smax, smin = _sv_small(C)
            sv = ca.vertcat(smax, smax, smin, smin) if m == 2 else ca.vertcat(smax, smax)
        else:
            one = jacobi_singular_values(C)
            smax, smin = one[0], one[m - 1]
            sv = ca.vertcat(*[one[i] for i in range(m) for _ in range(2)])
        ratio = ca.if_else(smax > 0, smin / smax, np.nan)
        outs += [sv, ratio]
    det = ca.det(C2) if sub.n_joints == 1 else ca.SX(np.nan)
    return ca.Function(
        f"sigma_{name}",
        [theta, p],
        [outs[0], outs[1], outs[2], outs[3], omega_ref, det],
        ["theta", "p"],
        ["sigma", "ratio", "sigma_scaled", "ratio_scaled", "omega_ref", "det_C2"],
    )


@cache
def sigma_values_function(name: str, scaled: bool = False) -> ca.Function:
    """CasADi Function (theta, p) -> the singular values of Gc only (2m, dense).

    ``scaled=True``: those of the time-scaled matrix (``sigma_scaled``).
    """
    f = sigma_function(name)
    theta, p = ca.SX.sym("theta", 3), ca.SX.sym("p", len(PARAM_NAMES))
    sv = ca.densify(f(theta, p)[2 if scaled else 0])
    tag = "sigma_scaled" if scaled else "sigma_values"
    return ca.Function(f"{tag}_{name}", [theta, p], [sv], ["theta", "p"], ["sigma"])


def _pvec(params: Flebot2Params | None) -> np.ndarray:
    return (Flebot2Params() if params is None else params).vector()


def sigma(
    name: str, theta2: float, theta3: float, params: Flebot2Params | None = None
) -> dict[str, np.ndarray | float]:
    """Singular values of Gc and derived measures at one configuration [rad]."""
    sub = subsystem(name)
    theta, p = sub._args(theta2, theta3, params)
    out = sigma_function(name).call({"theta": theta, "p": p})
    res: dict[str, np.ndarray | float] = {}
    for key, val in out.items():
        arr = np.array(val).ravel()
        res[key] = arr if key.startswith("sigma") else float(arr[0])
    return res


def sigma_grid(
    name: str,
    theta2: np.ndarray,
    theta3: np.ndarray,
    params: Flebot2Params | None = None,
) -> dict[str, np.ndarray]:
    """Vectorised :func:`sigma` over arrays of equal shape (radians).

    One mapped CasADi evaluation, no Python loop over points.  Returns
    arrays of shape ``theta2.shape`` (+ ``(2m,)`` for the singular values).
    """
    t2, t3 = np.broadcast_arrays(np.asarray(theta2, float), np.asarray(theta3, float))
    if not (np.all(np.isfinite(t2)) and np.all(np.isfinite(t3))):
        from .errors import ConfigurationError

        raise ConfigurationError("theta2 and theta3 must be finite [rad]")
    shape = t2.shape
    n = t2.size
    th = np.vstack([np.zeros(n), t2.ravel(), t3.ravel()])
    f = sigma_function(name).map(n, "serial") if n > 0 else None
    if f is None:
        return {}
    P = np.repeat(_pvec(params)[:, None], n, axis=1)
    out = f.call({"theta": th, "p": P})
    res = {}
    for key, val in out.items():
        arr = np.array(val)
        if key.startswith("sigma"):
            res[key] = arr.T.reshape(shape + (arr.shape[0],))
        else:
            res[key] = arr.reshape(shape)
    return res


def modal_coupling(
    name: str, theta2: float, theta3: float, params: Flebot2Params | None = None
) -> dict[str, np.ndarray]:
    """Per-mode controllability measures at one configuration.

    Returns
    -------
    dict with
        ``reaction`` (m, nj): ``M12 phi_i`` for each clamped mode ``phi_i``
        (mass-normalised, largest-magnitude entry positive) -- the reaction
        of the vibrating mode on the actuated joints [kg^1/2 m]; zero
        exactly when mode ``i`` is uncontrollable (DESIGN.md).
        ``participation`` (m,): ``rho_i = (M12 phi_i)^T M11^-1 (M12 phi_i)``,
        the joint-effective modal mass fraction of mode ``i``: dimensionless,
        sign-free, in [0, 1), zero exactly on mode ``i``'s singular lines.
    """
    sub = subsystem(name)
    mats = sub.matrices(theta2, theta3, params)
    phi = sub.modes(theta2, theta3, params).clamped_shapes
    r = (mats["M12"] @ phi).T  # (m, nj)
    M11inv = np.linalg.inv(mats["M11"])
    rho = np.einsum("ij,jk,ik->i", r, M11inv, r)
    return {"reaction": r, "participation": rho}
