"""The analysis of a simulated run: residual modal amplitudes and the matrix pencil.

:func:`residual_modal_amplitudes` projects the end state of a run on the clamped
modes; :func:`matrix_pencil` identifies the frequencies and damping of a sampled
signal (a free decay).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.params import Parameters

if TYPE_CHECKING:
    from flexmodel.dynamics.nonlinear import SimulationResult

__all__ = [
    "residual_modal_amplitudes",
    "matrix_pencil",
]


def residual_modal_amplitudes(
    result: SimulationResult, subsystem: str, params: Parameters | None = None
) -> dict[str, float]:
    """Amplitude of each clamped mode of ``subsystem`` at the end of the run [m (mass-normalised)].

    The deflection from the gravity deflection at the final configuration is
    projected on the clamped modes there, ``eta = Phi^T M22 (e - e0)``; the
    amplitude of mode ``i`` is ``sqrt(eta_i^2 + (eta_i' / omega_i)^2)``
    (sqrt(kg) m: the mass-normalised modal coordinate).

    Parameters
    ----------
    result : SimulationResult
        A run.
    subsystem : str
        The subsystem whose clamped modes are measured.
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict of str to float
        ``{"mode i": amplitude}`` [sqrt(kg) m].
    """
    model = result.model
    sub = model.subsystem(subsystem)
    nj = len(model.joints)
    p = model.pvec(params)
    qf, qdf = result.q[-1], result.qd[-1]
    th = qf[:nj]
    idx = [model.coordinates.index(c) for c in sub.coordinates[sub.n_joints :]]
    e = qf[idx] - np.array(sub.e0(th, p)).ravel()
    amp = sub.modal_amplitudes(th, e, qdf[idx], params)
    return {f"mode {i + 1}": float(a) for i, a in enumerate(amp)}


def matrix_pencil(y: np.ndarray, dt: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [rad/s] and damping ratios of a sum of damped sinusoids (matrix pencil).

    Hua and Sarkar (1990): Hankel matrix of ``y`` (samples ``dt`` apart),
    truncated SVD of rank ``2 order``, the poles ``z = exp(s dt)`` as the
    eigenvalues of the pencil of its shifted bases; returns the ``order``
    conjugate pairs with positive imaginary part, ascending in frequency.

    Parameters
    ----------
    y : ndarray
        The samples.
    dt : float
        Their spacing [s].
    order : int
        The number of damped sinusoids.

    Returns
    -------
    omega : ndarray
        Natural frequencies [rad/s].
    zeta : ndarray
        Damping ratios [-].

    Raises
    ------
    ConfigurationError
        If there are fewer than ``8 order`` samples.
    """
    y = np.asarray(y, float)
    N = len(y)
    L = N // 2
    if N < 8 * order:
        raise ConfigurationError(f"need at least {8 * order} samples, got {N}")
    H = scipy.linalg.hankel(y[: N - L], y[N - L - 1 :])
    U, S, Vt = np.linalg.svd(H, full_matrices=False)
    r = 2 * order
    V = Vt[:r].T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    s = np.log(z.astype(complex)) / dt
    s = s[s.imag > 0]
    s = s[np.argsort(s.imag)]
    w = np.abs(s)
    return w, -s.real / w
