"""Batched maps over configurations: singular values and closed-loop poles.

Every function takes ``theta2``, ``theta3`` as arrays of equal shape in
radians and evaluates the whole batch at once (mapped CasADi Functions and
batched numpy linear algebra, no Python loop over points).

Closed-loop poles of the unrestricted LQR need no Riccati solve: they are the
stable eigenvalues of the Hamiltonian ``H = [[A, -B R^-1 B^T], [-Q, -A^T]]``,
and the top halves of their eigenvectors are the closed-loop eigenvectors,
which :func:`closed_loop_real_parts` uses to tell the vibration modes apart
(the energy score of :func:`flexmodel.control.closed_loop_modes`).
"""

from __future__ import annotations

import numpy as np

from .control import (
    AXIS_TOL,
    STABILIZABILITY_TOL,
    Weights,
    _plant_function,
    assign_modes,
    default_weights,
    mode_scores,
)
from .controllability import sigma_grid
from .errors import ConfigurationError
from .model import subsystem
from .params import Flebot2Params

__all__ = ["sigma", "closed_loop_real_parts", "closed_loop_modes_grid"]


def _flat(theta2, theta3):
    t2, t3 = np.broadcast_arrays(np.asarray(theta2, float), np.asarray(theta3, float))
    if not (np.all(np.isfinite(t2)) and np.all(np.isfinite(t3))):
        raise ConfigurationError("theta2 and theta3 must be finite [rad]")
    return t2.shape, t2.ravel(), t3.ravel()


def sigma(name: str, theta2, theta3, params: Flebot2Params | None = None) -> np.ndarray:
    """Singular values of Gc, descending, shape ``theta2.shape + (2m,)``."""
    return sigma_grid(name, theta2, theta3, params)["sigma"]


def _batched_matrices(name: str, t2: np.ndarray, t3: np.ndarray, p: np.ndarray):
    sub = subsystem(name)
    N = t2.size
    th = np.vstack([np.zeros(N), t2, t3])
    P = np.repeat(p[:, None], N, axis=1)
    A, B = _plant_function(name, 0.0).map(N, "serial")(th, P)
    n = A.shape[0]
    nj = B.shape[1] // N
    A = np.array(A).reshape(n, N, n).transpose(1, 0, 2)
    B = np.array(B).reshape(n, N, nj).transpose(1, 0, 2)
    nq = len(sub.coordinates)
    M = np.array(sub.M.map(N, "serial")(th, P)).reshape(nq, N, nq).transpose(1, 0, 2)
    K = np.array(sub.K.map(N, "serial")(th, P)).reshape(nq, N, nq).transpose(1, 0, 2)
    return A, B, M, K


def _stabilizable(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Batched version of :func:`flexmodel.control.check_stabilizable` (same test)."""
    lam, Wl = np.linalg.eig(np.swapaxes(A, 1, 2))  # left eigenvectors of A
    near = lam.real >= -AXIS_TOL * np.maximum(np.abs(lam), 1.0)
    wb = np.linalg.norm(np.einsum("nik,nij->nkj", Wl, B), axis=2)  # ||w^T B|| per eigenvalue
    c = wb / (np.linalg.norm(Wl, axis=1) * np.linalg.norm(B, axis=(1, 2))[:, None])
    return ~np.any(near & (c < STABILIZABILITY_TOL), axis=1)


def closed_loop_modes_grid(
    name: str,
    theta2,
    theta3,
    params: Flebot2Params | None = None,
    weights: Weights | None = None,
) -> dict[str, np.ndarray]:
    """Per-mode closed-loop poles of the LQR design plant over a batch.

    Returns ``real``, ``imag`` (>= 0; 0 for an overdamped mode, whose
    ``real`` is then the slower pole) and ``zeta``, each of shape
    ``theta2.shape + (m,)``, NaN where the plant is not stabilisable, and
    ``stabilizable`` of shape ``theta2.shape``.
    """
    shape, t2, t3 = _flat(theta2, theta3)
    par = Flebot2Params() if params is None else params
    w = default_weights(name) if weights is None else weights
    sub = subsystem(name)
    nj, m = sub.n_joints, sub.n_elastic
    A, B, M, K = _batched_matrices(name, t2, t3, par.vector())
    n = A.shape[1]
    G = B @ np.linalg.solve(w.R, np.swapaxes(B, 1, 2))
    H = np.block([[A, -G], [np.broadcast_to(-w.Q, A.shape), -np.swapaxes(A, 1, 2)]])
    lam, V = np.linalg.eig(H)
    order = np.argsort(lam.real, axis=1)[:, :n]
    poles = np.take_along_axis(lam, order, axis=1)  # (N, n) closed-loop poles
    X1 = np.take_along_axis(V[:, :n, :], order[:, None, :], axis=2)  # right eigenvectors
    stabilizable = _stabilizable(A, B)
    # clamped modes, batched
    M22, K22 = M[:, nj:, nj:], K[:, nj:, nj:]
    Li = np.linalg.inv(np.linalg.cholesky(M22))
    lam_c, U = np.linalg.eigh(Li @ K22 @ np.swapaxes(Li, 1, 2))
    phi = np.swapaxes(Li, 1, 2) @ U  # (N, m, m), columns mass-normalised
    score = mode_scores(poles, X1, M, K22, phi, lam_c, nj)
    a = assign_modes(poles, score)
    real, imag, zeta = a["real"], a["imag"], a["zeta"]
    bad = ~stabilizable
    for arr in (real, imag, zeta):
        arr[bad] = np.nan
    return {
        "real": real.reshape(shape + (m,)),
        "imag": imag.reshape(shape + (m,)),
        "zeta": zeta.reshape(shape + (m,)),
        "stabilizable": stabilizable.reshape(shape),
    }


def closed_loop_real_parts(
    name: str,
    theta2,
    theta3,
    params: Flebot2Params | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
) -> np.ndarray:
    """Real parts of the closed-loop vibration poles, ``theta2.shape + (m,)``.

    ``law="lqr"`` (batched through the Hamiltonian); NaN where the plant is
    not stabilisable.  ``law="structured"`` solves the restricted problem at
    every point (an NLP each: for small batches only).
    """
    if law == "lqr":
        return closed_loop_modes_grid(name, theta2, theta3, params, weights)["real"]
    if law != "structured":
        raise ConfigurationError(f"law must be 'lqr' or 'structured', got {law!r}")
    from .closedloop import closed_loop

    shape, t2, t3 = _flat(theta2, theta3)
    out = np.full((t2.size, subsystem(name).n_elastic), np.nan)
    for k in range(t2.size):
        res = closed_loop(name, t2[k], t3[k], params, law="structured", weights=weights)
        if res.stabilizable:
            out[k] = [mp.real for mp in res.modes]
    return out.reshape(shape + (out.shape[1],))
