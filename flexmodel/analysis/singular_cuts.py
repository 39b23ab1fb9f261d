"""Singular points: the independent check of a point, the roots on a cut, a subsystem's points.

A root of the labelled system (:mod:`~flexmodel.analysis.singular_system`) on
a straight cut of the plane (:func:`roots_on_cut`: a scan of the signed
reaction refined by ``casadi.rootfinder``) is reported only once
:func:`verify_point` has checked it without the Newton system:
``sigma_min/sigma_max`` of Gc below :data:`RATIO_TOL` (or ``B = 0`` to
rounding, :data:`AXIS_REL_TOL`), and its clamped frequency equal to one of
the free frequencies within :data:`FREQ_TOL`.  :func:`singular_points` are
the points of a subsystem with one configuration angle (or on one cut).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from flexmodel.analysis.controllability import sigma
from flexmodel.analysis.singular_system import singular_plane
from flexmodel.core.errors import ConfigurationError, FlexmodelError
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_angle
from flexmodel.numerics.continuation import wrap
from flexmodel.numerics.scan_refine import roots_on_path

__all__ = [
    "RATIO_TOL",
    "FREQ_TOL",
    "AXIS_REL_TOL",
    "VerificationError",
    "SingularPoint",
    "verify_point",
    "roots_on_cut",
    "singular_points",
]

#: A verified singular point has sigma_min/sigma_max of the time-scaled Gc below this.
RATIO_TOL = 1e-8
#: ... and a free frequency within this relative distance of its clamped one.
FREQ_TOL = 1e-8
#: A configuration with ||M12|| below this times sqrt(|M11| |M22|) counts as
#: B = 0 to rounding (FLEBOT II: the arm on the vertical axis): every mode is
#: lost there and sigma_min/sigma_max of Gc, a ratio of vanishing numbers, is
#: not tested.
AXIS_REL_TOL = 1e-6
#: Roots closer than this [rad] are the same root.
MERGE_TOL = 1e-9

_TWO_PI = 2 * math.pi


class VerificationError(FlexmodelError):
    """A root found by Newton failed the independent check of a singular point."""


@dataclass(frozen=True)
class SingularPoint:
    """A configuration where mode ``mode`` is uncontrollable.

    ``angles`` are the varying angles of the plane it was found on [rad],
    in the plane's order (two on a plane, one on a one-angle plane, none for
    a subsystem whose model has no default plane), named by ``names`` (the
    joints; for FLEBOT II ``("theta2", "theta3")``); ``theta`` is the full
    joint vector.

    Parameters
    ----------
    mode : int
        The uncontrollable mode.
    angles : tuple of float
        The plane's varying angles [rad].
    names : tuple of str
        Their joints.
    omega : float
        The mode's clamped frequency there (equal to a free one) [rad/s].
    ratio : float
        sigma_min/sigma_max of the time-scaled Gc there [-].
    on_vertical_axis : bool
        Whether B = 0 there (every mode lost).
    theta : tuple of float
        The full joint vector [rad].
    """

    mode: int
    angles: tuple[float, ...]
    names: tuple[str, ...]
    omega: float  # clamped (= a free) frequency of the lost mode [rad/s]
    ratio: float  # sigma_min / sigma_max of the time-scaled Gc there (NaN where B = 0)
    on_vertical_axis: bool  # B = 0 to rounding (FLEBOT II: arm on the vertical axis)
    theta: tuple[float, ...] = ()

    def angle(self, name: str) -> float:
        """The plane's angle of joint ``name`` [rad] (KeyError for a joint not in ``names``).

        Parameters
        ----------
        name : str
            A joint of ``names``.

        Returns
        -------
        float
            Its angle [rad].

        Raises
        ------
        KeyError
            If the joint is not one of ``names``.
        """
        if name not in self.names:
            raise KeyError(f"{name!r} is not an angle of this point's plane {self.names}")
        return self.angles[self.names.index(name)]


# ---------------------------------------------------------------------------
# Verification
# ---------------------------------------------------------------------------


def verify_point(
    sub: Subsystem, mode: int, config: Config, params: Parameters | None = None
) -> SingularPoint:
    """Check independently that mode ``mode`` is lost at ``config``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    mode : int
        The mode claimed lost (1-based).
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    SingularPoint
        The verified point.

    Raises
    ------
    VerificationError
        If sigma_min/sigma_max >= RATIO_TOL (and B is not 0, see
        :data:`AXIS_REL_TOL`) or no free frequency equals the clamped
        frequency of ``mode``.
    """
    theta, p = sub.arguments(config, params)
    # the time-scaled ratio: the raw one mixes powers of omega and sits at
    # round-off everywhere once a subsystem has more than two modes
    ratio = float(sigma(sub, theta, params)["ratio_scaled"])
    mats = sub.linear_blocks(theta, params)
    scale = np.sqrt(np.abs(mats["M11"]).max() * np.abs(mats["M22"]).max())
    on_axis = bool(np.abs(mats["M12"]).max() <= AXIS_REL_TOL * scale)
    modes = sub.modes(theta, params)
    w = modes.clamped_rad_s[mode - 1]
    close = np.min(np.abs(modes.free_rad_s - w)) / w
    where = ", ".join(f"{j}={theta[k]!r}" for k, j in enumerate(sub.model.joints))
    if not on_axis and not ratio < RATIO_TOL:
        raise VerificationError(
            f"mode {mode} at {where} rad: sigma_min/sigma_max = {ratio:.3e} >= {RATIO_TOL:g}"
        )
    if not close <= FREQ_TOL:
        raise VerificationError(
            f"mode {mode} at {where} rad: clamped frequency {w} rad/s matches no free "
            f"frequency (rel. gap {close:.3e})"
        )
    plane = sub.model.plane() if len(sub.model.configuration) <= 2 else None
    th = tuple(map(float, theta))
    angles, names = _plane_angles(th, plane)
    return SingularPoint(mode, angles, names, float(w), ratio, on_axis, th)


def _plane_angles(
    theta: tuple[float, ...], plane: Plane | None
) -> tuple[tuple[float, ...], tuple[str, ...]]:
    """The plane's varying angles of a full joint vector, and their names."""
    if plane is None:
        return (), ()
    return tuple(float(theta[i]) for i in plane.index), tuple(plane.vary)


