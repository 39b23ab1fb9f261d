"""State estimation on the design plant: the Kalman filter, LQG, observability.

The design plant of :mod:`flexmodel.control.plant` (``x = [q; q'; u]``, ``x' = A x +
B v``) is measured by a set of sensors, given here as generic output matrices::

    x' = A x + B v + w,      E[w(t) w(s)^T] = W delta(t - s)
    y  = C x + D v + n,      E[n(t) n(s)^T] = V delta(t - s)

(sensor specifications such as ``coord:theta1`` or a root strain become ``C`` and
``D`` elsewhere: an acceleration ``Ca q''`` is ``Ca`` times the ``q''`` rows of
``(A, B)``).  ``W`` and ``V`` are spectral densities (a white noise of variance
``sd^2`` per sample of period ``T`` is a density ``sd^2 T``: :func:`measurement_psd`).

Process noise (:func:`process_noise`): a white torque on every joint of the
subsystem, ``tau_w`` of density :data:`TORQUE_PSD` [(N m)^2 s], which enters
``q''`` through ``M^-1 L`` (the unmodelled friction, cogging and servo ripple
of the drives), plus a small white noise on every state of density
:data:`STATE_PSD` [SI^2/s] (the linearisation and truncation errors; it also
keeps the pair ``(A, W^1/2)`` controllable, which the stabilising Riccati
solution needs at the rigid joint's and the command's poles at 0).

:func:`kalman` is the steady-state filter ``x_hat' = A x_hat + B v + L (y - C x_hat
- D v)``, ``L = S C^T V^-1`` with ``S`` the stabilising solution of the filter
Riccati equation ``A S + S A^T - S C^T V^-1 C S + W = 0`` (the error
covariance), solved as the LQR of the dual pair ``(A^T, C^T)`` by
:func:`flexmodel.control.lq.lqr`.  It refuses a sensor set that leaves a
mode with ``Re >= 0`` unobservable (:class:`NotDetectableError`, the dual
PBH test).  :func:`lqg` joins the filter to an LQR gain; its closed loop
(:func:`lqg_closed_loop`) has, by the separation principle, the poles of
``A - B K`` and of ``A - L C``.  The sampled filter and its gains scheduled
on the configuration are in :mod:`flexmodel.control.filter_schedule`.

Near an observability line a flexible mode is nearly invisible to the sensors:
its modal observability (:func:`modal_observability`, ``||C v|| / (||C|| ||v||)``
for its right eigenvector ``v``) goes to 0 and the error covariance of its
estimate grows without bound: for a mode whose own damping is small against
what the filter adds, like ``1 / measure`` (the scalar filter Riccati
equation of a weakly observed oscillator, ``S ~ sqrt(q r) / |c|`` for noise
densities ``q``, ``r`` and output ``c``).  On FLEBOT II's horizontal subsystem
with the hub encoder and tachometer only (1e-4 rad and 1e-3 rad/s per 1 ms
sample, the default process noise), near the mode-1 line by point A,
the error variance of the mode-1 amplitude times the measure stays at
1.48e-9 kg m^2 from 1e-1 to 1e-4 rad from the line.
:func:`mode_error_variance` measures it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from flexmodel.control.lq import (
    STABILIZABILITY_TOL,
    LQResult,
    NotStabilizableError,
    lqr,
    lyapunov,
    uncontrollable_eigenvalues,
)
from flexmodel.core.errors import ConfigurationError, FlexmodelError, NumericalError
from flexmodel.core.model import Config, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_scalar

__all__ = [
    "TORQUE_PSD",
    "STATE_PSD",
    "NotDetectableError",
    "KalmanResult",
    "LQGResult",
    "measurement_psd",
    "process_noise",
    "kalman",
    "error_covariance",
    "lqg",
    "lqg_closed_loop",
    "modal_observability",
    "mode_error_variance",
]

#: Default density of the white torque on each joint [(N m)^2 s].
TORQUE_PSD = 1e-2
#: Default density of the white noise on every design state [SI unit^2 / s].
STATE_PSD = 1e-8


class NotDetectableError(FlexmodelError):
    """The sensors do not see a mode with ``Re >= 0``: no filter converges.

    Parameters
    ----------
    message : str
        What was not detectable.
    poles : ndarray
        The unobservable eigenvalues on or right of the imaginary axis.
    measure : float
        Their modal observability [-].
    """

    def __init__(self, message: str, poles: np.ndarray, measure: float) -> None:
        super().__init__(message)
        self.poles = poles
        self.measure = measure


@dataclass(frozen=True)
class KalmanResult:
    """A steady-state Kalman filter.

    Parameters
    ----------
    L : ndarray (n, ny)
        The filter gain.
    S : ndarray (n, n)
        The steady-state error covariance ``E[(x - x_hat)(x - x_hat)^T]`` [SI^2].
    poles : ndarray
        The filter's poles, the eigenvalues of ``A - L C`` [rad/s].
    iterations : int
        Newton-Kleinman iterations of the dual LQR.
    """

    L: np.ndarray
    S: np.ndarray
    poles: np.ndarray
    iterations: int


@dataclass(frozen=True)
class LQGResult:
    """An LQR gain and a Kalman filter on the same plant.

    Parameters
    ----------
    regulator : LQResult
        The LQR ``v = -K x_hat``.
    filter : KalmanResult
        The filter.
    poles : ndarray
        The eigenvalues of the 2n closed loop of :func:`lqg_closed_loop` [rad/s].
    """

    regulator: LQResult
    filter: KalmanResult
    poles: np.ndarray


def measurement_psd(sd: Any, period: float) -> np.ndarray:
    """Density ``V = diag(sd^2) T`` of sampled white noise of standard deviations ``sd``.

    Parameters
    ----------
    sd : array_like (ny,)
        Standard deviation of each sensor's noise per sample [its unit].
    period : float
        Sample period [s], > 0.

    Returns
    -------
    ndarray (ny, ny)
        The density [unit^2 s].

    Raises
    ------
    ConfigurationError
        If a standard deviation is not positive or the period is not positive.
    """
    T = check_scalar(period, "sample period", "s", low=0.0, low_open=True)
    s = np.atleast_1d(np.asarray(sd, dtype=float))
    if s.ndim != 1 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ConfigurationError(f"noise standard deviations must be > 0, got {s.tolist()}")
    return np.diag(s**2 * T)


def process_noise(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    torque_psd: float = TORQUE_PSD,
    state_psd: float = STATE_PSD,
) -> np.ndarray:
    """Density ``W`` of the process noise on the design plant of ``sub`` at ``config``.

    ``W = G diag(torque_psd) G^T + state_psd I``, ``G = [0; M^-1 L; 0]`` (a white
    torque on each joint entering ``q''``).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    torque_psd : float, optional
        Density of the joint torque noise [(N m)^2 s], >= 0.
    state_psd : float, optional
        Density of the noise on every state [SI^2/s], >= 0.

    Returns
    -------
    ndarray (n, n)
        ``W``.

    Raises
    ------
    ConfigurationError
        If a density is negative.
    """
    tp = check_scalar(torque_psd, "torque noise density", "(N m)^2 s", low=0.0)
    sp = check_scalar(state_psd, "state noise density", "SI^2/s", low=0.0)
    theta, p = sub.arguments(config, params)
    M = np.array(sub.M(theta, p))
    nq, nj = M.shape[0], sub.n_joints
    G = np.zeros((2 * nq + nj, nj))
    G[nq : 2 * nq] = np.linalg.solve(M, np.asarray(sub.L, dtype=float))
    return np.asarray(tp * G @ G.T + sp * np.eye(2 * nq + nj))


def _check_detectable(A: np.ndarray, C: np.ndarray) -> None:
    poles, c = uncontrollable_eigenvalues(A.T, C.T)
    if len(poles):
        pairs = ", ".join(f"{z.real:+.3g}{z.imag:+.6g}j" for z in poles if z.imag >= 0)
        raise NotDetectableError(
            f"the sensors do not detect the design plant: eigenvalue(s) {pairs} rad/s are "
            f"unobservable (modal observability {c:.2e} < {STABILIZABILITY_TOL:g})",
            poles,
            c,
        )


def _as_2d(X: Any, name: str, shape: tuple[int, int]) -> np.ndarray:
    a = np.atleast_2d(np.asarray(X, dtype=float))
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ConfigurationError(f"{name} must be a finite {shape[0]} x {shape[1]} array")
    return a


def kalman(A: np.ndarray, C: np.ndarray, W: np.ndarray, V: np.ndarray) -> KalmanResult:
    """The steady-state Kalman filter of ``x' = A x + w``, ``y = C x + n``.

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    C : ndarray (ny, n)
        Output matrix.
    W : ndarray (n, n)
        Process noise density (symmetric, >= 0) [SI^2/s].
    V : ndarray (ny, ny)
        Measurement noise density (symmetric, > 0) [unit^2 s].

    Returns
    -------
    KalmanResult
        The gain ``L``, the error covariance ``S`` and the filter's poles.

    Raises
    ------
    ConfigurationError
        If a matrix has the wrong shape or ``V`` is not positive definite.
    NotDetectableError
        If a mode with ``Re >= 0`` is unobservable.
    NumericalError
        If the Riccati iteration fails.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    C = _as_2d(C, "C", (np.atleast_2d(C).shape[0], n))
    ny = C.shape[0]
    W = _as_2d(W, "W", (n, n))
    V = _as_2d(V, "V", (ny, ny))
    if np.any(np.linalg.eigvalsh((V + V.T) / 2) <= 0):
        raise ConfigurationError("the measurement noise density V must be positive definite")
    _check_detectable(A, C)
    try:
        dual = lqr(A.T, C.T, (W + W.T) / 2, (V + V.T) / 2)
    except NotStabilizableError as exc:
        raise NotDetectableError(str(exc), exc.poles, exc.measure) from None
    L = dual.K.T
    return KalmanResult(L, dual.P, np.linalg.eigvals(A - L @ C), dual.iterations)


