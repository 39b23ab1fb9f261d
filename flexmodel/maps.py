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

import os
import sys
import time
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np

from .compiled import BatchedFunction, batched
from .control import (
    AXIS_TOL,
    STABILIZABILITY_TOL,
    Weights,
    _plant_function,
    assign_modes,
    default_weights,
    mode_scores,
)
from .controllability import sigma_values_function
from .errors import ConfigurationError
from .model import subsystem
from .params import PARAM_NAMES, Flebot2Params

__all__ = ["sigma", "closed_loop_real_parts", "closed_loop_modes_grid"]


def _flat(theta2, theta3):
    t2, t3 = np.broadcast_arrays(np.asarray(theta2, float), np.asarray(theta3, float))
    if not (np.all(np.isfinite(t2)) and np.all(np.isfinite(t3))):
        raise ConfigurationError("theta2 and theta3 must be finite [rad]")
    return t2.shape, t2.ravel(), t3.ravel()


@cache
def _sigma_batch(name: str, scaled: bool = False) -> BatchedFunction:
    return batched(sigma_values_function(name, scaled))


@cache
def _plant_batch(name: str) -> BatchedFunction:
    """A, B of the design plant and M, K, flattened (column-major), one Function."""
    sub = subsystem(name)
    theta, p = ca.SX.sym("theta", 3), ca.SX.sym("p", len(PARAM_NAMES))
    A, B = _plant_function(name, 0.0)(theta, p)
    M, K = sub.M(theta, p), sub.K(theta, p)
    out = ca.densify(ca.vertcat(ca.vec(A), ca.vec(B), ca.vec(M), ca.vec(K)))
    return batched(ca.Function(f"plant_{name}", [theta, p], [out], ["theta", "p"], ["out"]))


def sigma(
    name: str,
    theta2,
    theta3,
    params: Flebot2Params | None = None,
    out: str | Path | None = None,
    scaled: bool = False,
) -> np.ndarray:
    """Singular values of Gc, descending, shape ``theta2.shape + (2m,)``.

    ``scaled=True``: of the time-scaled matrix (see
    :mod:`flexmodel.controllability`).

    Compiled C (see :mod:`flexmodel.compiled`), evaluated on the numpy
    buffers; ``out=`` also writes an ``.npz`` with the grid, the parameters
    and the result.
    """
    shape, t2, t3 = _flat(theta2, theta3)
    par = Flebot2Params() if params is None else params
    with _progress(t2.size, f"sigma map ({name})"):
        res = _sigma_batch(name, scaled)(t2, t3, par.vector()).reshape(shape + (-1,))
    if out is not None:
        _save(out, "sigma", res, theta2, theta3, par, name)
    return res


#: Show a progress note on stderr for maps expected to take over a second.
PROGRESS = True


class _progress:
    """A one-line progress note on stderr for maps expected to take over a second."""

    RATE = {"sigma": 2e6, "poles": 2e4}

    def __init__(self, n: int, label: str) -> None:
        kind = "sigma" if label.startswith("sigma") else "poles"
        self.show = PROGRESS and n / self.RATE[kind] > 1.0
        self.label, self.n = label, n

    def __enter__(self) -> None:
        if self.show:
            print(f"{self.label}: {self.n} configurations ...", end="", file=sys.stderr, flush=True)
        self.t0 = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        if self.show:
            print(f" {time.perf_counter() - self.t0:.1f} s", file=sys.stderr, flush=True)


def _save(path, what, res, theta2, theta3, par, name) -> None:  # type: ignore[no-untyped-def]
    path = Path(path)
    tmp = path.with_name(path.name + ".partial.npz")
    np.savez(
        tmp, **{what: res}, theta2=np.asarray(theta2), theta3=np.asarray(theta3),
        param_names=np.array(PARAM_NAMES), param_values=par.vector(), subsystem=name,
    )  # fmt: skip
    os.replace(tmp, path if path.suffix == ".npz" else path.with_suffix(".npz"))


def _batched_matrices(name: str, t2: np.ndarray, t3: np.ndarray, p: np.ndarray):
    """A (N, n, n), B (N, n, nj), M, K (N, nq, nq), by one compiled batch call."""
    sub = subsystem(name)
    nq, nj = len(sub.coordinates), sub.n_joints
    n = 2 * nq + nj
    flat = _plant_batch(name)(t2, t3, p)
    sizes = [n * n, n * nj, nq * nq, nq * nq]
    parts = np.split(flat, np.cumsum(sizes)[:-1], axis=1)
    N = t2.size
    A = parts[0].reshape(N, n, n).transpose(0, 2, 1)  # column-major vec
    B = parts[1].reshape(N, nj, n).transpose(0, 2, 1)
    M = parts[2].reshape(N, nq, nq).transpose(0, 2, 1)
    K = parts[3].reshape(N, nq, nq).transpose(0, 2, 1)
    return A, B, M, K


