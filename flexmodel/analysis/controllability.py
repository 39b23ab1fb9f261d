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

For ``m = 2`` (both subsystems of FLEBOT II) these closed forms are used; for
``m > 2`` (the horizontal subsystem of ``arm3``, the single link) the
Cauchy-Binet identity no longer gives ``sigma_min`` and
:func:`jacobi_singular_values`, an unrolled one-sided Jacobi SVD in SX, does
(any ``m``, any number of inputs; backward stable).

Numbers without a graph: for ``m > 2`` :func:`sigma`, :func:`sigma_grid` and
:func:`controllability_number` do not build the symbolic SVD (its graph grows
like ``sweeps m^3 nj``: about 4 s of CasADi construction for a 20-segment
boom).  They form C2 from the numeric blocks and take its singular values to
relative accuracy with LAPACK's preconditioned Jacobi SVD (:func:`relative_sv`),
each value with a bound on its error: C2 is graded by columns, and beyond a
dozen modes or so its small values, and the ratio, have no correct digit in
double precision, which the bound says (the time-scaled ratio keeps digits
longer);
:func:`jacobi_sv` is the same one-sided Jacobi as the SX one in numpy
(batched, round-robin, sweeping until every pair of rows is orthogonal to
rounding instead of a fixed count), the cross-check and the measure of how
many sweeps a size needs (the fixed 10 of the SX SVD converge C2 for ``m``
up to about 8; a 20-segment boom needs 17 to 29).  For
``m <= 2`` (FLEBOT II) the closed forms above are evaluated, as before.
:func:`sigma_function` (for the exports and the compiled maps) is built once
per subsystem and kept on disk next to the compiled kernels
(:func:`flexmodel.numerics.build.saved_function`, keyed by the model's hash).

Every function takes a :class:`~flexmodel.core.model.Subsystem` of any model.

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
from scipy.linalg.lapack import dgejsv

from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.numerics.batched_modes import batch_matrices
from flexmodel.numerics.build import saved_function

__all__ = [
    "controllability_matrix",
    "krylov_matrix",
    "sigma_function",
    "sigma",
    "sigma_grid",
    "sigma_configurations",
    "modal_coupling",
    "jacobi_sv",
    "relative_sv",
    "resolved",
    "JACOBI_MAX_SWEEPS",
]


def symbols(sub: Subsystem) -> tuple[ca.SX, ca.SX]:
    """Symbolic inputs ``(theta, p)`` of the generated Functions of ``sub``'s model."""
    return (
        ca.SX.sym("theta", len(sub.model.joints)),
        ca.SX.sym("p", len(sub.model.Params.NAMES)),
    )


def _C2(sub: Subsystem, theta: ca.SX, p: ca.SX, omega_ref: ca.SX | float = 1.0) -> ca.SX:
    b = sub.blocks(theta, p)
    SK = b["S"] @ b["K22"]
    blocks, cur = [], b["P"]
    for k in range(sub.n_elastic):
        blocks.append(cur / omega_ref ** (2 * k))
        cur = -SK @ cur
    return ca.horzcat(*blocks)


@cache
def controllability_matrix(sub: Subsystem) -> ca.Function:
    """Gc(theta, p) = [B, AB, ..., A^(2m-1) B] of Eq. (11), undamped model.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    casadi.Function
        ``(theta [rad], p) -> Gc``.
    """
    theta, p = symbols(sub)
    A, B = sub.state_space(theta, p)
    cols, cur = [], B
    for _ in range(2 * sub.n_elastic):
        cols.append(cur)
        cur = A @ cur
    return ca.Function(f"Gc_{sub.name}", [theta, p], [ca.horzcat(*cols)], ["theta", "p"], ["Gc"])


@cache
def krylov_matrix(sub: Subsystem) -> ca.Function:
    """C2(theta, p) = [P, -SKP, ..., (-SK)^(m-1) P], whose singular values are Gc's.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    casadi.Function
        ``(theta [rad], p) -> C2``.
    """
    theta, p = symbols(sub)
    return ca.Function(f"C2_{sub.name}", [theta, p], [_C2(sub, theta, p)], ["theta", "p"], ["C2"])


#: Sweeps of the unrolled one-sided Jacobi SVD used for m > 2.
JACOBI_SWEEPS = 10


def jacobi_singular_values(C: ca.SX, sweeps: int = JACOBI_SWEEPS) -> ca.SX:
    """Singular values (descending) of an m x k SX matrix, k >= m, any m.

    One-sided Jacobi on the rows, unrolled for a fixed number of sweeps: each
    rotation makes a pair of rows orthogonal; at convergence the row norms
    are the singular values (no C C^T is formed).  Backward stable: each
    value within about ``eps sigma_1`` of the exact one; the small values of
    a Krylov matrix graded over many decades may have fewer digits (the
    bounds of :func:`relative_sv`).  A pair that is already orthogonal is
    left alone (no division by zero).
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


def determinant(C: ca.SX) -> ca.SX:
    """det of a square SX matrix: cofactor expansion up to 4x4, else pivoted LU.

    ``casadi.det`` expands by minors (exponential cost: 10x10 takes 1e7
    operations); Gaussian elimination with partial pivoting, written with
    ``if_else`` row swaps, is O(n^3) and keeps the sign exact.
    """
    n = C.shape[0]
    if n <= 4:
        return ca.det(C)
    rows = [C[i, :] for i in range(n)]
    det = ca.SX(1)
    for k in range(n):
        # bring the row with the largest |entry| in column k to position k
        for i in range(k + 1, n):
            swap = ca.fabs(rows[i][k]) > ca.fabs(rows[k][k])
            rk, ri = rows[k], rows[i]
            rows[k] = ca.if_else(swap, ri, rk)
            rows[i] = ca.if_else(swap, rk, ri)
            det = ca.if_else(swap, -det, det)
        piv = rows[k][k]
        det = det * piv
        safe = ca.if_else(piv == 0, 1, piv)
        for i in range(k + 1, n):
            rows[i] = rows[i] - (rows[i][k] / safe) * rows[k]
    return det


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
def sigma_function(sub: Subsystem) -> ca.Function:
    """CasADi Function (theta, p) -> singular values and derived measures.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    casadi.Function
        ``(theta [rad], p) ->`` its outputs:

        * ``sigma`` (2m,): singular values of Gc, descending (each value of C2 twice);
        * ``ratio``: sigma_min / sigma_max [-] (NaN where B = 0: arm on the vertical axis);
        * ``sigma_scaled`` (2m,): singular values in the time scaled by omega_ref;
        * ``ratio_scaled``: sigma_min / sigma_max of the scaled matrix [-];
        * ``omega_ref``: the reference frequency [rad/s];
        * ``det_C2``: det C2 for single-input subsystems (signed, eigenvector-free;
          changes sign at every singular line), NaN otherwise.

    Raises
    ------
    ConfigurationError
        If the subsystem has no elastic coordinates.
    """
    if sub.n_elastic == 0:
        raise ConfigurationError(f"subsystem {sub.name} has no elastic coordinates")
    key = f"{sub.model.hash}-{sub.name}-sweeps{JACOBI_SWEEPS}-v1"
    return saved_function(f"sigma_{sub.name}", key, lambda: _build_sigma_function(sub))


def _build_sigma_function(sub: Subsystem) -> ca.Function:
    theta, p = symbols(sub)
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
    det = determinant(C2) if sub.n_joints == 1 else ca.SX(np.nan)
    return ca.Function(
        f"sigma_{sub.name}",
        [theta, p],
        [outs[0], outs[1], outs[2], outs[3], omega_ref, det],
        ["theta", "p"],
        ["sigma", "ratio", "sigma_scaled", "ratio_scaled", "omega_ref", "det_C2"],
    )


@cache
def sigma_values_function(sub: Subsystem, scaled: bool = False) -> ca.Function:
    """CasADi Function (theta, p) -> the singular values of Gc only (2m, dense).

    ``scaled=True``: those of the time-scaled matrix (``sigma_scaled``).
    """
    f = sigma_function(sub)
    theta, p = symbols(sub)
    sv = ca.densify(f(theta, p)[2 if scaled else 0])
    tag = "sigma_scaled" if scaled else "sigma_values"
    return ca.Function(f"{tag}_{sub.name}", [theta, p], [sv], ["theta", "p"], ["sigma"])


#: Most sweeps of the numeric one-sided Jacobi SVD; it stops at the first sweep
#: that finds every pair of rows orthogonal to rounding (C2 of a 20-segment
#: boom: 7 sweeps; of a 40-segment link: 9).
JACOBI_MAX_SWEEPS = 60


def _round_robin(m: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The m - 1 rounds of disjoint row pairs that visit every pair once (m even or odd)."""
    players = list(range(m)) + ([-1] if m % 2 else [])
    n = len(players)
    rounds = []
    for _ in range(n - 1):
        pairs = [(players[t], players[n - 1 - t]) for t in range(n // 2)]
        pairs = [(min(a, b), max(a, b)) for a, b in pairs if a >= 0 and b >= 0]
        rounds.append((np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])))
        players = [players[0], players[-1], *players[1:-1]]
    return rounds


def jacobi_sv(C: np.ndarray, max_sweeps: int = JACOBI_MAX_SWEEPS) -> tuple[np.ndarray, int]:
    """Singular values (descending) of m x k matrices ``C`` (..., m, k), k >= m; and the sweeps.

    The one-sided Jacobi SVD of :func:`jacobi_singular_values` in numbers:
    each rotation makes a pair of rows orthogonal, the row norms at
    convergence are the singular values (no ``C C^T`` formed; backward
    stable, the bounds of :func:`relative_sv` without its ``kappa(B)`` one).  Disjoint pairs are rotated together (the
    round-robin order: ``m - 1`` rounds per sweep) and every matrix of the
    batch at once; the sweeps stop when no pair of any matrix is further
    from orthogonal than ``eps sqrt(|r_i|^2 |r_j|^2)``.

    Parameters
    ----------
    C : ndarray (..., m, k)
        The matrices, ``k >= m``.
    max_sweeps : int, optional
        Sweeps at most.

    Returns
    -------
    sigma : ndarray (..., m)
        The singular values of each matrix, descending.
    sweeps : int
        The sweeps it took.

    Raises
    ------
    NumericalError
        If the sweeps do not converge within ``max_sweeps``.
    """
    C = np.asarray(C, dtype=float)
    m, k = C.shape[-2:]
    batch = C.shape[:-2]
    R = np.ascontiguousarray(np.moveaxis(C.reshape((-1, m, k)), 1, 0))  # (m, N, k)
    eps = np.finfo(float).eps
    rounds = _round_robin(m) if m > 1 else []
    sweeps = 0
    while rounds:
        if sweeps == max_sweeps:
            raise NumericalError(f"the Jacobi SVD did not converge in {max_sweeps} sweeps")
        sweeps += 1
        rotated = False
        for I, J in rounds:
            ri, rj = R[I], R[J]
            a = np.einsum("pnk,pnk->pn", ri, ri)
            b = np.einsum("pnk,pnk->pn", rj, rj)
            g = np.einsum("pnk,pnk->pn", ri, rj)
            act = np.abs(g) > eps * np.sqrt(a) * np.sqrt(b)
            if not act.any():
                continue
            rotated = True
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                zeta = (b - a) / np.where(act, 2 * g, 1.0)
                big = np.abs(zeta) > 1e150  # zeta^2 would overflow: t = 1 / (2 zeta)
                t = np.where(
                    big,
                    0.5 / np.where(big, zeta, 1.0),
                    np.sign(zeta) / (np.abs(zeta) + np.sqrt(1 + np.where(big, 0.0, zeta) ** 2)),
                )
            t = np.where(zeta == 0, 1.0, t)
            cs = np.where(act, 1 / np.sqrt(1 + t**2), 1.0)[..., None]
            sn = np.where(act, cs[..., 0] * t, 0.0)[..., None]
            R[I], R[J] = cs * ri - sn * rj, sn * ri + cs * rj
        if not rotated:
            break
    sv = -np.sort(-np.linalg.norm(R, axis=-1), axis=0)  # (m, N), descending
    return np.moveaxis(sv, 0, -1).reshape(batch + (m,)), sweeps


#: The error bounds' tolerance of :func:`relative_sv` below which the column-scaled
#: condition number is not computed (the absolute bound is already this tight).
_KAPPA_NEEDED = 1e-6


def _absolute_bound(sv: np.ndarray, m: int, k: int) -> tuple[np.ndarray, float]:
    """``c eps sigma_1 / sigma_i`` for values ``sv`` (..., descending) of m x k matrices, and ``c eps``.

    ``c = 4 sqrt(m k)``: the bound every backward-stable SVD keeps (``inf`` for a zero value).
    """
    c = 4.0 * np.sqrt(m * k) * np.finfo(float).eps
    with np.errstate(divide="ignore", invalid="ignore"):
        return c * np.where(sv > 0, sv[..., :1] / sv, np.inf), c


def relative_sv(C: np.ndarray, errors: bool = False):  # type: ignore[no-untyped-def]
    """Singular values (descending) of m x k matrices ``C`` (..., m, k), k >= m, to relative accuracy.

    LAPACK's preconditioned one-sided Jacobi SVD (``dgejsv``, Drmac and
    Veselic), no ``C C^T`` formed.  The Krylov matrices C2 are graded by
    columns (block ``k`` grows like ``omega^(2k)``): a square one is given to
    ``dgejsv`` as it is, with column pivoting (``JOBA='C'``, whose accuracy
    column scaling cannot spoil); a wide one (several inputs) as its
    transpose, graded by rows, with row and column pivoting (``JOBA='F'``).
    A matrix it does not converge on is handed to :func:`jacobi_sv`.

    ``errors=True`` also returns a bound on each value's relative error:

    * always ``e_i = c eps sigma_1 / sigma_i`` (``c = 4 sqrt(m k)``): every
      backward-stable SVD errs by at most about ``eps sigma_1`` in each value;
    * for a square matrix also ``c eps kappa(B)``, with ``B`` the matrix
      with unit columns (``C = B D``): the value's error does not grow with
      the grading (Demmel and Veselic), only with ``B``'s condition number,
      computed where the first bound is above ``1e-6``.

    The bounds are those of the SVD of ``C`` as given: a C2 formed in
    floating point also carries the rounding of its blocks and powers.
    A value whose bound is 1 or more has no correct digit: for ``m`` of 20
    or so the Krylov matrix's ratio ``sigma_min/sigma_max`` (1e-60 and
    below) is beyond double precision however it is computed.  The bound
    and its factor ``c`` are checked against a 450-digit SVD in
    ``tests/test_controllability_accuracy.py``.

    Parameters
    ----------
    C : ndarray (..., m, k)
        The matrices, ``k >= m``.
    errors : bool, optional
        Also return the error bounds.

    Returns
    -------
    sigma : ndarray (..., m)
        The singular values of each matrix, descending.
    error : ndarray (..., m)
        With ``errors=True``: the bound on each value's relative error [-].

    Raises
    ------
    NumericalError
        If neither LAPACK nor :func:`jacobi_sv` converges on a matrix.
    """
    C = np.asarray(C, dtype=float)
    m, k = C.shape[-2:]
    flat = C.reshape((-1, m, k))
    out = np.empty((flat.shape[0], m))
    graded = np.zeros(flat.shape[0], dtype=bool)  # the square, column-pivoted route
    for i, Ci in enumerate(flat):
        if not np.isfinite(Ci).all():  # overflowed powers: no value to compute
            out[i] = np.nan
            continue
        if k == m:
            sva, _, _, work, _, info = dgejsv(Ci, joba=0, jobu=3, jobv=3, jobr=0, jobp=0)
        else:
            sva, _, _, work, _, info = dgejsv(Ci.T, joba=2, jobu=3, jobv=3, jobr=0, jobp=0)
        if info == 0 and work[1] != 0:
            out[i] = -np.sort(-sva * (work[0] / work[1]))
            graded[i] = k == m
        else:
            out[i] = jacobi_sv(Ci)[0]
    sv = out.reshape(C.shape[:-2] + (m,))
    if not errors:
        return sv
    err, c = _absolute_bound(out, m, k)
    err[~np.isfinite(out)] = np.inf
    need = graded & (err[:, -1] > _KAPPA_NEEDED)
    if need.any():
        X = flat[need]
        with np.errstate(divide="ignore", invalid="ignore"):
            # column norms without overflow (the last columns of C2 reach 1e200 and more)
            big = np.max(np.abs(X), axis=1, keepdims=True)
            cols = np.linalg.norm(X / np.where(big > 0, big, 1.0), axis=1) * big[:, 0, :]
            B = X / np.where(cols > 0, cols, 1.0)[:, None, :]
            sb = np.linalg.svd(B, compute_uv=False)
            kappa = np.where((cols > 0).all(axis=1) & (sb[:, -1] > 0), sb[:, 0] / sb[:, -1], np.inf)
        err[need] = np.minimum(err[need], c * kappa[:, None])
    return sv, err.reshape(sv.shape)


def resolved(error: float | np.ndarray) -> np.ndarray:
    """True where a value with this relative error bound is known to within a factor of 2.

    ``(1 + e) < 2 (1 - e)``, i.e. ``e < 1/3``: the test the CLI, the maps and
    the explorer apply before they show a value of :func:`sigma`.

    Parameters
    ----------
    error : float or ndarray
        The bounds on the relative error (``ratio_error`` of :func:`sigma`) [-].

    Returns
    -------
    ndarray of bool
        Whether each value is resolved (0-d for a float).
    """
    e = np.asarray(error, dtype=float)
    return np.asarray(1.0 + e < 2.0 * (1.0 - e))


def _closed_form_errors(sigma: np.ndarray, sub: Subsystem) -> dict[str, np.ndarray]:
    """The error bounds of :func:`relative_sv` (the first one) for values of :func:`sigma_function`.

    ``sigma`` (..., 2m), each value twice: the closed forms of ``m <= 2`` (and
    the SX Jacobi SVD) are backward stable, each value within about ``eps
    sigma_1`` of the exact one.
    """
    m, k = sub.n_elastic, sub.n_elastic * sub.n_joints
    err, _ = _absolute_bound(sigma, m, k)
    return {"error": err, "ratio_error": err[..., 0] + err[..., -1]}


def _krylov_numbers(
    sub: Subsystem, M: np.ndarray, K: np.ndarray, scaled: bool = True
) -> dict[str, np.ndarray]:
    """C2 raw (and time-scaled unless ``scaled=False``), omega_ref, from batches of M and K (N, n, n).

    The blocks are copied contiguous before the batched products: NumPy's
    stacked matmul on strided views of (N, n, n) is several times slower.
    """
    nj, m = sub.n_joints, sub.n_elastic
    M11 = np.ascontiguousarray(M[:, :nj, :nj])
    M12 = np.ascontiguousarray(M[:, :nj, nj:])
    M21 = np.ascontiguousarray(M[:, nj:, :nj])
    M22 = M[:, nj:, nj:]
    K22 = np.ascontiguousarray(K[:, nj:, nj:])
    M11inv = np.linalg.inv(M11)
    S = np.linalg.inv(M22 - (M21 @ M11inv) @ M12)
    P = -((S @ M21) @ M11inv)
    SK = S @ K22
    omega_ref = np.sqrt(np.trace(SK, axis1=1, axis2=2) / m)
    C2 = np.empty((M.shape[0], m, m * nj))
    cur = P
    with np.errstate(over="ignore", invalid="ignore"):  # beyond ~30 modes the raw powers overflow
        for k in range(m):
            C2[:, :, k * nj : (k + 1) * nj] = cur
            cur = -(SK @ cur)
    out = {"C2": C2, "omega_ref": omega_ref}
    if scaled:
        # column block k divided by omega_ref^(2k): the powers of SK / omega_ref^2 (no overflow)
        C2s = np.empty_like(C2)
        SKs = SK / (omega_ref**2)[:, None, None]
        cur = P
        for k in range(m):
            C2s[:, :, k * nj : (k + 1) * nj] = cur
            cur = -(SKs @ cur)
        out["C2s"] = C2s
    return out


def _sigma_numbers(
    sub: Subsystem, M: np.ndarray, K: np.ndarray, scaled: bool = True
) -> dict[str, np.ndarray]:
    """The outputs of :func:`sigma_function` for batches of M and K (N, n, n), in numbers.

    ``scaled=False`` leaves out the time-scaled singular values (half the SVDs).
    """
    kr = _krylov_numbers(sub, M, K, scaled)
    out: dict[str, np.ndarray] = {}
    pairs = ((kr["C2"], ""), (kr["C2s"], "_scaled")) if scaled else ((kr["C2"], ""),)
    for C, name in pairs:
        sv, err = relative_sv(C, errors=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(sv[:, 0] > 0, sv[:, -1] / sv[:, 0], np.nan)
        out["sigma" + name] = np.repeat(sv, 2, axis=1)
        out["ratio" + name] = ratio
        out["sigma" + name + "_error"] = np.repeat(err, 2, axis=1)
        out["ratio" + name + "_error"] = err[:, 0] + err[:, -1]
    out["omega_ref"] = kr["omega_ref"]
    n = M.shape[0]
    with np.errstate(
        over="ignore", invalid="ignore"
    ):  # det C2 overflows (+-inf, NaN) for many modes
        out["det_C2"] = np.linalg.det(kr["C2"]) if sub.n_joints == 1 else np.full(n, np.nan)
    return out


def sigma(
    sub: Subsystem, config: Config, params: Parameters | None = None
) -> dict[str, np.ndarray | float]:
    """Singular values of Gc and derived measures at one configuration [rad].

    The outputs of :func:`sigma_function`; for ``m > 2`` computed in numbers
    (:func:`relative_sv`), without building the symbolic SVD.  With each
    value comes a bound on its relative error: the Krylov matrix of many
    modes is graded beyond double precision, and a ratio whose bound is 1 or
    more is not a number to read.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict
        ``sigma`` (2m,) singular values of Gc, descending, and ``sigma_scaled`` of the time-scaled
        matrix [SI units of Gc]; ``ratio`` and ``ratio_scaled`` (sigma_min/sigma_max [-]);
        ``omega_ref`` [rad/s]; ``det_C2`` (one input: the signed, eigenvector-free measure);
        ``sigma_error``, ``sigma_scaled_error`` (2m,) bounds on each value's relative error and
        ``ratio_error``, ``ratio_scaled_error`` on the ratios' [-] (:func:`relative_sv`; 1 or
        more: no correct digit).

    Raises
    ------
    ConfigurationError
        If the configuration or the plane is invalid.
    ParameterError
        If an angle or a parameter is invalid.
    """
    theta, p = sub.arguments(config, params)
    res: dict[str, np.ndarray | float] = {}
    if sub.n_elastic > 2:
        mk = sub.linear_blocks(config, params)  # K from the compliance, in numbers
        M, K = mk["M"][None], mk["K"][None]
        for key, arr in _sigma_numbers(sub, M, K).items():
            res[key] = arr[0] if key.startswith("sigma") else float(arr[0])
        return res
    out = sigma_function(sub).call({"theta": theta, "p": p})
    for key, val in out.items():
        arr = np.array(val).ravel()
        res[key] = arr if key.startswith("sigma") else float(arr[0])
    for name in ("sigma", "sigma_scaled"):
        e = _closed_form_errors(np.asarray(res[name]), sub)
        res[name + "_error"] = e["error"]
        res[name.replace("sigma", "ratio") + "_error"] = float(e["ratio_error"])
    return res


def sigma_grid(
    sub: Subsystem,
    a: np.ndarray,
    b: np.ndarray | None = None,
    params: Parameters | None = None,
    plane: Plane | None = None,
    scaled: bool = True,
) -> dict[str, np.ndarray]:
    """Vectorised :func:`sigma` over arrays of the plane's varying joints (radians).

    ``a`` (and ``b`` for a 2-D plane) broadcast; the plane defaults to the
    model's default plane.  One mapped CasADi evaluation (``m > 2``: one
    compiled batch of M and K and the batched :func:`jacobi_sv`), no Python
    loop over points.  Returns arrays of the broadcast shape (+ ``(2m,)`` for
    the singular values).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    a : ndarray
        The plane's first angle [rad].
    b : ndarray, optional
        Its second angle [rad] (a 2-D plane), broadcast with ``a``.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        The plane (default: the model's default plane).
    scaled : bool, optional
        Also the time-scaled ``sigma_scaled``, ``ratio_scaled`` (default True; for
        ``m > 2`` leaving them out halves the work).

    Returns
    -------
    dict of str to ndarray
        The entries of :func:`sigma` (with their error bounds), each of the broadcast shape
        (+ ``(2m,)`` for the singular values).

    Raises
    ------
    ConfigurationError
        If an angle is not finite or the plane does not fit the subsystem.
    """
    plane = sub.model.plane() if plane is None else plane
    arrays = [a] if b is None else [a, b]
    plane.check_finite(*arrays)
    th = plane.theta(*arrays)
    shape = th.shape[:-1]
    n = int(np.prod(shape))
    if n == 0:
        return {}
    flat = sigma_configurations(sub, th.reshape(n, -1), params, scaled)
    return {key: arr.reshape(shape + arr.shape[1:]) for key, arr in flat.items()}


def sigma_configurations(
    sub: Subsystem, theta: np.ndarray, params: Parameters | None = None, scaled: bool = True
) -> dict[str, np.ndarray]:
    """The entries of :func:`sigma` at configurations ``theta`` (N, number of joints) [rad].

    ``m > 2``: one compiled batch of M and K and :func:`relative_sv`; ``m <=
    2``: :func:`sigma_function` mapped over the configurations.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    theta : ndarray (N, number of the model's joints)
        The configurations, one per row [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    scaled : bool, optional
        Also the time-scaled values (default True; for ``m > 2`` leaving them out
        halves the work).

    Returns
    -------
    dict of str to ndarray
        The entries of :func:`sigma` (with their error bounds), each with a first axis of N.
    """
    th = np.atleast_2d(np.asarray(theta, dtype=float))
    n = th.shape[0]
    pvec = sub.model.pvec(params)
    res = {}
    if sub.n_elastic > 2:
        M, K = batch_matrices(sub, th, pvec)
        return _sigma_numbers(sub, M, K, scaled)
    f = sigma_function(sub).map(n, "serial")
    P = np.repeat(pvec[:, None], n, axis=1)
    out = f.call({"theta": th.T, "p": P})
    for key, val in out.items():
        arr = np.array(val)
        res[key] = arr.T if key.startswith("sigma") else arr.reshape(n)
    for name in ("sigma", "sigma_scaled"):
        e = _closed_form_errors(res[name], sub)
        res[name + "_error"] = e["error"]
        res[name.replace("sigma", "ratio") + "_error"] = e["ratio_error"]
    return res


def modal_coupling(
    sub: Subsystem, config: Config, params: Parameters | None = None
) -> dict[str, np.ndarray]:
    """Per-mode controllability measures at one configuration.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict with
        ``reaction`` (m, nj): ``M12 phi_i`` for each clamped mode ``phi_i``
        (mass-normalised, largest-magnitude entry positive) -- the reaction
        of the vibrating mode on the actuated joints [kg^1/2 m]; zero
        exactly when mode ``i`` is uncontrollable (docs/model.md).
        ``participation`` (m,): ``rho_i = (M12 phi_i)^T M11^-1 (M12 phi_i)``,
        the joint-effective modal mass fraction of mode ``i``: dimensionless,
        sign-free (any number of joints), in [0, 1), zero exactly where mode
        ``i`` is uncontrollable.

    Raises
    ------
    ConfigurationError
        If the configuration or the plane is invalid.
    ParameterError
        If an angle or a parameter is invalid.
    """
    mats = sub.linear_blocks(config, params)
    phi = sub.modes(config, params).clamped_shapes
    r = (mats["M12"] @ phi).T  # (m, nj)
    M11inv = np.linalg.inv(mats["M11"])
    rho = np.einsum("ij,jk,ik->i", r, M11inv, r)
    return {"reaction": r, "participation": rho}