def _with_plane_angles(pt: SingularPoint, plane: Plane) -> SingularPoint:
    angles, names = _plane_angles(pt.theta, plane)
    return dataclasses.replace(pt, angles=angles, names=names)


# ---------------------------------------------------------------------------
# Roots on a cut of the plane
# ---------------------------------------------------------------------------


def roots_on_cut(
    sub: Subsystem,
    plane: Plane,
    free: int,
    fixed_value: float,
    p: np.ndarray,
    n_scan: int,
    modes: tuple[int, ...] | None = None,
) -> list[tuple[int, np.ndarray]]:
    """All roots on the cut where plane angle ``free`` runs over (-pi, pi].

    ``fixed_value`` is the other plane angle (ignored for a one-angle plane).
    Returns (mode, x) with ``x = (a, b, lam, phi)`` for a 2-D plane (the
    angle ``free`` wrapped to (-pi, pi]) and ``x = (angle, lam, phi)`` for a
    1-D one; sorted by mode and angle.

    Parameters
    ----------
    sub : Subsystem
        A single-input subsystem.
    plane : Plane
        The plane (one or two varying angles).
    free : int
        Index of the plane angle that runs (0 or 1).
    fixed_value : float
        The other plane angle [rad].
    p : ndarray
        The parameter vector (METADATA order, SI units).
    n_scan : int
        Points of the scan of the signed reaction along the cut.
    modes : tuple of int, optional
        The modes (1-based; default every mode).

    Returns
    -------
    list of (int, ndarray)
        ``(mode, x)`` per root, sorted by mode and angle.
    """
    origin = plane.base
    idx = plane.index
    if len(idx) == 2:
        origin[idx[1 - free]] = fixed_value
    origin[idx[free]] = -math.pi
    direction = np.zeros_like(origin)
    direction[idx[free]] = _TWO_PI
    # one step past the seam, so that a root at +-pi is bracketed
    h = 1.0 / (n_scan - 1)
    s = h * np.arange(n_scan + 1)
    roots = roots_on_path(sub, origin, direction, s, p, merge=MERGE_TOL / _TWO_PI, modes=modes)
    found: list[tuple[int, float, np.ndarray]] = []
    for r in roots:
        ang = float(wrap(-math.pi + _TWO_PI * r.s))
        if ang <= -math.pi + MERGE_TOL:
            ang = math.pi
        if any(md == r.mode and abs(float(wrap(a - ang))) < MERGE_TOL for md, a, _ in found):
            continue
        if len(idx) == 2:
            ab = [0.0, 0.0]
            ab[free], ab[1 - free] = ang, fixed_value
            x = np.concatenate([ab, [r.lam], r.phi])
        else:
            x = np.concatenate([[ang, r.lam], r.phi])
        found.append((r.mode, ang, x))
    found.sort(key=lambda t: (t[0], t[1]))
    return [(md, x) for md, _, x in found]


