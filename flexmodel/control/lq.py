"""The unrestricted LQ optimum on the design plant, its weights and the stabilisability test.

The cost is ``J = int x^T Q x + v^T R v dt`` on the design plant of
:mod:`flexmodel.control.plant`, averaged over ``x(0)`` with covariance
``X0 = I``: ``J = trace(P X0)``.  :func:`~flexmodel.control.weights.default_weights`
gives ``Q`` and ``R`` by Bryson's rule.

:func:`lqr` is the unrestricted optimum ``v = -K x``, by Newton-Kleinman
iterations started from the Hamiltonian's stabilising gain.  Their Lyapunov
equations (:func:`lyapunov`) are solved by a CasADi Function in Kronecker form
up to :data:`KRONECKER_MAX` states (FLEBOT II: 7 and 10) and by a Schur-based
Bartels-Stewart solve beyond (the Kronecker system is n^2 x n^2: O(n^6)).

It refuses a configuration where the plant is not stabilisable
(:func:`check_stabilizable`): on a singular line the lost mode's pair sits on
the imaginary axis whatever the gain.  A modal controllability (PBH)
``||w^H B|| / (||w|| ||B||)`` below :data:`STABILIZABILITY_TOL` at an
eigenvalue with ``Re >= 0`` (to rounding) raises :class:`NotStabilizableError`
instead of returning a wrong gain (SciPy's Riccati solver returns one silently
there).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np
import scipy.linalg

# (re-exported: their home was this module before the scales came from the model)
from flexmodel.control.weights import BRYSON_MAX, Weights, default_weights
from flexmodel.core.errors import FlexmodelError, NumericalError

__all__ = [
    "KRONECKER_MAX",
    "STABILIZABILITY_TOL",
    "AXIS_TOL",
    "BRYSON_MAX",
    "NotStabilizableError",
    "Weights",
    "default_weights",
    "lyapunov_function",
    "lyapunov",
    "stabilizability_measure",
    "check_stabilizable",
    "uncontrollable_eigenvalues",
    "joint_pi_gain",
    "LQResult",
    "lqr",
    "riccati_residual",
]

#: Largest number of states for which Lyapunov equations are solved in
#: Kronecker form (differentiable CasADi); larger ones use Bartels-Stewart.
KRONECKER_MAX = 12

#: The plant is not stabilisable when an eigenvalue with non-negative real
#: part (to rounding) has modal controllability ||w^H B|| / (||w|| ||B||)
#: below this (w its left eigenvector).  For FLEBOT II at point A the measure
#: grows like 0.011 |d| at a distance d [rad] from the line, and the optimal
#: cost like 3.6e3 / |d|: the band declared not stabilisable is |d| < ~1e-5
#: rad (cost > 3.6e8), where Newton-Kleinman stops converging in double
#: precision.
STABILIZABILITY_TOL = 1e-7
#: Eigenvalues with Re > -this * |lam| count as on the imaginary axis.
AXIS_TOL = 1e-9


class NotStabilizableError(FlexmodelError):
    """No gain stabilises the design plant (a mode is uncontrollable).

    Parameters
    ----------
    message : str
        What was not stabilisable, and where.
    poles : ndarray
        The eigenvalues on the imaginary axis that no gain can move.
    measure : float
        Their modal controllability (below :data:`STABILIZABILITY_TOL`).
    """

    def __init__(self, message: str, poles: np.ndarray, measure: float) -> None:
        super().__init__(message)
        self.poles = poles
        self.measure = measure


@cache
def lyapunov_function(n: int) -> ca.Function:
    """CasADi Function (Ac, W) -> P with Ac^T P + P Ac + W = 0 (Kronecker form).

    Symbolic in ``Ac`` and ``W`` (n x n), so that the structured design of
    :mod:`flexmodel.control.structured_law` differentiates through it.

    Parameters
    ----------
    n : int
        The size of ``Ac``.

    Returns
    -------
    casadi.Function
        ``(Ac, W) -> P``.
    """
    Ac, W = ca.MX.sym("Ac", n, n), ca.MX.sym("W", n, n)
    I = ca.MX.eye(n)
    # vec(Ac^T P + P Ac) = (I kron Ac^T + Ac^T kron I) vec(P), column-major vec
    Lop = ca.kron(I, Ac.T) + ca.kron(Ac.T, I)
    vecP = ca.solve(Lop, -ca.vec(W), "lapacklu", {})
    P = ca.reshape(vecP, n, n)
    return ca.Function("lyapunov", [Ac, W], [(P + P.T) / 2], ["Ac", "W"], ["P"])


def lyapunov(Ac: np.ndarray, W: np.ndarray, refine: int = 2) -> np.ndarray:
    """Solve ``Ac^T P + P Ac + W = 0``.

    CasADi in Kronecker form up to :data:`KRONECKER_MAX` states, else the
    Schur-based Bartels-Stewart method (``scipy.linalg.solve_continuous_lyapunov``:
    O(n^3) instead of O(n^6)).  ``refine`` steps of iterative refinement: the
    residual of the current solution is fed back as the right-hand side of a
    correction (the same linear operator), which recovers digits lost to the
    conditioning near a singular line (costs of 1e8 and more).

    Parameters
    ----------
    Ac : ndarray (n, n)
        A stable matrix.
    W : ndarray (n, n)
        The right-hand side.
    refine : int, optional
        Steps of iterative refinement (default 2).

    Returns
    -------
    ndarray (n, n)
        ``P``.
    """
    n = Ac.shape[0]
    if n <= KRONECKER_MAX:
        f = lyapunov_function(n)

        def solve(rhs: np.ndarray) -> np.ndarray:
            return np.array(f(Ac, rhs))
    else:

        def solve(rhs: np.ndarray) -> np.ndarray:
            return np.asarray(scipy.linalg.solve_continuous_lyapunov(Ac.T, -rhs))

    P = solve(W)
    for _ in range(refine):
        resid = Ac.T @ P + P @ Ac + W
        P = P + solve(resid)
    return (P + P.T) / 2


def stabilizability_measure(A: np.ndarray, B: np.ndarray) -> tuple[float, np.ndarray]:
    """Smallest modal controllability over the eigenvalues with Re >= 0 (to rounding).

    For each eigenvalue ``lam`` of ``A`` with ``Re lam >= -AXIS_TOL max(|lam|, 1)``
    and left eigenvector ``w``: ``c = ||w^H B|| / (||w|| ||B||)`` (scale-free,
    in [0, 1]; 0 exactly when ``lam`` is uncontrollable, the PBH test).
    Returns (min c, that eigenvalue and its conjugate); ``(inf, [])`` when
    every eigenvalue is stable.

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    B : ndarray (n, m)
        Input matrix.

    Returns
    -------
    measure : float
        The smallest modal controllability [-] (``inf`` when every eigenvalue is stable).
    poles : ndarray
        The eigenvalue that attains it and its conjugate.
    """
    lam, wl = scipy.linalg.eig(A, left=True, right=False)
    nb = np.linalg.norm(B)
    worst, at = math.inf, np.array([])
    for k, lv in enumerate(lam):
        if lv.real < -AXIS_TOL * max(abs(lv), 1.0):
            continue
        w = wl[:, k]
        c = float(np.linalg.norm(np.conj(w) @ B) / (np.linalg.norm(w) * nb))
        if c < worst:
            worst, at = c, np.array([lv, np.conj(lv)])
    return worst, at


def uncontrollable_eigenvalues(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, float]:
    """Every eigenvalue with ``Re >= 0`` (to rounding) that no gain can move.

    The eigenvalues of :func:`stabilizability_measure` whose modal
    controllability is below :data:`STABILIZABILITY_TOL`, each pair once
    with both members, sorted by ``|Im|``; and the smallest modal
    controllability over all of them (``inf`` when every eigenvalue is stable).

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    B : ndarray (n, k)
        Input matrix.

    Returns
    -------
    poles : ndarray of complex
        The uncontrollable eigenvalues (empty when the pair is stabilisable).
    measure : float
        The smallest modal controllability [-].
    """
    lam, wl = scipy.linalg.eig(A, left=True, right=False)
    nb = np.linalg.norm(B)
    worst = math.inf
    found: list[complex] = []
    for k, lv in enumerate(lam):
        if lv.real < -AXIS_TOL * max(abs(lv), 1.0):
            continue
        w = wl[:, k]
        c = float(np.linalg.norm(np.conj(w) @ B) / (np.linalg.norm(w) * nb))
        worst = min(worst, c)
        if c < STABILIZABILITY_TOL and lv.imag >= 0:
            found.append(complex(lv))
    found.sort(key=lambda z: abs(z.imag))
    out = [z for lv in found for z in ((lv, lv.conjugate()) if lv.imag > 0 else (lv,))]
    return np.array(out, dtype=complex), worst


def check_stabilizable(A: np.ndarray, B: np.ndarray) -> None:
    """Raise NotStabilizableError if an eigenvalue on the axis is uncontrollable.

    The error's ``poles`` are every such eigenvalue (:func:`uncontrollable_eigenvalues`).

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    B : ndarray (n, m)
        Input matrix.

    Raises
    ------
    NotStabilizableError
        If the measure is below :data:`STABILIZABILITY_TOL`.
    """
    poles, c = uncontrollable_eigenvalues(A, B)
    if len(poles):
        pairs = ", ".join(f"+-{abs(z.imag):.6g}j" for z in poles if z.imag >= 0)
        what = "the pair" if len(poles) <= 2 else "the pairs"
        raise NotStabilizableError(
            f"the design plant is not stabilisable: {what} {pairs} rad/s "
            f"{'is' if len(poles) <= 2 else 'are'} uncontrollable (modal controllability "
            f"{c:.2e} < {STABILIZABILITY_TOL:g})",
            poles,
            c,
        )


def _hamiltonian_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Gain from the stable invariant subspace of the Hamiltonian (eigenvectors)."""
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    lam, V = np.linalg.eig(H)
    stable = np.argsort(lam.real)[:n]
    X1, X2 = V[:n, stable], V[n:, stable]
    P = np.real(X2 @ np.linalg.inv(X1))
    return np.linalg.solve(R, B.T @ (P + P.T) / 2)


