"""Nonlinear simulation of the full model (Eq. 1-2) in motion, for any robot.

The plant is the generated ``forward_dynamics`` (``qdd = M(q)^-1 (L tau -
h(q, qd) - dU/dq - g(q))``, a linear solve) with, at every joint, one of:

* ``"free"``: no actuator torque (``tau = 0``; gravity compensation optional);
* ``"servo"``: the velocity servo of Eq. (12), ``tau = Lambda (c - theta')``,
  continuous, with the command ``c = dtheta_ref(t) + k_pos (theta_ref(t) -
  theta)`` of a minimum-jerk point-to-point move (a position loop around the
  velocity servo);
* ``"law"``: the velocity servo driven by an outer law on one subsystem: its
  command ``u`` is a state of the design plant of Eq. (13), ``u' = v``, and
  ``v = -K (x - x_ref)`` (LQR or the structured law of Eq. 14) is evaluated at
  a fixed control period and held in between, as a sampled controller is;
  the gains are fixed or scheduled on the configuration;
* ``"hold"``: a stiff continuous PD, ``tau = kp (theta_0 - theta) - kd theta'``
  (the clamped-frequency check).

With ``gravity_compensation`` the joint torque adds ``g1(q)``, the gravity
torque on the joints at the current state (Eq. 3 assumes it).  Optional
Rayleigh damping of the elastic coordinates: ``D = alpha M_ee + beta K``.

Integration by ``casadi.integrator`` (CVODES; Adams with functional
iteration by default, BDF on request, tolerances exposed), one call per
control period with the outputs of that period on a fixed grid; a run with
no sampled law is one call over the whole output grid.

The pieces: the reference move (:mod:`~flexmodel.dynamics.minimum_jerk`), the
law's gains (:mod:`~flexmodel.dynamics.law_gains`), the plant
(:mod:`~flexmodel.dynamics.full_plant`) and the analysis of a run
(:mod:`~flexmodel.dynamics.residual`); their public names stay importable from
here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.control.plant import design_plant
from flexmodel.control.sampled import check_sampled_law
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Progress
from flexmodel.core.validation import check_scalar
from flexmodel.dynamics.full_plant import (
    design_state,
    joint_modes,
    law_reference,
    plant_ode,
    servo_ode,
)
from flexmodel.dynamics.law_gains import Gains, fixed_gains, scheduled_gains
from flexmodel.dynamics.minimum_jerk import MinimumJerk
from flexmodel.dynamics.residual import matrix_pencil, residual_modal_amplitudes

__all__ = [
    "MinimumJerk",
    "Gains",
    "fixed_gains",
    "scheduled_gains",
    "SimulationResult",
    "simulate_nonlinear",
    "residual_modal_amplitudes",
    "matrix_pencil",
    "servo_ode",
]


@dataclass(frozen=True)
class SimulationResult:
    """A simulated run: time [s], q [rad, m], qd, the commands u, energies [J].

    Parameters
    ----------
    model : Model
        The robot.
    t : ndarray
        Times [s].
    q : ndarray
        Coordinates at each time [rad, m].
    qd : ndarray
        Their rates [rad/s, m/s].
    u : ndarray
        The commands.
    energy : ndarray (N, 3)
        Kinetic, elastic and gravity energy [J].
    gain_notes : tuple of str, optional
        Where the scheduled gain was frozen.
    seconds : float, optional
        Wall time [s].
    """

    model: Model
    t: np.ndarray
    q: np.ndarray  # (N, n)
    qd: np.ndarray  # (N, n)
    u: np.ndarray  # (N, nj) velocity commands of the law's joints (0 elsewhere)
    energy: np.ndarray  # (N, 3): kinetic, elastic, gravity
    gain_notes: tuple[str, ...] = ()
    seconds: float = 0.0

    def coordinate(self, name: str) -> np.ndarray:
        """The history of coordinate ``name``.

        Parameters
        ----------
        name : str
            A coordinate of the model.

        Returns
        -------
        ndarray
            Its values at the output times [rad or m].
        """
        return self.q[:, self.model.coordinates.index(name)]

    @property
    def total_energy(self) -> np.ndarray:
        return self.energy.sum(axis=1)


def simulate_nonlinear(
    model: Model,
    duration: float,
    dt: float,
    params: Parameters | None = None,
    initial: Mapping[str, float] | None = None,
    initial_rates: Mapping[str, float] | None = None,
    modes: Mapping[str, str] | None = None,
    move: MinimumJerk | None = None,
    k_pos: float = 10.0,
    hold: Mapping[str, tuple[float, float]] | None = None,
    law_subsystem: str | None = None,
    gains: Gains | None = None,
    reference: Mapping[str, float] | None = None,
    reference_steps: Sequence[tuple[float, Mapping[str, float]]] | None = None,
    control_period: float | None = None,
    gravity_compensation: bool = True,
    gravity_deflection: bool = False,
    damping: tuple[float, float] = (0.0, 0.0),
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    progress: bool | None = None,
) -> SimulationResult:
    """Simulate the full nonlinear model.

    Parameters
    ----------
    model : Model
        The robot.
    duration : float
        Simulated time [s].
    dt : float
        Output step [s].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    initial : mapping, optional
        Coordinates [rad, m] set by name (after the gravity deflection, which they override).
    initial_rates : mapping, optional
        Their rates [rad/s, m/s] set by name.
    modes : mapping of str to {"free", "servo", "law", "hold"}, optional
        What drives each joint.  Default: "servo" for every joint with a servo gain, else
        "free"; the joints of ``law_subsystem`` are "law" when ``gains`` is given.
    move : MinimumJerk, optional
        Reference of the "servo" joints (all joints of the model, in chain order); default:
        hold the initial angles.
    k_pos : float, optional
        Position gain of the servos' reference tracking [1/s].
    hold : mapping of str to (float, float), optional
        ``(kp [N m/rad], kd [N m s/rad])`` of each "hold" joint.
    law_subsystem : str, optional
        The subsystem whose joints the law drives.
    gains : Gains, optional
        The law's gains (:func:`fixed_gains`, :func:`scheduled_gains`).
    reference : mapping of str to float, optional
        The law's reference angles by joint [rad].
    reference_steps : sequence of (float, mapping), optional
        ``[(t [s], {joint: rad}), ...]``: a staircase reference of the sampled law instead (a
        shaped command: the impulses of an input shaper convolved with a step).
    control_period : float, optional
        Sampling period of the law [s] (default ``dt``); 0 evaluates a law with fixed gains
        continuously (the comparison with the linear loop).
    gravity_compensation : bool, optional
        Add the gravity torque of Eq. (3) to the joints (default True).
    gravity_deflection : bool, optional
        Start from the static gravity deflection ``e0`` (default False).
    damping : (float, float), optional
        Rayleigh damping ``(alpha [1/s], beta [s])`` of the elastic coordinates.
    rtol : float, optional
        Relative tolerance of CVODES, in (0, 1).
    atol : float, optional
        Absolute tolerance of CVODES, in (0, 1).
    method : {"adams", "bdf"}, optional
        CVODES' method.
    progress : bool, optional
        Progress on stderr (default: for runs expected to take long).

    Returns
    -------
    SimulationResult
        Times [s], coordinates [rad, m], rates, commands and energies [J].

    Raises
    ------
    ConfigurationError
        If a value is out of range, a joint mode or name is unknown, a "law" joint has no gains,
        or the sampled law is unstable at its period.
    NumericalError
        If the integration fails or produces non-finite values.
    """
    dur = check_scalar(duration, "duration", "s")
    step = check_scalar(dt, "dt", "s")
    if not (dur > 0 and 0 < step <= dur and dur / step <= 2e6):
        raise ConfigurationError(
            f"need duration > 0 s and 0 < dt <= duration, at most 2e6 steps; got {dur} s, {step} s"
        )
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not 0 < v < 1:
            raise ConfigurationError(f"{name} must be in (0, 1), got {v}")
    if method not in ("adams", "bdf"):
        raise ConfigurationError(f"method must be 'adams' or 'bdf', got {method!r}")
    p = model.pvec(params)
    nj, n = len(model.joints), len(model.coordinates)
    jmodes = joint_modes(model, modes, law_subsystem if gains is not None else None)
    law_joints = [j for j in model.joints if jmodes[j] == "law"]
    if law_joints and gains is None:
        raise ConfigurationError("joints in mode 'law' need gains (fixed_gains or scheduled_gains)")
    # initial state
    q0 = np.zeros(n)
    q0[:nj] = model.theta({j: v for j, v in (initial or {}).items() if j in model.joints})
    if gravity_deflection:
        for s in model.subsystem_names:
            sub = model.subsystem(s)
            e0 = np.array(sub.e0(q0[:nj], p)).ravel()
            for c, v in zip(sub.coordinates[sub.n_joints :], e0):
                q0[model.coordinates.index(c)] = v
    qd0 = np.zeros(n)
    for src, dst, unit in ((initial, q0, "rad or m"), (initial_rates, qd0, "rad/s or m/s")):
        for c, v in (src or {}).items():
            if c not in model.coordinates:
                raise ConfigurationError(
                    f"{c!r} is not a coordinate of model {model.name} "
                    f"({', '.join(model.coordinates)})"
                )
            dst[model.coordinates.index(c)] = check_scalar(v, c, unit)
    if move is not None and len(move.start) != nj:
        raise ConfigurationError(f"a move gives all {nj} joint angles of model {model.name}")
    ref_move = move or MinimumJerk(tuple(q0[:nj]), tuple(q0[:nj]), 0.0, 1.0)
    continuous = control_period == 0
    if continuous and (gains is None or gains.fixed is None):
        raise ConfigurationError("control_period = 0 (a continuous law) needs fixed gains")
    cont = None
    if continuous and gains is not None and gains.fixed is not None:
        cont = (gains.sub, gains.fixed, law_reference(model, gains.sub, reference, p))
    F = plant_ode(model, jmodes, ref_move, k_pos, hold or {}, gravity_compensation, damping, cont)
    x = np.concatenate([q0, qd0, np.zeros(nj)])
    tgrid = step * np.arange(int(round(dur / step)) + 1)
    Tc = step if not control_period else check_scalar(control_period, "control_period", "s")
    if law_joints and not continuous:
        k = max(1, int(round(Tc / step)))
        Tc = k * step
        if gains is not None:
            _check_sampling(model, gains, q0[:nj], params, Tc)
    else:
        k = len(tgrid) - 1
    opts: dict[str, Any] = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000}
    if method == "adams":
        opts.update(linear_multistep_method="adams", nonlinear_solver_iteration="functional")
    integ = ca.integrator("period", "cvodes", F, 0.0, step * np.arange(1, k + 1), opts)
    out = [x.copy()]
    notes: list[str] = []
    t0 = time.perf_counter()
    show = progress if progress is not None else (len(tgrid) > 20000 and bool(law_joints))
    bar = Progress(len(tgrid) - 1, "simulate_nonlinear", unit="step", enabled=show)
    law_sub = gains.sub if (gains is not None and not continuous) else None
    steps = _reference_steps(model, law_sub, reference, reference_steps, p)
    pos = 0
    while pos < len(tgrid) - 1:
        vcmd = np.zeros(nj)
        if law_sub is not None and gains is not None:
            x_ref = next(xr for ts, xr in reversed(steps) if ts <= tgrid[pos] + 1e-12)
            xs = design_state(model, law_sub, x, p)
            K, note = gains.gain(x[:nj])
            notes.append(note)
            vs = -K @ (xs - x_ref)
            for jj, j in enumerate(law_sub.joints):
                vcmd[model.joints.index(j)] = vs[jj]
        P = np.concatenate([p, vcmd, [tgrid[pos]]])
        try:
            res = integ(x0=x, p=P)
        except RuntimeError as exc:
            raise NumericalError(
                f"the integrator failed at t = {tgrid[pos]:.6g} s: {exc}"
            ) from None
        xs_ = np.array(res["xf"])
        take = min(k, len(tgrid) - 1 - pos)
        for col in range(take):
            out.append(xs_[:, col])
        x = xs_[:, take - 1]
        pos += take
        bar.update(take)
    bar.close()
    X = np.array(out)
    if not np.all(np.isfinite(X)):
        raise NumericalError("the simulation produced non-finite values")
    q, qd, u = X[:, :n], X[:, n : 2 * n], X[:, 2 * n :]
    E = model.function("energy").map(len(X), "serial")
    T, U, V = E(q.T, qd.T, np.repeat(p[:, None], len(X), axis=1))
    energy = np.stack([np.array(T).ravel(), np.array(U).ravel(), np.array(V).ravel()], axis=1)
    return SimulationResult(model, tgrid, q, qd, u, energy, tuple(notes), time.perf_counter() - t0)


def _check_sampling(
    model: Model, gains: Gains, theta: np.ndarray, params: Parameters | None, period: float
) -> None:
    """Refuse a law period the linearised sampled loop at the start cannot take."""
    A, B = design_plant(gains.sub, theta, params)
    K = gains.fixed if gains.fixed is not None else gains.gain(theta)[0]
    angles = ", ".join(f"{j} = {math.degrees(float(t)):g} deg" for j, t in zip(model.joints, theta))
    check_sampled_law(A, B, K, period, f"{gains.law} on {gains.sub.name} at ({angles})")


def _reference_steps(  # type: ignore[no-untyped-def]
    model: Model, sub: Subsystem | None, reference, steps, p: np.ndarray
) -> list[tuple[float, np.ndarray]]:
    if sub is None:
        return []
    if steps is None:
        return [(-math.inf, law_reference(model, sub, reference, p))]
    out = [(-math.inf, law_reference(model, sub, {}, p))]
    for t, ref in sorted(steps, key=lambda s: s[0]):
        out.append((check_scalar(t, "reference step time", "s"), law_reference(model, sub, ref, p)))
    return out