def error_covariance(
    A: np.ndarray, C: np.ndarray, L: np.ndarray, W: np.ndarray, V: np.ndarray
) -> np.ndarray:
    """Stationary error covariance of the observer of gain ``L`` (any stabilising gain).

    ``(A - L C) S + S (A - L C)^T + W + L V L^T = 0``.

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    C : ndarray (ny, n)
        Output matrix.
    L : ndarray (n, ny)
        Observer gain.
    W : ndarray (n, n)
        Process noise density [SI^2/s].
    V : ndarray (ny, ny)
        Measurement noise density [unit^2 s].

    Returns
    -------
    ndarray (n, n)
        ``S`` [SI^2].

    Raises
    ------
    NumericalError
        If ``A - L C`` is not stable.
    """
    Ao = A - L @ C
    if not np.all(np.linalg.eigvals(Ao).real < 0):
        raise NumericalError("the observer A - L C is not stable: no stationary covariance")
    return lyapunov(Ao.T, W + L @ V @ L.T)


def lqg_closed_loop(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, K: np.ndarray, L: np.ndarray
) -> np.ndarray:
    """The 2n closed loop of plant and filter on ``(x, x_hat)``, ``v = -K x_hat``.

    ``x' = A x - B K x_hat``, ``x_hat' = L C x + (A - B K - L C) x_hat`` (the
    feedthrough ``D v`` is known to the filter and cancels).

    Parameters
    ----------
    A, B, C, D : ndarray
        The plant (n, n), (n, m), (ny, n), (ny, m).
    K : ndarray (m, n)
        The regulator gain.
    L : ndarray (n, ny)
        The filter gain.

    Returns
    -------
    ndarray (2n, 2n)
        The closed-loop matrix.
    """
    del D  # y - C x_hat - D v: the filter subtracts the known feedthrough
    return np.block([[A, -B @ K], [L @ C, A - B @ K - L @ C]])