def _initial_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """A stabilising gain to start Newton-Kleinman.

    The gain from the Hamiltonian's stable invariant subspace (near-optimal:
    Newton-Kleinman then converges quadratically), else a small joint PI.
    """
    try:
        K = _hamiltonian_gain(A, B, Q, R)
        if np.all(np.isfinite(K)) and np.all(np.linalg.eigvals(A - B @ K).real < 0):
            return K
    except np.linalg.LinAlgError:
        pass
    nj = B.shape[1]
    m = (A.shape[0] - nj) // 2 - nj
    return joint_pi_gain(A, B, nj, m)[2]


def joint_pi_gain(
    A: np.ndarray, B: np.ndarray, nj: int, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A small stabilising diagonal joint PI gain, no elastic feedback.

    Gains ``Fit = 0.5 s`` and ``Fpt = 1.0 s`` on every joint for the first
    scale ``s`` in 1, 0.3, 0.1, 0.03, 0.01 whose loop ``A - B K`` is stable
    (the start of Newton-Kleinman where the Hamiltonian's gain fails, and of
    the structured design of :mod:`flexmodel.control.structured_law`).

    Parameters
    ----------
    A, B : ndarray
        The design plant, (n, n) and (n, nj), on ``x = [theta; e; theta'; e'; u]``.
    nj, m : int
        Numbers of joints and of elastic coordinates (``n = 2 (nj + m) + nj``).

    Returns
    -------
    fit, fpt : ndarray
        The diagonal gains (nj,) on the joint angles [1/s^2] and on the joint
        rates [1/s] (command rate per angle, per rate).
    K : ndarray
        The gain (nj, n) of ``v = -K x``: ``[diag(fit), 0, diag(fpt), 0, 0]``.

    Raises
    ------
    NumericalError
        If no scale gives a stable loop.
    """
    n = A.shape[0]
    for scale in (1.0, 0.3, 0.1, 0.03, 0.01):
        fit = np.full(nj, 0.5 * scale)
        fpt = np.full(nj, 1.0 * scale)
        K = np.zeros((nj, n))
        K[:, :nj] = np.diag(fit)
        K[:, nj + m : 2 * nj + m] = np.diag(fpt)
        if np.all(np.linalg.eigvals(A - B @ K).real < 0):
            return fit, fpt, K
    raise NumericalError("no stabilising joint PI gain found to start the structured design")


@dataclass(frozen=True)
class LQResult:
    """A gain ``v = -K x`` on the design plant and what it achieves.

    Parameters
    ----------
    K : ndarray (nj, n)
        The gain.
    P : ndarray (n, n)
        The Riccati solution.
    cost : float
        ``trace(P)``: the cost for ``x(0)`` with covariance ``I``.
    poles : ndarray
        The closed-loop poles [rad/s].
    iterations : int
        Newton-Kleinman iterations.
    """

    K: np.ndarray  # (nj, n)
    P: np.ndarray  # cost matrix, J = trace(P X0)
    cost: float  # trace(P) (X0 = I)
    poles: np.ndarray  # eigenvalues of A - B K
    iterations: int


def _stable_result(
    A: np.ndarray, B: np.ndarray, K: np.ndarray, P: np.ndarray, it: int, why: str
) -> LQResult:
    """The LQResult of gain ``K``, or NotStabilizableError (``why``) if ``A - B K`` is not stable."""
    poles = np.linalg.eigvals(A - B @ K)
    if not np.all(poles.real < 0):
        raise NotStabilizableError(why, poles[poles.real >= 0], stabilizability_measure(A, B)[0])
    return LQResult(K, P, float(np.trace(P)), poles, it)


def lqr(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    tol: float = 1e-13,
    max_iter: int = 200,
) -> LQResult:
    """Unrestricted LQR by Newton-Kleinman (CasADi Lyapunov solves).

    Up to :data:`KRONECKER_MAX` states: Newton-Kleinman from the Hamiltonian's
    gain to convergence.  Beyond (finely segmented links, whose top lumped
    modes have almost no joint authority and sit 1e-6 from the imaginary
    axis at the optimum, which makes each Lyapunov equation too
    ill-conditioned for a full iteration in double precision): the Riccati
    solution from the ordered Schur form of the Hamiltonian (Laub), then
    Newton-Kleinman steps kept only while they lower the Riccati residual
    and keep the loop stable.

    Parameters
    ----------
    A : ndarray (n, n)
        The design plant's state matrix.
    B : ndarray (n, nj)
        Its input matrix.
    Q : ndarray (n, n)
        The state weight.
    R : ndarray (nj, nj)
        The input weight.
    tol : float, optional
        Relative change of ``P`` that stops Newton-Kleinman.
    max_iter : int, optional
        Iterations at most.

    Returns
    -------
    LQResult
        The gain, the Riccati solution, the cost and the closed-loop poles.

    Raises
    ------
    NotStabilizableError
        If the PBH test fails (see :data:`STABILIZABILITY_TOL`).
    NumericalError
        If no stabilising solution with a small Riccati residual is found.
    """
    check_stabilizable(A, B)
    if A.shape[0] > KRONECKER_MAX:
        return _lqr_schur(A, B, Q, R)
    Rinv = np.linalg.inv(R)
    K = _initial_gain(A, B, Q, R)
    P_old = None
    last = math.inf
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is returned)
        Ac = A - B @ K
        P = lyapunov(Ac, Q + K.T @ R @ K)
        K = Rinv @ B.T @ P
        if P_old is not None:
            change = np.abs(P - P_old).max() / np.abs(P).max()
            # quadratic convergence down to rounding: stop at tol or on stagnation
            if change <= tol or (change < 1e-9 and change >= last):
                break
            last = change
        P_old = P
    else:
        raise NumericalError(f"Newton-Kleinman did not converge in {max_iter} iterations")
    return _stable_result(
        A, B, K, P, it,
        "Newton-Kleinman ended with an unstable closed loop (the plant is at the "
        "limit of stabilisability)",
    )  # fmt: skip


def riccati_residual(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, P: np.ndarray
) -> float:
    """||A^T P + P A - P B R^-1 B^T P + Q|| / (||Q|| + 2 ||A|| ||P|| + ||P B R^-1 B^T P||).

    Parameters
    ----------
    A : ndarray (n, n)
        The design plant's state matrix.
    B : ndarray (n, nj)
        Its input matrix.
    Q : ndarray (n, n)
        The state weight.
    R : ndarray (nj, nj)
        The input weight.
    P : ndarray (n, n)
        A Riccati solution.

    Returns
    -------
    float
        The scale-free residual [-].
    """
    G = B @ np.linalg.solve(R, B.T)
    res = A.T @ P + P @ A - P @ G @ P + Q
    scale = (
        np.linalg.norm(Q) + 2 * np.linalg.norm(A) * np.linalg.norm(P) + np.linalg.norm(P @ G @ P)
    )
    return float(np.linalg.norm(res) / scale)


def _symplectic_scaling(H: np.ndarray) -> np.ndarray:
    """Powers of two ``d`` such that ``x = diag(d) x~`` balances the Hamiltonian.

    The balancing of ``|H|`` (off-diagonal) by ``scipy.linalg.matrix_balance``,
    made symplectic as in Benner (1997): ``diag(d, 1/d)`` with
    ``d_i = sqrt(s_i / s_(n+i))``, rounded to powers of two.
    """
    n = H.shape[0] // 2
    Mabs = np.abs(H)
    np.fill_diagonal(Mabs, 0.0)
    _, (sca, _) = scipy.linalg.matrix_balance(Mabs, separate=True, permute=False)
    lg = np.log2(sca)
    return 2.0 ** np.round((lg[:n] - lg[n:]) / 2)


def _lqr_schur(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> LQResult:
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    d = _symplectic_scaling(np.block([[A, -G], [-Q, -A.T]]))
    # the problem in x = diag(d) x~: A~ = D^-1 A D, G~ = D^-1 G D^-1, Q~ = D Q D
    As = A * d[None, :] / d[:, None]
    Gs = G / d[:, None] / d[None, :]
    Qs = Q * d[:, None] * d[None, :]
    T, Z, sdim = scipy.linalg.schur(np.block([[As, -Gs], [-Qs, -As.T]]), sort="lhp")
    if sdim != n:
        raise NumericalError(
            f"the Hamiltonian has {sdim} stable eigenvalues, expected {n} (no stabilising "
            "Riccati solution)"
        )
    Ps = np.linalg.solve(Z[:n, :n].T, Z[n:, :n].T).T
    P = (Ps + Ps.T) / 2 / d[:, None] / d[None, :]  # P = D^-1 P~ D^-1
    K = np.linalg.solve(R, B.T @ P)
    best = (riccati_residual(A, B, Q, R, P), P, K)
    it = 0
    for it in range(1, 6):  # noqa: B007 (the count is returned)
        Kc = best[2]
        with warnings.catch_warnings():  # ill-conditioned by design; guarded by the residual
            warnings.simplefilter("ignore", RuntimeWarning)
            Pn = lyapunov(A - B @ Kc, Q + Kc.T @ R @ Kc)
        Kn = np.linalg.solve(R, B.T @ Pn)
        r = riccati_residual(A, B, Q, R, Pn)
        if not (r < best[0] and np.all(np.linalg.eigvals(A - B @ Kn).real < 0)):
            break
        best = (r, Pn, Kn)
    r, P, K = best
    if r > 1e-8:
        raise NumericalError(f"LQR: relative Riccati residual {r:.2e} > 1e-8")
    return _stable_result(
        A, B, K, P, it,
        "the Riccati solution does not stabilise the loop (the plant is at the limit "
        "of stabilisability)",
    )  # fmt: skip
