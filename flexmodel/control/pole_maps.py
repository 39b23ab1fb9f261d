"""Batched maps of the closed-loop LQR poles over configurations, and low-damping bands.

Every map takes a subsystem and arrays ``a``, ``b`` of the two angles of a
:class:`~flexmodel.core.model.Plane` (default: the model's default plane;
FLEBOT II ``(theta2, theta3)``), broadcast, in radians, and evaluates the whole
batch at once (compiled CasADi Functions and batched numpy linear algebra, no
Python loop over points), like the sigma map of :mod:`flexmodel.analysis.maps`.

Closed-loop poles of the unrestricted LQR need no Riccati solve: they are the
stable eigenvalues of the Hamiltonian ``H = [[A, -B R^-1 B^T], [-Q, -A^T]]``,
and the top halves of their eigenvectors are the closed-loop eigenvectors,
which :func:`closed_loop_real_parts` uses to tell the vibration modes apart
(the energy score of :func:`flexmodel.control.assignment.closed_loop_modes`).
With a C compiler, a compiled kernel
(:func:`flexmodel.numerics.pole_kernel.modes_kernel`: the Hamiltonian's
Hessenberg form, its stable eigenpairs by Rayleigh quotient iteration
warm-started from the configuration before, QR where a warm start is refused,
the scores) runs across the cores; without one, or where it declines a
configuration, batched numpy LAPACK (same numbers to round-off).  Warm starts
pay on grids, whose consecutive configurations are neighbours.
"""

from __future__ import annotations

import math
import os
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np

from flexmodel.analysis.maps import plane_configurations, save_map
from flexmodel.control.assignment import assign_modes, mode_scores
from flexmodel.control.loop import closed_loop
from flexmodel.control.lq import AXIS_TOL, STABILIZABILITY_TOL
from flexmodel.control.plant import plant_function
from flexmodel.control.weights import Weights, default_weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Timed
from flexmodel.core.validation import check_angle
from flexmodel.numerics.batch import BatchedFunction, batched
from flexmodel.numerics.pole_kernel import ModesKernel, modes_kernel

__all__ = [
    "closed_loop_real_parts",
    "closed_loop_modes_grid",
    "low_damping_bands",
    "pole_kernel_available",
]

#: Configurations per second of the LQR pole map: ``progress=True`` reports
#: a map expected to take over a second.
_RATE = 2e4


@cache
def _plant_batch(sub: Subsystem) -> BatchedFunction:
    """A, B of the design plant and M, K, flattened (column-major), one Function."""
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    A, B = plant_function(sub)(theta, p)
    M, K = sub.M(theta, p), sub.K(theta, p)
    out = ca.densify(ca.vertcat(ca.vec(A), ca.vec(B), ca.vec(M), ca.vec(K)))
    return batched(
        ca.Function(
            f"plant_{sub.model.name}_{sub.name}", [theta, p], [out], ["theta", "p"], ["out"]
        )
    )


def _batched_matrices(sub: Subsystem, th: np.ndarray, p: np.ndarray):  # type: ignore[no-untyped-def]
    """A (N, n, n), B (N, n, nj), M, K (N, nq, nq), by one compiled batch call."""
    return _split_rows(sub, _plant_batch(sub).rows(th, p))


def _split_rows(sub: Subsystem, flat: np.ndarray):  # type: ignore[no-untyped-def]
    """A, B, M, K (views) of rows (N, k) of the plant Function's output."""
    nq, nj = len(sub.coordinates), sub.n_joints
    n = 2 * nq + nj
    sizes = [n * n, n * nj, nq * nq, nq * nq]
    parts = np.split(flat, np.cumsum(sizes)[:-1], axis=1)
    N = len(flat)
    A = parts[0].reshape(N, n, n).transpose(0, 2, 1)  # column-major vec
    B = parts[1].reshape(N, nj, n).transpose(0, 2, 1)
    M = parts[2].reshape(N, nq, nq).transpose(0, 2, 1)
    K = parts[3].reshape(N, nq, nq).transpose(0, 2, 1)
    return A, B, M, K


@cache
def _modes_kernel(sub: Subsystem) -> ModesKernel | None:
    nq, nj = len(sub.coordinates), sub.n_joints
    return modes_kernel(2 * nq + nj, nq, nj, sub.n_elastic)


def pole_kernel_available(sub: Subsystem) -> bool:
    """Whether the compiled pole kernel runs for ``sub`` (else the numpy path does).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    bool
        True when the kernel compiled.
    """
    return _modes_kernel(sub) is not None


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
    """Batched version of :func:`flexmodel.control.lq.check_stabilizable` (same test)."""
    lam, Wl = np.linalg.eig(np.swapaxes(A, 1, 2))  # left eigenvectors of A
    near = lam.real >= -AXIS_TOL * np.maximum(np.abs(lam), 1.0)
    wb = np.linalg.norm(np.einsum("nik,nij->nkj", Wl, B), axis=2)  # ||w^T B|| per eigenvalue
    c = wb / (np.linalg.norm(Wl, axis=1) * np.linalg.norm(B, axis=(1, 2))[:, None])
    return ~np.any(near & (c < STABILIZABILITY_TOL), axis=1)


