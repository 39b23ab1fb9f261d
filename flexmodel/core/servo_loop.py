"""The servo-loop plant of Eq. (13): a subsystem with its joint servo loops closed.

Each actuated joint is driven by a velocity servo of gain ``Lambda`` (the
joint torque ``Lambda (u - theta')`` for the velocity command ``u = theta_c'``);
with the modal damping ``D22`` of the elastic coordinates
(:meth:`flexmodel.core.Subsystem.damping_matrix`, zero without a damping
ratio, as in the paper)::

    M(theta) q'' + (L Lambda L^T + D) q' + K q = L Lambda u,   D = diag(0, D22)
    x = [q; q'],   x' = A x + B u,
    A = [[0, I], [-M^-1 K, -M^-1 (L Lambda L^T + D)]],   B = [0; M^-1 L Lambda]

(``2 nq`` states, ``nj`` inputs [rad/s]).  This module is the one place the
plant is formed: the design plant of the controllers
(:func:`flexmodel.control.plant_function`) adds the command ``u`` as a state,
and the sensor outputs of :func:`flexmodel.analysis.servo_plant` are read
from its ``q''`` rows.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from flexmodel.core.params import Parameters
from flexmodel.core.subsystem import Config, Subsystem

__all__ = [
    "servo_loop_function",
    "servo_loop",
]


@cache
def servo_loop_function(sub: Subsystem) -> ca.Function:
    """CasADi Function (theta, p) -> (A, B) of the servo-loop plant of ``sub`` (Eq. 13).

    The modal damping of ``sub``'s damping ratio is included (module docstring).

    Parameters
    ----------
    sub : Subsystem
        The subsystem (its joints need servo gains).

    Returns
    -------
    casadi.Function
        ``(theta [rad], p) -> (A (2 nq, 2 nq), B (2 nq, nj))`` on ``x = [q; q']``.

    Raises
    ------
    ConfigurationError
        If a joint has no servo gain, or with a damping ratio and more than two
        elastic coordinates (the symbolic modal damping, :meth:`Subsystem.damping_matrix`).
    """
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    nq, nj = len(sub.coordinates), sub.n_joints
    M = sub.M(theta, p)
    K = sub.K(theta, p)
    L = ca.SX(sub.L)
    Lam = ca.diag(sub.servo_gains(p))
    b = sub.blocks(theta, p)
    D22 = sub.damping_matrix(b["M22"], b["K22"], p)
    D = L @ Lam @ L.T + ca.diagcat(ca.SX(nj, nj), D22)
    Minv = ca.inv_minor(M) if nq <= 4 else ca.inv(M)
    A = ca.blockcat([[ca.SX(nq, nq), ca.SX.eye(nq)], [-Minv @ K, -Minv @ D]])
    B = ca.vertcat(ca.SX(nq, nj), Minv @ L @ Lam)
    return ca.Function(f"servo_loop_{sub.name}", [theta, p], [A, B], ["theta", "p"], ["A", "B"])


def servo_loop(
    sub: Subsystem, config: Config, params: Parameters | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Numeric (A, B) of the servo-loop plant of Eq. (13) at a configuration [rad].

    Parameters
    ----------
    sub : Subsystem
        The subsystem (its joints need servo gains).
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    A : ndarray (2 nq, 2 nq)
        State matrix on ``x = [q; q']`` [SI units].
    B : ndarray (2 nq, nj)
        Input matrix of the velocity commands ``u`` [rad/s].

    Raises
    ------
    ConfigurationError
        If a joint has no servo gain, the configuration is invalid, or as
        :func:`servo_loop_function`.
    ParameterError
        If an angle or a parameter is invalid.
    """
    theta, p = sub.arguments(config, params)
    A, B = servo_loop_function(sub)(theta, p)
    return np.array(A), np.array(B)
