"""The plant of the nonlinear simulation: the full model's ODE with every joint's mode.

The generated ``forward_dynamics`` (``qdd = M(q)^-1 (L tau - h(q, qd) - dU/dq
- g(q))``) with, at each joint, one of :data:`JOINT_MODES` (the list in
:mod:`flexmodel.dynamics.nonlinear`): :func:`joint_modes` assigns them,
:func:`plant_ode` forms the ODE on ``x = [q; qd; u]``, :func:`servo_ode` the
servo-only right-hand side for external integrators, and
:func:`design_state` and :func:`law_reference` move between the full state
and the design plant of a law's subsystem.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.validation import check_angle
from flexmodel.dynamics.minimum_jerk import MinimumJerk

__all__ = [
    "JOINT_MODES",
    "joint_modes",
    "plant_ode",
    "servo_ode",
    "design_state",
    "law_reference",
]

#: The modes of a joint in a run.
JOINT_MODES = ("free", "servo", "law", "hold")


def joint_modes(
    model: Model, modes: Mapping[str, str] | None, law_sub: str | None
) -> dict[str, str]:
    """The mode of every joint of a run (module docstring of :mod:`flexmodel.dynamics.nonlinear`).

    By default a joint of the law's subsystem is ``"law"``, another joint with a
    servo gain ``"servo"``, one without ``"free"``; ``modes`` replaces any of them.

    Parameters
    ----------
    model : Model
        The robot.
    modes : mapping of str to str or None
        Joint modes replacing the defaults, each one of :data:`JOINT_MODES`.
    law_sub : str or None
        The subsystem the law drives (None: no law).

    Returns
    -------
    dict of str to str
        ``{joint: mode}`` for every joint of the model.

    Raises
    ------
    ConfigurationError
        If a name is not a joint, a mode is unknown, or a servo or law joint has no
        servo gain.
    """
    out = {}
    law_joints = set(model.subsystem(law_sub).joints) if law_sub else set()
    for e in model.metadata.joints:
        j = e.name
        out[j] = "law" if j in law_joints else ("servo" if e.servo_gain is not None else "free")
    for j, mode in (modes or {}).items():
        if j not in out:
            raise ConfigurationError(f"{j!r} is not a joint of model {model.name}")
        if mode not in JOINT_MODES:
            raise ConfigurationError(
                f"joint mode must be one of {', '.join(JOINT_MODES)}, got {mode!r}"
            )
        out[j] = mode
    for j, mode in out.items():
        if mode in ("servo", "law"):
            if model.metadata.joint(j).servo_gain is None:
                raise ConfigurationError(f"joint {j!r} has no servo_gain: mode {mode!r} needs one")
    return out


def plant_ode(model, joint_modes, move, k_pos, hold, gravity_comp, damping, law=None):  # type: ignore[no-untyped-def]
    """The ODE of the full model in motion: x = [q, qd, u], parameters [p, v, t0].

    ``t0`` is the start of the control period (the ODE's time ``t`` runs from 0 in
    each period); ``v`` the held command rates of the joints in mode ``"law"``.

    Parameters
    ----------
    model : Model
        The robot.
    joint_modes : mapping of str to str
        Every joint's mode (:func:`joint_modes`).
    move : MinimumJerk
        The servos' reference (and the start a ``"hold"`` joint holds).
    k_pos : float
        Gain of the position loop around a velocity servo [1/s].
    hold : mapping of str to (float, float)
        ``(kp, kd)`` of each ``"hold"`` joint [N m/rad, N m s/rad].
    gravity_comp : bool
        Add the gravity torque ``g1(q)`` at the joints.
    damping : (float, float)
        Rayleigh damping ``(alpha, beta)`` of the elastic coordinates [1/s, s].
    law : (Subsystem, ndarray, ndarray), optional
        ``(sub, K, x_ref)``: the law evaluated continuously inside the ODE
        (``v = -K (x - x_ref)``, fixed gains) instead of sampled.

    Returns
    -------
    dict
        The ``casadi.integrator`` problem: ``x``, ``p``, ``t`` and ``ode`` (SX).

    Raises
    ------
    ConfigurationError
        If a ``"hold"`` joint has no ``(kp, kd)``.
    """
    nj, n = len(model.joints), len(model.coordinates)
    q, qd, u = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("u", nj)
    p = ca.SX.sym("p", len(model.Params.NAMES))
    v, tp = ca.SX.sym("v", nj), ca.SX.sym("t0")
    t = ca.SX.sym("t")
    th, dth = q[:nj], qd[:nj]
    g1 = model.function("g_full")(q, p)[:nj]
    lam = model.servo_gains([j for j in model.joints if joint_modes[j] in ("servo", "law")], p)
    ref, dref = move.expr(tp + t)
    taus = []
    k = 0
    for i, j in enumerate(model.joints):
        mode = joint_modes[j]
        if mode == "servo":
            c = dref[i] + k_pos * (ref[i] - th[i])
            tau = lam[k] * (c - dth[i])
            k += 1
        elif mode == "law":
            tau = lam[k] * (u[i] - dth[i])
            k += 1
        elif mode == "hold":
            if j not in hold:
                raise ConfigurationError(f"joint {j!r} in mode 'hold' needs (kp, kd)")
            kp, kd = hold[j]
            tau = kp * (move.start[i] - th[i]) - kd * dth[i]
        else:
            tau = 0
        if gravity_comp:
            tau = tau + g1[i]
        taus.append(tau)
    qdd = model.function("forward_dynamics")(q, qd, ca.vertcat(*taus), p)
    alpha, beta = damping
    if alpha or beta:
        M = model.function("M_full")(q, p)
        K = model.function("K_full")(th, p)
        D = alpha * M[nj:, nj:] + beta * K[nj:, nj:]
        f = ca.vertcat(ca.SX(nj, 1), D @ qd[nj:])
        qdd = qdd - ca.solve(M, f)
    vv = v
    if law is not None:
        sub, Kc, xr = law
        idx = [model.coordinates.index(c) for c in sub.coordinates]
        qs = q[idx] - ca.vertcat(ca.SX(sub.n_joints, 1), sub.e0(th, p))
        xs = ca.vertcat(qs, qd[idx], *[u[model.joints.index(j)] for j in sub.joints])
        vs = -ca.DM(Kc) @ (xs - ca.DM(xr))
        parts = [0] * nj
        for jj, j in enumerate(sub.joints):
            parts[model.joints.index(j)] = vs[jj]
        vv = ca.vertcat(*parts)
    udot = ca.vertcat(
        *[vv[i] if joint_modes[j] == "law" else 0 for i, j in enumerate(model.joints)]
    )
    dae = {
        "x": ca.vertcat(q, qd, u),
        "p": ca.vertcat(p, v, tp),
        "t": t,
        "ode": ca.vertcat(qd, qdd, udot),
    }
    return dae


def servo_ode(model: Model, move: MinimumJerk, initial: Mapping[str, float]):  # type: ignore[no-untyped-def]
    """(f(t, x) CasADi Function, x0) of the servo-only plant, for external integrators.

    Parameters
    ----------
    model : Model
        The robot.
    move : MinimumJerk
        The servos' reference.
    initial : mapping
        Initial joint angles [rad].

    Returns
    -------
    f : casadi.Function
        ``f(t, x)``, the state's derivative.
    x0 : ndarray
        The initial state.
    """
    modes = joint_modes(model, None, None)
    dae = plant_ode(model, modes, move, 10.0, {}, True, (0.0, 0.0))
    p = model.Params().vector()
    nj = len(model.joints)
    P = ca.vertcat(ca.DM(p), ca.DM.zeros(nj), 0.0)
    f = ca.Function("rhs", [dae["t"], dae["x"]], [ca.substitute(dae["ode"], dae["p"], P)])
    x0 = np.zeros(dae["x"].shape[0])
    x0[:nj] = model.theta(initial)
    return f, x0


def design_state(model: Model, sub: Subsystem, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The design-plant state ``[q_sub; q_sub'; u_sub]`` of a full state, elastic parts from e0.

    Parameters
    ----------
    model : Model
        The robot.
    sub : Subsystem
        The subsystem of the design plant.
    x : ndarray
        The full state ``[q; qd; u]`` [rad, m, rad/s, m/s, rad/s].
    p : ndarray
        The parameter vector (METADATA order, SI units).

    Returns
    -------
    ndarray (2 nq + nj,)
        The subsystem's coordinates (elastic ones measured from the gravity deflection
        ``e0``), their rates and its joints' commands.
    """
    nj, n = len(model.joints), len(model.coordinates)
    idx = [model.coordinates.index(c) for c in sub.coordinates]
    qs = x[idx].copy()
    e0 = np.array(sub.e0(x[:nj], p)).ravel()
    qs[sub.n_joints :] -= e0
    qds = x[[n + i for i in idx]]
    us = np.array([x[2 * n + model.joints.index(j)] for j in sub.joints])
    return np.concatenate([qs, qds, us])


def law_reference(
    model: Model, sub: Subsystem | None, reference: Mapping[str, float] | None, p: np.ndarray
) -> np.ndarray:
    """The law's reference state on the design plant: the given joint angles, the rest 0.

    Parameters
    ----------
    model : Model
        The robot.
    sub : Subsystem
        The law's subsystem (not None).
    reference : mapping of str to float or None
        ``{joint: angle [rad]}`` of some of the subsystem's joints.
    p : ndarray
        The parameter vector (unused; the signature of the callers).

    Returns
    -------
    ndarray (2 nq + nj,)
        ``x_ref`` of the design plant ``[q; q'; u]``.

    Raises
    ------
    ConfigurationError
        If a name is not a joint of the subsystem.
    ParameterError
        If an angle is not finite.
    """
    assert sub is not None
    nq = len(sub.coordinates)
    x_ref = np.zeros(2 * nq + sub.n_joints)
    for j, v in (reference or {}).items():
        if j not in sub.joints:
            raise ConfigurationError(f"the law's reference names {j!r}, not a joint of {sub.name}")
        x_ref[sub.joints.index(j)] = check_angle(j, v)
    return x_ref
