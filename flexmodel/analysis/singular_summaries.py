"""Summaries where there is no singular set, and the sensitivity of a singular point.

A subsystem whose linear model does not depend on the configuration (``d =
0``) has one controllability number (:func:`controllability_number`); one with
several joints loses a mode only where ``M12 phi_i = 0`` holds for every
joint at once, generically nowhere on a plane, so :func:`min_ratio` reports
the smallest ``sigma_min/sigma_max`` instead.  :func:`root_sensitivity` is
the derivative of a point of a singular line with respect to the parameters
(the implicit function theorem on the labelled system).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from flexmodel.analysis.controllability import sigma, sigma_grid
from flexmodel.analysis.singular_cuts import verify_point
from flexmodel.analysis.singular_system import labelled_system, singular_plane
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "controllability_number",
    "min_ratio",
    "root_sensitivity",
]


# ---------------------------------------------------------------------------
# Summaries where there is no singular set
# ---------------------------------------------------------------------------


def controllability_number(
    sub: Subsystem, params: Parameters | None = None, config: Config | None = None
) -> dict[str, float]:
    """sigma_min/sigma_max of Gc (raw and scaled) at one configuration.

    For a subsystem with ``d = 0`` its linear model is the same everywhere,
    so this one number says whether every mode is controllable.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    config : mapping or sequence, optional
        The configuration [rad] (a subsystem with d = 0 needs none).

    Returns
    -------
    dict of str to float
        ``ratio`` and ``ratio_scaled``: sigma_min/sigma_max of Gc [-].
    """
    out = sigma(sub, {} if config is None else config, params)
    return {
        "ratio": float(out["ratio"]),
        "ratio_scaled": float(out["ratio_scaled"]),
        "omega_ref": float(out["omega_ref"]),
    }


def min_ratio(
    sub: Subsystem, params: Parameters | None = None, n: int = 181, plane: Plane | None = None
) -> tuple[float, float, float]:
    """Minimum of sigma_min/sigma_max over a grid of the plane.

    Returns (ratio, a, b) at the minimising grid point [rad] (``a`` NaN on a
    one-angle plane).  For FLEBOT II's vertical subsystem (two inputs, which
    depends on theta3 only) the scan runs over theta3 at theta2 = 0.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    n : int, optional
        Grid points per angle.
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    tuple of (float, float, float)
        The ratio [-] and the plane's angles where it is smallest [rad].
    """
    plane = singular_plane(sub, plane)
    t = np.linspace(-math.pi, math.pi, n)
    if len(plane.vary) == 0:
        r = controllability_number(sub, params)
        return r["ratio"], math.nan, math.nan
    use = [j for j in plane.vary if j in sub.configuration]
    if len(plane.vary) == 2 and len(use) == 2:
        A, B = np.meshgrid(t, t, indexing="ij")
        g = sigma_grid(sub, A, B, params, plane, scaled=False)
        k = np.unravel_index(int(np.nanargmin(g["ratio"])), A.shape)
        return float(g["ratio"][k]), float(A[k]), float(B[k])
    if len(plane.vary) == 2:
        # the model depends on one of the two angles only: scan that one
        other = 1 if plane.vary[1] in use or not use else 0
        arrays = [np.zeros_like(t), t] if other == 1 else [t, np.zeros_like(t)]
        g = sigma_grid(sub, arrays[0], arrays[1], params, plane, scaled=False)
        j = int(np.nanargmin(g["ratio"]))
        return float(g["ratio"][j]), float(arrays[0][j]), float(arrays[1][j])
    g = sigma_grid(sub, t, None, params, plane, scaled=False)
    j = int(np.nanargmin(g["ratio"]))
    return float(g["ratio"][j]), math.nan, float(t[j])


def root_sensitivity(
    sub: Subsystem,
    mode: int,
    config: Config,
    params: Parameters | None = None,
    plane: Plane | None = None,
) -> dict[str, float]:
    """d b* / d p of a singular point at a fixed first angle [rad per unit of p].

    ``b`` is the plane's second angle (FLEBOT II: theta3 at fixed theta2).
    Implicit function theorem on the labelled system ``F(y; a, p) = 0``,
    ``y = (b, lambda, phi)``: ``dy/dp = -F_y^-1 F_p``, with both Jacobians
    from CasADi.  Returns one entry per parameter name (SI units).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    mode : int
        The mode of the point.
    config : mapping or sequence
        A configuration on the mode's line [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    dict of str to float
        ``d b*/d p`` per parameter [rad per SI unit].
    """
    plane = singular_plane(sub, plane)
    sys = labelled_system(sub, plane)
    par = sub.model.Params() if params is None else params
    pt = verify_point(sub, mode, config, par)
    th = np.array(pt.theta)
    phi = sub.modes(th, par).clamped_shapes[:, mode - 1]
    ab = [th[plane.index[0]], th[plane.index[1]]]
    x = np.concatenate([ab, [pt.omega**2], phi])
    xs = ca.SX.sym("x", sys.n)
    ps = ca.SX.sym("p", len(par.NAMES))
    F = sys.F(xs, ps)
    Jy = ca.Function("Jy", [xs, ps], [ca.jacobian(F, xs[1:])])
    Jp = ca.Function("Jp", [xs, ps], [ca.jacobian(F, ps)])
    dy = -np.linalg.solve(np.array(Jy(x, par.vector())), np.array(Jp(x, par.vector())))
    return {n: float(dy[0, k]) for k, n in enumerate(par.NAMES)}
