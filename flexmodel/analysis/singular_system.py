"""The labelled system of a singular set: where a clamped mode puts no reaction on the joint.

On a 2-D :class:`~flexmodel.core.Plane` of a single-input subsystem, mode
``i`` is lost where ``(K22 - lam M22) phi = 0``, ``M12 phi = 0`` and
``phi^T M22 phi = 1`` hold together (:class:`LabelledSystem`, a
:class:`~flexmodel.numerics.continuation.CurveSystem` with unknowns ``(a, b,
lam, phi)``).  The points (:mod:`~flexmodel.analysis.singular_cuts`) and the
traced lines (:mod:`~flexmodel.analysis.singular_trace`) solve it; the
overview is :mod:`flexmodel.analysis.singular`.  Which modes the commands look
at: :data:`DEFAULT_MODES`, :func:`select_modes`.
"""

from __future__ import annotations

from functools import cache

import casadi as ca

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Plane, Subsystem
from flexmodel.numerics.continuation import CurveSystem

__all__ = [
    "DEFAULT_MODES",
    "select_modes",
    "LabelledSystem",
    "labelled_system",
    "eigen_residual",
    "singular_plane",
]

#: The modes the commands look at without ``--modes``: the first this many (every mode of
#: FLEBOT II and arm3; the lowest of a many-segment link, where the lines of the high modes
#: cost most and matter least).
DEFAULT_MODES = 6


def select_modes(spec: str | None, m: int) -> tuple[int, ...]:
    """Mode numbers (1-based) of ``spec``: ``"1-3"``, ``"2"``, ``"1,4-6"``; None: the default.

    The default is the first :data:`DEFAULT_MODES` of the ``m`` modes.

    Parameters
    ----------
    spec : str or None
        The modes, as the CLI's ``--modes`` takes them.
    m : int
        The subsystem's number of modes.

    Returns
    -------
    tuple of int
        The mode numbers, ascending, without repeats.

    Raises
    ------
    ConfigurationError
        For a malformed range or a mode outside 1..m.
    """
    if spec is None:
        return tuple(range(1, min(m, DEFAULT_MODES) + 1))
    out: list[int] = []
    for part in str(spec).split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ConfigurationError(
                f"modes must be a list of mode numbers and ranges such as 1-3 or 1,4-6 [-], "
                f"got {spec!r}"
            ) from None
        if not 1 <= a <= b <= m:
            raise ConfigurationError(
                f"modes must lie in 1..{m} (ascending ranges) [-], got {spec!r}"
            )
        out += [k for k in range(a, b + 1) if k not in out]
    return tuple(sorted(out))


def _single_input(sub: Subsystem) -> None:
    if sub.n_joints != 1:
        raise ConfigurationError(
            f"singular lines are curves only for single-input subsystems; "
            f"the {sub.name} subsystem has {sub.n_joints} inputs"
        )


class LabelledSystem(CurveSystem):
    """``(K22 - lam M22) phi = 0, M12 phi = 0, phi^T M22 phi = 1`` on a 2-D plane.

    Unknowns ``x = (a, b, lam, phi)`` with ``(a, b)`` the plane's angles.

    Parameters
    ----------
    sub : Subsystem
        The subsystem. (a single input)
    plane : Plane
        A 2-D plane.

    Raises
    ------
    ConfigurationError
        If the subsystem has more than one input or the plane is not 2-D.
    """

    def __init__(self, sub: Subsystem, plane: Plane) -> None:
        _single_input(sub)
        if len(plane.vary) != 2:
            raise ConfigurationError("singular lines need a plane that varies two angles")
        self.sub = sub
        self.plane = plane
        m = sub.n_elastic
        self.m = m
        a, b, lam = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("lam")
        phi = ca.SX.sym("phi", m)
        p = ca.SX.sym("p", len(sub.model.Params.NAMES))
        theta = plane.embed([a, b])
        M = sub.M(theta, p)
        nj = sub.n_joints
        M12, M22 = M[:nj, nj:], M[nj:, nj:]
        F = ca.vertcat(eigen_residual(sub, theta, p, lam, phi, M22), M12 @ phi)
        F = ca.vertcat(F, ca.dot(phi, M22 @ phi) - 1)
        super().__init__(ca.vertcat(a, b, lam, phi), p, F)


def eigen_residual(
    sub: Subsystem, theta: ca.SX, p: ca.SX, lam: ca.SX, phi: ca.SX, M22: ca.SX
) -> ca.SX:
    """The clamped eigen-equation of the labelled system, in the form cheapest to differentiate.

    ``(K22 - lam M22) phi`` for up to two elastic coordinates (FLEBOT II);
    for more, ``phi - lam C22 M22 phi`` with the compliance ``C22 = K22^-1``
    (the same solutions): ``K22`` of a many-segment link is the inverse of
    a polynomial matrix, whose SX graph and Jacobian grow like ``m^3`` and
    dominated every Newton step and the compiled residuals' C code.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    theta : casadi.SX
        All joint angles of the model [rad].
    p : casadi.SX
        The parameter vector (METADATA order, SI units).
    lam : casadi.SX
        The eigenvalue ``omega^2`` [rad^2/s^2].
    phi : casadi.SX
        The clamped shape (m,).
    M22 : casadi.SX
        The elastic block of the mass matrix at ``theta`` [kg].

    Returns
    -------
    casadi.SX
        The residual (m,), zero where ``(lam, phi)`` is a clamped mode.
    """
    if sub.n_elastic <= 2 or sub.compliance is None:
        nj = sub.n_joints
        K22 = sub.K(theta, p)[nj:, nj:]
        return (K22 - lam * M22) @ phi
    return phi - lam * (sub.compliance(theta, p) @ (M22 @ phi))


@cache
def labelled_system(sub: Subsystem, plane: Plane) -> LabelledSystem:
    """The (cached) :class:`LabelledSystem` of ``sub`` on ``plane``.

    Parameters
    ----------
    sub : Subsystem
        A single-input subsystem.
    plane : Plane
        A 2-D plane.

    Returns
    -------
    LabelledSystem
        The system, built once per subsystem and plane.

    Raises
    ------
    ConfigurationError
        As :class:`LabelledSystem`.
    """
    return LabelledSystem(sub, plane)


def singular_plane(sub: Subsystem, plane: Plane | None) -> Plane:
    """The plane a singular set of ``sub`` is found on: ``plane``, or the model's default.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    plane : Plane or None
        The plane (None: the model's default plane).

    Returns
    -------
    Plane
        The plane.

    Raises
    ------
    ConfigurationError
        If a single-input subsystem does not depend on an angle the plane varies, or the
        model has no default plane.
    """
    plane = sub.model.plane() if plane is None else plane
    if sub.n_joints == 1:
        idle = [j for j in plane.vary if j not in sub.configuration]
        if idle and sub.configuration:
            raise ConfigurationError(
                f"the {sub.name} subsystem does not depend on {', '.join(idle)}: vary its "
                f"configuration angles ({', '.join(sub.configuration)})"
            )
    return plane