def _batched_matrices_casadi(name: str, t2: np.ndarray, t3: np.ndarray, p: np.ndarray):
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


def _eig_threaded(H: np.ndarray, threads: int | None = None):  # type: ignore[no-untyped-def]
    """Batched numpy eig split over threads (LAPACK runs without the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    k = threads or os.cpu_count() or 1
    if k == 1 or len(H) < 2048:
        return np.linalg.eig(H)
    chunks = np.array_split(np.arange(len(H)), k)
    with ThreadPoolExecutor(k) as ex:
        parts = list(ex.map(lambda idx: np.linalg.eig(H[idx]), chunks))
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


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
    with _progress(t2.size, f"closed-loop pole map ({name})"):
        res = _modes_grid(name, t2, t3, par, w)
    return {k: v.reshape(shape + v.shape[1:]) for k, v in res.items()}


def _modes_grid(name, t2, t3, par, w):  # type: ignore[no-untyped-def]
    sub = subsystem(name)
    nj = sub.n_joints
    A, B, M, K = _batched_matrices(name, t2, t3, par.vector())
    n = A.shape[1]
    G = B @ np.linalg.solve(w.R, np.swapaxes(B, 1, 2))
    H = np.block([[A, -G], [np.broadcast_to(-w.Q, A.shape), -np.swapaxes(A, 1, 2)]])
    lam, V = _eig_threaded(H)
    order = np.argsort(lam.real, axis=1)[:, :n]
    poles = np.take_along_axis(lam, order, axis=1)  # (N, n) closed-loop poles
    X1 = np.take_along_axis(V[:, :n, :], order[:, None, :], axis=2)  # right eigenvectors
    # clamped modes, batched
    M22, K22 = M[:, nj:, nj:], K[:, nj:, nj:]
    Li = np.linalg.inv(np.linalg.cholesky(M22))
    lam_c, U = np.linalg.eigh(Li @ K22 @ np.swapaxes(Li, 1, 2))
    phi = np.swapaxes(Li, 1, 2) @ U  # (N, m, m), columns mass-normalised
    # the exact stabilisability test of control.check_stabilizable, run only
    # where a clamped mode nearly loses its joint reaction (M12 phi_i ~ 0)
    r = M[:, :nj, nj:] @ phi  # (N, nj, m)
    rho = np.einsum("nji,njk,nki->ni", r, np.linalg.inv(M[:, :nj, :nj]), r)
    near = np.flatnonzero(rho.min(axis=1) < 1e-6)
    stabilizable = np.ones(len(t2), dtype=bool)
    if len(near):
        stabilizable[near] = _stabilizable(A[near], B[near])
    score = mode_scores(poles, X1, M, K22, phi, lam_c, nj)
    a = assign_modes(poles, score)
    real, imag, zeta = a["real"], a["imag"], a["zeta"]
    bad = ~stabilizable
    for arr in (real, imag, zeta):
        arr[bad] = np.nan
    return {"real": real, "imag": imag, "zeta": zeta, "stabilizable": stabilizable}


def closed_loop_real_parts(
    name: str,
    theta2,
    theta3,
    params: Flebot2Params | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
    out: str | Path | None = None,
) -> np.ndarray:
    """Real parts of the closed-loop vibration poles, ``theta2.shape + (m,)``.

    ``law="lqr"`` (batched through the Hamiltonian); NaN where the plant is
    not stabilisable.  ``law="structured"`` solves the restricted problem at
    every point (an NLP each: for small batches only).
    """
    if law == "lqr":
        res = closed_loop_modes_grid(name, theta2, theta3, params, weights)["real"]
        if out is not None:
            par = Flebot2Params() if params is None else params
            _save(out, "real_parts", res, theta2, theta3, par, name)
        return res
    if law != "structured":
        raise ConfigurationError(f"law must be 'lqr' or 'structured', got {law!r}")
    from .closedloop import closed_loop

    shape, t2, t3 = _flat(theta2, theta3)
    real = np.full((t2.size, subsystem(name).n_elastic), np.nan)
    for k in range(t2.size):
        loop = closed_loop(name, t2[k], t3[k], params, law="structured", weights=weights)
        if loop.stabilizable:
            real[k] = [mp.real for mp in loop.modes if mp is not None]
    result = real.reshape(shape + (real.shape[1],))
    if out is not None:
        _save(
            out,
            "real_parts",
            result,
            theta2,
            theta3,
            Flebot2Params() if params is None else params,
            name,
        )
    return result