def singular_points(
    sub: Subsystem,
    value: float | None = None,
    params: Parameters | None = None,
    n_scan: int = 1441,
    verify: bool = True,
    plane: Plane | None = None,
    modes: tuple[int, ...] | None = None,
) -> list[SingularPoint]:
    """Every configuration of a cut where a mode is uncontrollable.

    ``modes`` (1-based, default all): the modes looked at.

    On a 2-D plane (FLEBOT II: ``(theta2, theta3)``) the cut fixes the first
    angle at ``value`` [rad] and returns every second angle in (-pi, pi];
    on a 1-D plane (``d = 1``) ``value`` is not used and every angle in
    (-pi, pi] is returned.  Returns an empty list for a subsystem with more
    than one input (see :func:`min_ratio`).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    value : float, optional
        The cut's first angle [rad] (a 2-D plane).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    n_scan : int, optional
        Scan points of the cut.
    verify : bool, optional
        Verify every root (:func:`verify_point`).
    plane : Plane, optional
        The plane (default: the model's default plane).
    modes : tuple of int, optional
        The modes looked at (1-based; default all).

    Returns
    -------
    list of SingularPoint
        Every root, ascending in the angle.

    Raises
    ------
    ConfigurationError
        If ``value`` is missing on a 2-D plane, or the plane does not fit.
    VerificationError
        If a root fails the verification.
    """
    if sub.n_joints != 1:
        return []
    plane = singular_plane(sub, plane)
    if len(plane.vary) == 0:
        raise ConfigurationError(
            f"subsystem {sub.name} depends on no joint angle: it has no singular points, "
            "only one controllability number (controllability_number)"
        )
    p = sub.model.pvec(params)
    if len(plane.vary) == 2:
        if value is None:
            raise ConfigurationError(f"give the value of {plane.vary[0]} [rad] of the cut")
        a = check_angle(plane.vary[0], value)
        roots = roots_on_cut(sub, plane, 1, a, p, n_scan, modes)
    else:
        roots = roots_on_cut(sub, plane, 0, 0.0, p, n_scan, modes)
    out = []
    for mode, x in roots:
        th = plane.theta(*x[: len(plane.vary)])
        if verify:
            out.append(_with_plane_angles(verify_point(sub, mode, th, params), plane))
        else:
            full = tuple(map(float, th))
            angles, names = _plane_angles(full, plane)
            out.append(SingularPoint(mode, angles, names, math.nan, math.nan, False, full))
    return out