def lqg(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    W: np.ndarray,
    V: np.ndarray,
) -> LQGResult:
    """LQG: the LQR ``(Q, R)`` acting on the estimate of the Kalman filter ``(W, V)``.

    Parameters
    ----------
    A, B : ndarray
        The plant, (n, n) and (n, m).
    C, D : ndarray
        The sensors, (ny, n) and (ny, m).
    Q, R : ndarray
        The LQ weights (n, n) and (m, m).
    W, V : ndarray
        The noise densities (n, n) [SI^2/s] and (ny, ny) [unit^2 s].

    Returns
    -------
    LQGResult
        The regulator, the filter and the 2n closed-loop poles.

    Raises
    ------
    NotStabilizableError
        If the plant is not stabilisable.
    NotDetectableError
        If the sensors do not detect it.
    """
    reg = lqr(A, B, Q, R)
    filt = kalman(A, C, W, V)
    loop = lqg_closed_loop(A, B, C, D, reg.K, filt.L)
    return LQGResult(reg, filt, np.linalg.eigvals(loop))


def modal_observability(A: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every eigenvalue of ``A`` and its modal observability ``||C v|| / (||C|| ||v||)``.

    The dual of the PBH measure of :func:`flexmodel.control.lq.stabilizability_measure`
    (``v`` the right eigenvector; 0 exactly when the mode is unobservable).

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix.
    C : ndarray (ny, n)
        Output matrix.

    Returns
    -------
    eigenvalues : ndarray (n,)
        Sorted by ``|Im|`` then ``Re`` [rad/s].
    measure : ndarray (n,)
        Their modal observability [-].
    """
    lam, Vr = np.linalg.eig(A)
    order = np.lexsort((lam.real, np.abs(lam.imag)))
    lam, Vr = lam[order], Vr[:, order]
    nc = np.linalg.norm(C)
    meas = np.linalg.norm(C @ Vr, axis=0) / (np.linalg.norm(Vr, axis=0) * nc)
    return lam, meas


def mode_error_variance(S: np.ndarray, sub: Subsystem, config: Config,
                        params: Parameters | None = None) -> np.ndarray:  # fmt: skip
    """Error variance of each clamped mode's amplitude estimate, ``psi_i^T M22 S_ee M22 psi_i``.

    The amplitude is ``eta_i = psi_i^T M22 e`` (:meth:`Subsystem.modal_amplitudes`),
    ``S_ee`` the elastic block of the error covariance ``S``.

    Parameters
    ----------
    S : ndarray (n, n)
        Error covariance on the design state [SI^2].
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    ndarray (m,)
        The variances [kg m^2].
    """
    theta, p = sub.arguments(config, params)
    b = sub.blocks(theta, p)
    M22, K22 = np.array(b["M22"]), np.array(b["K22"])
    _, psi = scipy.linalg.eigh(K22, M22)
    nj, m = sub.n_joints, sub.n_elastic
    See = S[nj : nj + m, nj : nj + m]
    T = psi.T @ M22
    return np.asarray(np.diag(T @ See @ T.T))
