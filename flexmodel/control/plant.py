"""The design plant of the closed loop: its matrices and its state space.

The design plant (fixed so that every number is comparable)::

    M(theta) q'' + L Lambda L^T q' + K q = L Lambda u        Eq. (13), u = dtheta_c
    u' = v                                                   the command as a state
    x = [q; q'; u],   x' = A x + B v

(``n = 2 nq + nj`` states: 7 for the horizontal subsystem).  The servo loop of
Eq. (13), with the subsystem's modal damping, is
:func:`flexmodel.core.servo_loop.servo_loop_function`, the one source of it;
this plant only adds the command as a state.  The laws designed
on it are in :mod:`flexmodel.control.lq` (the unrestricted optimum) and
:mod:`flexmodel.control.structured_law` (Eq. 14 of the FLEBOT II paper).
"""

from __future__ import annotations

from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.core.model import Config, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.servo_loop import servo_loop_function

__all__ = [
    "plant_function",
    "design_plant",
    "design_statespace",
    "design_state_names",
]


@cache
def plant_function(sub: Subsystem) -> ca.Function:
    """CasADi Function (theta, p) -> (A, B) of the design plant of ``sub``.

    ``A = [[A_s, B_s], [0, 0]]``, ``B = [0; I]`` with ``(A_s, B_s)`` the servo-loop
    plant of :func:`flexmodel.core.servo_loop.servo_loop_function` (with the modal damping).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    casadi.Function
        ``(theta [rad], p) -> (A, B)``.

    Raises
    ------
    ConfigurationError
        As :func:`flexmodel.core.servo_loop.servo_loop_function`.
    """
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    nq, nj = len(sub.coordinates), sub.n_joints
    Aq, Bq = servo_loop_function(sub)(theta, p)
    A = ca.blockcat([[Aq, Bq], [ca.SX(nj, 2 * nq), ca.SX(nj, nj)]])
    B = ca.vertcat(ca.SX(2 * nq, nj), ca.SX.eye(nj))
    return ca.Function(f"design_plant_{sub.name}", [theta, p], [A, B], ["theta", "p"], ["A", "B"])


def design_plant(
    sub: Subsystem, config: Config, params: Parameters | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Numeric (A, B) of the design plant at a configuration [rad].

    The subsystem's damping ratio (``model.subsystem(name, damping_ratio)``)
    adds modal damping of the elastic coordinates.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    A : ndarray (n, n)
        State matrix on ``x = [q; q'; u]`` [SI units].
    B : ndarray (n, nj)
        Input matrix of ``v``, the command rates [rad/s^2].

    Raises
    ------
    ConfigurationError
        If the configuration is invalid.
    ParameterError
        If an angle or a parameter is invalid.
    """
    theta, p = sub.arguments(config, params)
    A, B = plant_function(sub)(theta, p)
    return np.array(A), np.array(B)


def design_state_names(sub: Subsystem) -> tuple[list[str], list[str]]:
    """(states, inputs) of the design plant: ``[q; q'; u]`` and ``v`` (see :func:`design_statespace`).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    states : list of str
        ``<q>``, ``d<q>``, ``u_<joint>``.
    inputs : list of str
        ``v_<joint>``.
    """
    states = (
        list(sub.coordinates) + [f"d{c}" for c in sub.coordinates] + [f"u_{j}" for j in sub.joints]
    )
    return states, [f"v_{j}" for j in sub.joints]


def design_statespace(sub: Subsystem, config: Config, params: Parameters | None = None) -> Any:
    """The design plant as a named ``control.StateSpace`` (needs python-control).

    States ``<q>`` for every coordinate of the subsystem (joints, then
    elastic) [rad, m], then their rates ``d<q>``, then the velocity commands
    ``u_<joint>`` [rad/s]; inputs ``v_<joint>``, the command rates
    [rad/s^2]; outputs the states.  (The torque plant,
    :meth:`flexmodel.core.Subsystem.to_statespace`, has states
    ``[d<e>; <e>]`` of the elastic coordinates only and inputs ``tau_<joint>``.)

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    control.StateSpace
        The named design plant.

    Raises
    ------
    ImportError
        Without python-control.
    ConfigurationError
        If the configuration is invalid.
    ParameterError
        If an angle or a parameter is invalid.
    """
    try:
        import control
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("design_statespace needs python-control: pip install control") from exc
    A, B = design_plant(sub, config, params)
    states, inputs = design_state_names(sub)
    n = A.shape[0]
    return control.ss(A, B, np.eye(n), np.zeros((n, B.shape[1])), states=states, inputs=inputs,
                      outputs=list(states))  # fmt: skip
