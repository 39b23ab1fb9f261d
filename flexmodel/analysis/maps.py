"""Batched maps of the singular values of Gc over configurations, and their files.

:func:`sigma` takes a subsystem and arrays ``a``, ``b`` of the two angles of a
:class:`~flexmodel.core.model.Plane` (default: the model's default plane;
FLEBOT II ``(theta2, theta3)``), broadcast, in radians, and evaluates the whole
batch at once (compiled CasADi Functions, no Python loop over points; a
subsystem of more than :data:`SX_SVD_MODES` modes in numbers, with the error
bounds of :func:`~flexmodel.analysis.controllability.relative_sv`).
:func:`plane_configurations` and :func:`save_map` are the parts every batched
map of flexmodel shares: the configurations of a plane call and the ``.npz``
file of a map.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

import numpy as np

from flexmodel.analysis.controllability import (
    resolved,
    sigma_configurations,
    sigma_values_function,
)
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Timed
from flexmodel.numerics.batch import (
    BatchedFunction,
    PlaneFunction,
    batched,
    plane_kernel,
)

__all__ = ["sigma", "plane_configurations", "save_map", "SX_SVD_MODES"]

#: Configurations per second of the sigma map: ``progress=True`` reports a
#: map expected to take over a second.
_RATE = 2e6


def plane_configurations(sub: Subsystem, a, b, plane: Plane | None):  # type: ignore[no-untyped-def]
    """The configurations of a batched map call on a plane.

    Parameters
    ----------
    sub : Subsystem
        The subsystem mapped.
    a : array_like
        The plane's first angle [rad].
    b : array_like or None
        Its second angle [rad], broadcast with ``a`` (``None``: a plane of one angle).
    plane : Plane or None
        The plane (``None``: the model's default plane).

    Returns
    -------
    shape : tuple of int
        The broadcast shape of ``a`` and ``b``.
    theta : ndarray
        The configurations, one per row (N, number of joints) [rad].
    plane : Plane
        The plane used.

    Raises
    ------
    ConfigurationError
        If an angle is not finite or the number of angles does not match the plane.
    """
    plane = sub.model.plane() if plane is None else plane
    arrays = [a] if b is None else [a, b]
    plane.check_finite(*arrays)
    th = plane.theta(*arrays)
    return th.shape[:-1], th.reshape(-1, th.shape[-1]), plane


#: The most elastic coordinates whose map is the compiled SX SVD (its fixed sweeps
#: converge C2 up to about 8 modes: :data:`~flexmodel.analysis.controllability.JACOBI_SWEEPS`).
SX_SVD_MODES = 8


@cache
def _sigma_batch(sub: Subsystem, scaled: bool = False) -> BatchedFunction:
    return batched(sigma_values_function(sub, scaled))


@cache
def _sigma_plane(sub: Subsystem, scaled: bool, vary: tuple[int, ...]) -> PlaneFunction:
    return plane_kernel(sigma_values_function(sub, scaled), vary)


def _plane_arrays(sub: Subsystem, a, b, plane: Plane | None):  # type: ignore[no-untyped-def]
    """(shape, flat 1-D arrays of the varying joints, plane), or None if not a plane call."""
    plane = sub.model.plane() if plane is None else plane
    arrays = [a] if b is None else [a, b]
    if len(arrays) != len(plane.vary) or not arrays:
        return None
    arrs = [np.asarray(x, dtype=float) for x in arrays]
    plane.check_finite(*arrs)
    bc = list(np.broadcast_arrays(*arrs))
    return bc[0].shape, [x.ravel() for x in bc], plane


def sigma(
    sub: Subsystem,
    a,
    b=None,
    params: Parameters | None = None,
    out: str | Path | None = None,
    scaled: bool = False,
    plane: Plane | None = None,
    progress: bool = False,
) -> np.ndarray:
    """Singular values of Gc, descending, shape ``a.shape + (2m,)``.

    ``scaled=True``: of the time-scaled matrix (see
    :mod:`flexmodel.analysis.controllability`).  ``progress=True`` prints a note on
    stderr when the map is expected to take over a second.

    Compiled C (see :mod:`flexmodel.numerics.batch`), evaluated on the numpy
    buffers; for more than :data:`SX_SVD_MODES` elastic coordinates in numbers instead
    (:func:`~flexmodel.analysis.controllability.sigma_configurations`), a value
    whose error bound leaves no digit NaN.  ``out=`` also writes an ``.npz``
    with the grid, the parameters and the result.
    """
    par = sub.model.Params() if params is None else params
    if sub.n_elastic > SX_SVD_MODES:
        # in numbers with their error bounds (relative_sv): the SX Jacobi SVD of a fixed
        # sweep count does not converge beyond m ~ 8, and C2's small values can have no
        # digit at all; those are NaN in the map
        shape, th, plane = plane_configurations(sub, a, b, plane)
        if len(th) == 0:
            return np.zeros(shape + (2 * sub.n_elastic,))
        with Timed(f"sigma map ({sub.name}): {len(th)} configurations", progress):
            g = sigma_configurations(sub, th, par, scaled)
        key = "sigma_scaled" if scaled else "sigma"
        res = np.where(resolved(g[key + "_error"]), g[key], np.nan).reshape(shape + (-1,))
        if out is not None:
            save_map(out, "sigma", res, th, par, sub, plane)
        return res
    flat = _plane_arrays(sub, a, b, plane)
    if flat is None:  # not a plane call: the generic path (and its errors)
        shape, th, plane = plane_configurations(sub, a, b, plane)
        n = len(th)
        with Timed(f"sigma map ({sub.name}): {n} configurations", progress and n / _RATE > 1.0):
            res = _sigma_batch(sub, scaled)(th, sub.model.pvec(par)).reshape(shape + (-1,))
    else:
        # the SIMD plane kernel: angles straight from the input arrays, the
        # parameter-only subexpressions once per call (same numbers, bit for bit)
        shape, arrs, plane = flat
        n = int(np.prod(shape))
        with Timed(f"sigma map ({sub.name}): {n} configurations", progress and n / _RATE > 1.0):
            kern = _sigma_plane(sub, scaled, plane.index)
            res = kern(arrs, plane.base, sub.model.pvec(par)).reshape(shape + (-1,))
    if out is not None:
        th = plane.theta(*([a] if b is None else [a, b]))
        save_map(out, "sigma", res, th.reshape(-1, th.shape[-1]), par, sub, plane)
    return res


def save_map(path, what, res, th, par, sub, plane) -> None:  # type: ignore[no-untyped-def]
    """Write a map as an ``.npz`` with the grid, the parameters and the result (atomically).

    Parameters
    ----------
    path : str or Path
        The file (suffix ``.npz`` added if missing).
    what : str
        The key of the result in the file (``"sigma"``, ``"real_parts"``).
    res : ndarray
        The map, shape ``grid shape + (k,)``.
    th : ndarray
        The configurations, one per row (N, number of joints) [rad].
    par : Parameters
        The parameters the map was computed with.
    sub : Subsystem
        The subsystem mapped.
    plane : Plane
        The plane of the grid (one array per varying angle in the file) [rad].
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".partial.npz")
    grid = {f"{n}": th[:, plane.index[k]].reshape(res.shape[:-1]) for k, n in enumerate(plane.vary)}
    np.savez(
        tmp, **{what: res}, **grid, theta=th, joint_names=np.array(sub.model.joints),
        param_names=np.array(par.NAMES), param_values=par.vector(), subsystem=sub.name,
        model=sub.model.name, model_hash=sub.model.hash,
    )  # fmt: skip
    os.replace(tmp, path if path.suffix == ".npz" else path.with_suffix(".npz"))
