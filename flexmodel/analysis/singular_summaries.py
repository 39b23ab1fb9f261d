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
from dataclasses import dataclass

import casadi as ca
import numpy as np

from flexmodel.analysis.controllability import sigma, sigma_grid
from flexmodel.analysis.singular_cuts import verify_point
from flexmodel.analysis.singular_system import labelled_system, singular_plane
from flexmodel.core.errors import NumericalError
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "controllability_number",
    "min_ratio",
    "min_ratio_bounds",
    "RatioMinimum",
    "FIRST_POINTS",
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


#: Grid points evaluated before :func:`min_ratio_bounds` decides that a subsystem's
#: ratio is beyond double precision everywhere (every value without a correct digit).
FIRST_POINTS = 1024


@dataclass(frozen=True)
class RatioMinimum:
    """The smallest ``sigma_min/sigma_max`` on a grid, with what rounding leaves of it.

    Parameters
    ----------
    ratio : float
        The smallest computed ratio [-].
    a, b : float
        The plane's angles where it is [rad] (``a`` NaN on a one-angle plane).
    lower, upper : float
        Bounds on the grid's true smallest ratio [-], from each point's error
        bound (:func:`~flexmodel.analysis.controllability.relative_sv`).
    points, grid : int
        The grid points evaluated, of ``grid``: fewer when the first
        :data:`FIRST_POINTS` already have no correct digit (then ``lower`` is 0).
    """

    ratio: float
    a: float
    b: float
    lower: float
    upper: float
    points: int
    grid: int

    @property
    def resolved(self) -> bool:
        """True if the smallest ratio is known to within a factor of 2 (``upper < 2 lower``)."""
        return self.points == self.grid and self.upper < 2 * self.lower


def min_ratio(
    sub: Subsystem, params: Parameters | None = None, n: int = 181, plane: Plane | None = None
) -> tuple[float, float, float]:
    """Minimum of sigma_min/sigma_max over a grid of the plane.

    Returns (ratio, a, b) at the minimising grid point [rad] (``a`` NaN on a
    one-angle plane).  For FLEBOT II's vertical subsystem (two inputs, which
    depends on theta3 only) the scan runs over theta3 at theta2 = 0.
    :func:`min_ratio_bounds` also says how much of the number rounding
    leaves; this function refuses a minimum without a correct digit.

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

    Raises
    ------
    NumericalError
        If the smallest ratio is not resolved in double precision (the Krylov
        matrix of many modes: see :func:`min_ratio_bounds`).
    """
    r = min_ratio_bounds(sub, params, n, plane)
    if not r.resolved:
        raise NumericalError(
            f"sigma_min/sigma_max of the {sub.name} subsystem is not resolved in double "
            f"precision: the smallest is below {r.upper:.1e}, its error bound is larger "
            "than itself (the Krylov matrix of many modes; the time-scaled ratio is the "
            "measure to read)"
        )
    return r.ratio, r.a, r.b


def min_ratio_bounds(
    sub: Subsystem, params: Parameters | None = None, n: int = 181, plane: Plane | None = None
) -> RatioMinimum:
    """The smallest sigma_min/sigma_max over a grid of the plane, and bounds on it.

    The grid is that of :func:`min_ratio`.  Each point's ratio comes with a
    bound ``e`` on its relative error (:func:`~flexmodel.analysis.controllability.sigma_grid`);
    the grid's true minimum lies between the smallest ``r (1 - e)`` and
    ``r (1 + e)`` at the smallest ``r``.  If none of the first
    :data:`FIRST_POINTS` points has a correct digit, the rest are not
    computed (a subsystem of many modes: every ratio is beyond double
    precision) and the bounds are 0 and the smallest ``r (1 + e)`` so far.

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
    RatioMinimum
        The minimum, where it is, and its bounds.
    """
    plane = singular_plane(sub, plane)
    t = np.linspace(-math.pi, math.pi, n)
    if len(plane.vary) == 0:
        out = sigma(sub, {}, params)
        r, e = float(out["ratio"]), float(out["ratio_error"])
        return RatioMinimum(r, math.nan, math.nan, r * max(0.0, 1 - e), r * (1 + e), 1, 1)
    use = [j for j in plane.vary if j in sub.configuration]
    if len(plane.vary) == 2 and len(use) == 2:
        A, B = np.meshgrid(t, t, indexing="ij")
        a, b = A.ravel(), B.ravel()
    elif len(plane.vary) == 2:
        # the model depends on one of the two angles only: scan that one
        other = 1 if plane.vary[1] in use or not use else 0
        a, b = (np.zeros_like(t), t) if other == 1 else (t, np.zeros_like(t))
    else:
        a, b = np.full_like(t, math.nan), t
    one = len(plane.vary) == 1
    ratios: list[np.ndarray] = []
    errors: list[np.ndarray] = []
    for start in range(0, len(a), FIRST_POINTS):
        stop = start + FIRST_POINTS
        g = sigma_grid(sub, b[start:stop] if one else a[start:stop],
                       None if one else b[start:stop], params, plane, scaled=False)  # fmt: skip
        ratios.append(g["ratio"])
        errors.append(g["ratio_error"])
        if start == 0 and not (errors[0] < 1).any():
            break
    ratio, error = np.concatenate(ratios), np.concatenate(errors)
    with np.errstate(invalid="ignore"):
        k = int(np.nanargmin(ratio))
        lower = float(np.nanmin(ratio * np.maximum(0.0, 1 - error)))
    r = float(ratio[k])
    return RatioMinimum(r, float(a[k]), float(b[k]), lower, r * (1 + float(error[k])),
                        len(ratio), len(a))  # fmt: skip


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