def closed_loop_modes_grid(
    sub: Subsystem,
    a,
    b=None,
    params: Parameters | None = None,
    weights: Weights | None = None,
    plane: Plane | None = None,
    progress: bool = False,
    compiled: bool = True,
) -> dict[str, np.ndarray]:
    """Per-mode closed-loop poles of the LQR design plant over a batch.

    Returns ``real``, ``imag`` (>= 0; 0 for an overdamped mode, whose
    ``real`` is then the slower pole) and ``zeta``, each of shape
    ``a.shape + (m,)``, NaN where the plant is not stabilisable, and
    ``stabilizable`` of shape ``a.shape``.  ``compiled=False`` uses the
    numpy path even where the compiled kernel is available (the same numbers
    to round-off); ``progress=True`` prints a note on stderr for long maps.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    a : array_like
        The plane's first angle [rad].
    b : array_like, optional
        Its second angle [rad], broadcast with ``a``.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).
    plane : Plane, optional
        The plane (default: the model's default plane).
    progress : bool, optional
        A note on stderr for long maps.
    compiled : bool, optional
        Use the compiled pole kernel where it is available.

    Returns
    -------
    dict of str to ndarray
        ``real`` [1/s], ``imag`` [rad/s], ``zeta`` [-] and ``stabilizable``.
    """
    shape, th, plane = plane_configurations(sub, a, b, plane)
    p = sub.model.pvec(params)
    w = default_weights(sub, params) if weights is None else weights
    n = len(th)
    label = f"closed-loop pole map ({sub.name}): {n} configurations"
    with Timed(label, progress and n / _RATE > 1.0):
        res = _modes_grid(sub, th, p, w, compiled)
    return {k: v.reshape(shape + v.shape[1:]) for k, v in res.items()}


def _modes_grid(sub, th, p, w, compiled: bool = True):  # type: ignore[no-untyped-def]
    """Per-mode poles of the configurations ``th`` (N, nj): the compiled pole
    kernel where it is available and succeeds, the numpy path elsewhere."""
    rows = _plant_batch(sub).rows(th, p)
    kern = _modes_kernel(sub) if compiled else None
    if kern is None:
        poles, score, rho = _poles_scores(sub, rows, w)
    else:
        poles, score, rho, status = kern(rows, w.Q, w.R)
        redo = np.flatnonzero(status)
        if len(redo):
            poles[redo], score[redo], rho[redo] = _poles_scores(sub, rows[redo], w)
    # the exact stabilisability test of control.check_stabilizable, run only
    # where a clamped mode nearly loses its joint reaction (M12 phi_i ~ 0)
    near = np.flatnonzero(rho.min(axis=1) < 1e-6)
    stabilizable = np.ones(len(th), dtype=bool)
    if len(near):
        A, B, _, _ = _split_rows(sub, rows[near])
        stabilizable[near] = _stabilizable(A, B)
    a = assign_modes(poles, score)
    real, imag, zeta = a["real"], a["imag"], a["zeta"]
    bad = ~stabilizable
    for arr in (real, imag, zeta):
        arr[bad] = np.nan
    return {"real": real, "imag": imag, "zeta": zeta, "stabilizable": stabilizable}


def _poles_scores(sub, rows, w):  # type: ignore[no-untyped-def]
    """Closed-loop poles (N, n), mode scores (N, m, n) and the joint reactions
    rho (N, m) of the clamped modes, by batched numpy linear algebra."""
    nj = sub.n_joints
    A, B, M, K = _split_rows(sub, rows)
    N, n = A.shape[0], A.shape[1]
    G = B @ np.linalg.solve(w.R, np.swapaxes(B, 1, 2))
    H = np.empty((N, 2 * n, 2 * n))  # filled in place (np.block copies far more slowly)
    H[:, :n, :n], H[:, :n, n:] = A, -G
    H[:, n:, :n], H[:, n:, n:] = -w.Q, -np.swapaxes(A, 1, 2)
    lam, V = _eig_threaded(H)
    order = np.argsort(lam.real, axis=1)[:, :n]
    poles = np.take_along_axis(lam, order, axis=1)  # (N, n) closed-loop poles
    X1 = np.take_along_axis(V[:, :n, :], order[:, None, :], axis=2)  # right eigenvectors
    # clamped modes, batched
    M22, K22 = M[:, nj:, nj:], K[:, nj:, nj:]
    Li = np.linalg.inv(np.linalg.cholesky(M22))
    lam_c, U = np.linalg.eigh(Li @ K22 @ np.swapaxes(Li, 1, 2))
    phi = np.swapaxes(Li, 1, 2) @ U  # (N, m, m), columns mass-normalised
    r = M[:, :nj, nj:] @ phi  # (N, nj, m)
    rho = np.einsum("nji,njk,nki->ni", r, np.linalg.inv(M[:, :nj, :nj]), r)
    return poles, mode_scores(poles, X1, M, K22, phi, lam_c, nj), rho


def closed_loop_real_parts(
    sub: Subsystem,
    a,
    b=None,
    params: Parameters | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
    out: str | Path | None = None,
    plane: Plane | None = None,
    progress: bool = False,
    compiled: bool = True,
) -> np.ndarray:
    """Real parts of the closed-loop vibration poles, ``a.shape + (m,)``.

    ``law="lqr"`` (batched through the Hamiltonian, see
    :func:`closed_loop_modes_grid` for ``compiled`` and ``progress``); NaN
    where the plant is not stabilisable.  ``law="structured"`` solves the
    restricted problem at every point (an NLP each: for small batches only).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    a : array_like
        The plane's first angle [rad].
    b : array_like, optional
        Its second angle [rad], broadcast with ``a``.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law.
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).
    out : str or Path, optional
        Also write an ``.npz`` with the grid and the result.
    plane : Plane, optional
        The plane (default: the model's default plane).
    progress : bool, optional
        A note on stderr for long maps.
    compiled : bool, optional
        Use the compiled pole kernel where it is available.

    Returns
    -------
    ndarray
        ``a.shape + (m,)`` real parts [1/s], NaN where not stabilisable.

    Raises
    ------
    ConfigurationError
        If ``law`` is unknown or an angle is not finite.
    """
    shape, th, plane = plane_configurations(sub, a, b, plane)
    par = sub.model.Params() if params is None else params
    if law == "lqr":
        res = closed_loop_modes_grid(sub, a, b, par, weights, plane, progress, compiled)["real"]
    elif law == "structured":
        real = np.full((len(th), sub.n_elastic), np.nan)
        for k in range(len(th)):
            loop = closed_loop(sub, th[k], par, law="structured", weights=weights)
            if loop.stabilizable:
                real[k] = [mp.real for mp in loop.modes if mp is not None]
        res = real.reshape(shape + (real.shape[1],))
    else:
        raise ConfigurationError(f"law must be 'lqr' or 'structured', got {law!r}")
    if out is not None:
        save_map(out, "real_parts", res, th, par, sub, plane)
    return res


def low_damping_bands(
    sub: Subsystem,
    value: float,
    params: Parameters | None = None,
    threshold: float = 0.02,
    n_scan: int = 3601,
    weights: Weights | None = None,
    plane: Plane | None = None,
) -> dict[int, list[tuple[float, float]]]:
    """Bands of the plane's second angle [rad] where the LQR damping of a mode is low.

    For each mode, the intervals of ``b`` in [-pi, pi] at the first angle
    ``value`` (FLEBOT II: theta3 at fixed theta2) where ``zeta_i < threshold``
    (or the plant is not stabilisable): where control is lost in practice.
    Edges refined by bisection to 1e-10 rad.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    value : float
        The plane's first angle [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    threshold : float, optional
        The damping ratio below which control counts as lost [-].
    n_scan : int, optional
        Scan points of the second angle.
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    dict of int to list of (float, float)
        Per mode, the bands of the second angle [rad].

    Raises
    ------
    ConfigurationError
        If ``threshold`` is not in (0, 1).
    ParameterError
        If ``value`` is not finite.
    """
    plane = sub.model.plane() if plane is None else plane
    t2 = check_angle(plane.vary[0], value)
    if not 0 < threshold < 1:
        raise ConfigurationError(f"threshold must be in (0, 1) [-], got {threshold}")
    grid = np.linspace(-math.pi, math.pi, n_scan)

    def zeta(t3: np.ndarray) -> np.ndarray:
        z = closed_loop_modes_grid(sub, np.full_like(t3, t2), t3, params, weights, plane)["zeta"]
        return np.where(np.isnan(z), 0.0, z)

    z = zeta(grid)
    bands: dict[int, list[tuple[float, float]]] = {}
    for i in range(z.shape[1]):
        low = z[:, i] < threshold
        out = []
        j = 0
        while j < len(grid):
            if not low[j]:
                j += 1
                continue
            k = j
            while k + 1 < len(grid) and low[k + 1]:
                k += 1
            lo = grid[j] if j == 0 else _edge(zeta, i, grid[j - 1], grid[j], threshold)
            hi = grid[k] if k == len(grid) - 1 else _edge(zeta, i, grid[k + 1], grid[k], threshold)
            out.append((float(lo), float(hi)))
            j = k + 1
        bands[i + 1] = out
    return bands


def _edge(zeta, i: int, good: float, bad: float, threshold: float) -> float:  # type: ignore[no-untyped-def]
    """Bisection for zeta_i = threshold between a good and a bad angle."""
    for _ in range(60):
        mid = 0.5 * (good + bad)
        if zeta(np.array([mid]))[0, i] < threshold:
            bad = mid
        else:
            good = mid
        if abs(good - bad) < 1e-10:
            break
    return 0.5 * (good + bad)
