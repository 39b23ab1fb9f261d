"""Nonlinear simulation of the full model (Eq. 1-2) in motion, for any robot.

(Over 500 lines because the plant, its joint modes, the sampled law with its
gain schedule and the integration loop are one piece: each needs the state
layout of the others.)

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
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from flexmodel.analysis.lines import Line, distance_to_lines
from flexmodel.control.loop import closed_loop
from flexmodel.control.plant import design_plant
from flexmodel.control.sampled import check_sampled_law
from flexmodel.control.weights import Weights, default_weights
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Model, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Progress
from flexmodel.core.validation import check_angle, check_scalar
from flexmodel.numerics.continuation import wrap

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

MODES = ("free", "servo", "law", "hold")


@dataclass(frozen=True)
class MinimumJerk:
    """Joint-space point-to-point move ``start -> end`` [rad] over ``[t0, t0 + T]`` [s].

    ``theta(t) = start + (end - start) s(tau)``, ``s = 10 tau^3 - 15 tau^4 + 6
    tau^5``, ``tau = (t - t0) / T`` clipped to [0, 1]: zero velocity and
    acceleration at both ends.

    Parameters
    ----------
    start : tuple of float
        Joint angles at the start [rad].
    end : tuple of float
        Joint angles at the end [rad].
    t0 : float, optional
        Start time [s].
    T : float, optional
        Duration [s], > 0.

    Raises
    ------
    ConfigurationError
        If ``start`` and ``end`` differ in length or ``T <= 0``.
    """

    start: tuple[float, ...]
    end: tuple[float, ...]
    t0: float = 0.0
    T: float = 1.0

    def __post_init__(self) -> None:
        if len(self.start) != len(self.end):
            raise ConfigurationError("start and end of a move need the same number of joints")
        if not (self.T > 0 and math.isfinite(self.T)):
            raise ConfigurationError(f"the duration of a move must be > 0 s, got {self.T}")

    def expr(self, t: Any) -> tuple[Any, Any]:
        """(theta_ref, dtheta_ref) as CasADi expressions of ``t``.

        Parameters
        ----------
        t : casadi.SX or casadi.MX
            Time [s].

        Returns
        -------
        theta_ref : casadi.SX or casadi.MX
            The reference angles [rad].
        dtheta_ref : casadi.SX or casadi.MX
            Their rates [rad/s].
        """
        tau = ca.fmin(ca.fmax((t - self.t0) / self.T, 0), 1)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        ds = 30 * tau**2 * (1 - tau) ** 2 / self.T
        a, b = ca.DM(self.start), ca.DM(self.end)
        return a + (b - a) * s, (b - a) * ds

    def __call__(self, t: np.ndarray) -> np.ndarray:
        tau = np.clip((np.asarray(t, float) - self.t0) / self.T, 0, 1)
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        a, b = np.asarray(self.start), np.asarray(self.end)
        return a + (b - a) * s[..., None]


@dataclass
class Gains:
    """Gains ``K(config)`` of a law on one subsystem; ``gain(theta)`` -> (K, note).

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    law : str
        ``"lqr"`` or ``"structured"``.
    fixed : ndarray, optional
        A fixed gain (None: scheduled).
    interpolants : list, optional
        The scheduled gain's ``casadi.interpolant`` per entry.
    plane : Plane, optional
        The schedule's plane.
    lines : list of Line, optional
        The singular lines the gain freezes near.
    freeze_rad : float, optional
        The freezing band's half-width [rad].
    grid_not_stabilizable : list of (float, float), optional
        Grid nodes where no gain stabilises the plant [rad].
    _held : ndarray, optional
        Internal: the last scheduled gain outside the freezing band.
    """

    sub: Subsystem
    law: str
    fixed: np.ndarray | None = None
    interpolants: list[Any] = field(default_factory=list)
    plane: Plane | None = None
    lines: list[Line] = field(default_factory=list)
    freeze_rad: float = 0.0
    grid_not_stabilizable: list[tuple[float, float]] = field(default_factory=list)
    _held: np.ndarray | None = None

    def gain(self, theta: np.ndarray) -> tuple[np.ndarray, str]:
        """The gain at the joint vector ``theta``.

        Parameters
        ----------
        theta : ndarray
            The joint vector [rad].

        Returns
        -------
        K : ndarray
            The gain there.
        note : str
            ``"fixed"``, ``"scheduled"`` or ``"frozen"``.
        """
        if self.fixed is not None:
            return self.fixed, "fixed"
        assert self.plane is not None
        a, b = (float(theta[i]) for i in self.plane.index)
        near = bool(self.lines) and distance_to_lines(self.lines, a, b) < self.freeze_rad
        if near and self._held is not None:
            return self._held, "frozen"
        K = np.array([[float(f([wrap(a), wrap(b)])) for f in row] for row in self.interpolants])
        if not near:
            self._held = K
        return K, "scheduled"


def fixed_gains(
    sub: Subsystem,
    config: Any,
    params: Parameters | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
) -> Gains:
    """The gain of ``law`` designed at one configuration, held for the whole run.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    config : mapping or sequence
        Where the gain is designed [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law.
    weights : Weights, optional
        The LQ weights (default: Bryson's rule).

    Returns
    -------
    Gains
        The fixed gain.

    Raises
    ------
    ConfigurationError
        If ``law`` is unknown or the plant is not stabilisable there.
    """
    loop = closed_loop(sub, config, params, law, weights)
    if not loop.stabilizable or loop.gain is None:
        raise ConfigurationError(
            f"no {law} gain at the design configuration: the plant is not stabilisable there"
        )
    return Gains(sub, law, fixed=loop.gain.K)


def scheduled_gains(
    sub: Subsystem,
    box: tuple[tuple[float, float], tuple[float, float]],
    params: Parameters | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
    step_deg: float = 1.0,
    lines: list[Line] | None = None,
    freeze_deg: float = 1.5,
    plane: Plane | None = None,
) -> Gains:
    """Gains on a grid of the plane's box ``((a_lo, a_hi), (b_lo, b_hi))`` [rad], interpolated.

    ``casadi.interpolant`` (linear) over the grid; grid nodes where the plant
    is not stabilisable are reported and filled from their nearest
    stabilisable neighbour along ``b``.  Near a singular line the gain jumps
    (the paper's discontinuous gains), and interpolating across the line would
    blend the two sides: within ``freeze_deg`` of a line (``lines``) the gain
    is frozen at its last value outside that band -- the gain of the side
    the arm comes from -- until the arm leaves the band on the other side.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    box : ((float, float), (float, float))
        The plane's box ``((a_lo, a_hi), (b_lo, b_hi))`` [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law.
    weights : Weights, optional
        The LQ weights (default: Bryson's rule).
    step_deg : float, optional
        Grid spacing [deg].
    lines : list of Line, optional
        The singular lines to freeze the gain near.
    freeze_deg : float, optional
        The freezing band's half-width [deg].
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    Gains
        The scheduled gains.

    Raises
    ------
    ConfigurationError
        If the grid is too large.
    NumericalError
        If a row of the grid has no stabilisable node.
    """
    plane = sub.model.plane() if plane is None else plane
    h = math.radians(step_deg)
    ga = np.arange(box[0][0] - h, box[0][1] + 2 * h, h)
    gb = np.arange(box[1][0] - h, box[1][1] + 2 * h, h)
    if len(ga) * len(gb) > 40_000:
        raise ConfigurationError("the gain-scheduling grid is too large: use a coarser step_deg")
    w = default_weights(sub, params) if weights is None else weights
    Ks = np.full((len(ga), len(gb)), np.nan, dtype=object)
    bad: list[tuple[float, float]] = []
    for i, a in enumerate(ga):
        for j, b in enumerate(gb):
            loop = closed_loop(sub, plane.theta(a, b), params, law, w)
            if loop.stabilizable and loop.gain is not None:
                Ks[i, j] = loop.gain.K
            else:
                bad.append((float(a), float(b)))
    for i in range(len(ga)):
        for j in range(len(gb)):
            if not isinstance(Ks[i, j], np.ndarray):
                good = [jj for jj in range(len(gb)) if isinstance(Ks[i, jj], np.ndarray)]
                if not good:
                    raise NumericalError("no stabilisable node in a row of the gain grid")
                Ks[i, j] = Ks[i, min(good, key=lambda jj: abs(jj - j))]
    nj, n = Ks[0, 0].shape
    interps = []
    for r in range(nj):
        row = []
        for c in range(n):
            vals = np.array([[Ks[i, j][r, c] for j in range(len(gb))] for i in range(len(ga))])
            row.append(ca.interpolant(f"K_{r}_{c}", "linear", [ga, gb], vals.ravel(order="F")))
        interps.append(row)
    return Gains(
        sub,
        law,
        interpolants=interps,
        plane=plane,
        lines=list(lines or []),
        freeze_rad=math.radians(freeze_deg),
        grid_not_stabilizable=bad,
    )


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
    joint_modes = _joint_modes(model, modes, law_subsystem if gains is not None else None)
    law_joints = [j for j in model.joints if joint_modes[j] == "law"]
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
        cont = (gains.sub, gains.fixed, _law_reference(model, gains.sub, reference, p))
    F = _plant(model, joint_modes, ref_move, k_pos, hold or {}, gravity_compensation, damping, cont)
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
            xs = _design_state(model, law_sub, x, p)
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
    modes = _joint_modes(model, None, None)
    dae = _plant(model, modes, move, 10.0, {}, True, (0.0, 0.0))
    p = model.Params().vector()
    nj = len(model.joints)
    P = ca.vertcat(ca.DM(p), ca.DM.zeros(nj), 0.0)
    f = ca.Function("rhs", [dae["t"], dae["x"]], [ca.substitute(dae["ode"], dae["p"], P)])
    x0 = np.zeros(dae["x"].shape[0])
    x0[:nj] = model.theta(initial)
    return f, x0


def _joint_modes(
    model: Model, modes: Mapping[str, str] | None, law_sub: str | None
) -> dict[str, str]:
    out = {}
    law_joints = set(model.subsystem(law_sub).joints) if law_sub else set()
    for e in model.metadata.joints:
        j = e.name
        out[j] = "law" if j in law_joints else ("servo" if e.servo_gain is not None else "free")
    for j, mode in (modes or {}).items():
        if j not in out:
            raise ConfigurationError(f"{j!r} is not a joint of model {model.name}")
        if mode not in MODES:
            raise ConfigurationError(f"joint mode must be one of {', '.join(MODES)}, got {mode!r}")
        out[j] = mode
    for j, mode in out.items():
        if mode in ("servo", "law"):
            if model.metadata.joint(j).servo_gain is None:
                raise ConfigurationError(f"joint {j!r} has no servo_gain: mode {mode!r} needs one")
    return out


def _plant(model, joint_modes, move, k_pos, hold, gravity_comp, damping, law=None):  # type: ignore[no-untyped-def]
    """The ODE: x = [q, qd, u], parameters [p, v, t0] (t0: start of the period).

    ``law = (sub, K, x_ref)``: the law evaluated continuously inside the ODE
    (``v = -K (x - x_ref)``, fixed gains) instead of sampled.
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


def _check_sampling(
    model: Model, gains: Gains, theta: np.ndarray, params: Parameters | None, period: float
) -> None:
    """Refuse a law period the linearised sampled loop at the start cannot take."""
    A, B = design_plant(gains.sub, theta, params)
    K = gains.fixed if gains.fixed is not None else gains.gain(theta)[0]
    angles = ", ".join(f"{j} = {math.degrees(float(t)):g} deg" for j, t in zip(model.joints, theta))
    check_sampled_law(A, B, K, period, f"{gains.law} on {gains.sub.name} at ({angles})")


def _design_state(model: Model, sub: Subsystem, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """x = [q_sub; q_sub'; u_sub] of the design plant, elastic parts from e0."""
    nj, n = len(model.joints), len(model.coordinates)
    idx = [model.coordinates.index(c) for c in sub.coordinates]
    qs = x[idx].copy()
    e0 = np.array(sub.e0(x[:nj], p)).ravel()
    qs[sub.n_joints :] -= e0
    qds = x[[n + i for i in idx]]
    us = np.array([x[2 * n + model.joints.index(j)] for j in sub.joints])
    return np.concatenate([qs, qds, us])


def _reference_steps(  # type: ignore[no-untyped-def]
    model: Model, sub: Subsystem | None, reference, steps, p: np.ndarray
) -> list[tuple[float, np.ndarray]]:
    if sub is None:
        return []
    if steps is None:
        return [(-math.inf, _law_reference(model, sub, reference, p))]
    out = [(-math.inf, _law_reference(model, sub, {}, p))]
    for t, ref in sorted(steps, key=lambda s: s[0]):
        out.append(
            (check_scalar(t, "reference step time", "s"), _law_reference(model, sub, ref, p))
        )
    return out


def _law_reference(
    model: Model, sub: Subsystem | None, reference: Mapping[str, float] | None, p: np.ndarray
) -> np.ndarray:
    assert sub is not None
    nq = len(sub.coordinates)
    x_ref = np.zeros(2 * nq + sub.n_joints)
    for j, v in (reference or {}).items():
        if j not in sub.joints:
            raise ConfigurationError(f"the law's reference names {j!r}, not a joint of {sub.name}")
        x_ref[sub.joints.index(j)] = check_angle(j, v)
    return x_ref


# ---------------------------------------------------------------------------
# Analysis of a run
# ---------------------------------------------------------------------------


def residual_modal_amplitudes(
    result: SimulationResult, subsystem: str, params: Parameters | None = None
) -> dict[str, float]:
    """Amplitude of each clamped mode of ``subsystem`` at the end of the run [m (mass-normalised)].

    The deflection from the gravity deflection at the final configuration is
    projected on the clamped modes there, ``eta = Phi^T M22 (e - e0)``; the
    amplitude of mode ``i`` is ``sqrt(eta_i^2 + (eta_i' / omega_i)^2)``
    (sqrt(kg) m: the mass-normalised modal coordinate).

    Parameters
    ----------
    result : SimulationResult
        A run.
    subsystem : str
        The subsystem whose clamped modes are measured.
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict of str to float
        ``{"mode i": amplitude}`` [sqrt(kg) m].
    """
    model = result.model
    sub = model.subsystem(subsystem)
    nj = len(model.joints)
    p = model.pvec(params)
    qf, qdf = result.q[-1], result.qd[-1]
    th = qf[:nj]
    idx = [model.coordinates.index(c) for c in sub.coordinates[sub.n_joints :]]
    e = qf[idx] - np.array(sub.e0(th, p)).ravel()
    amp = sub.modal_amplitudes(th, e, qdf[idx], params)
    return {f"mode {i + 1}": float(a) for i, a in enumerate(amp)}


def matrix_pencil(y: np.ndarray, dt: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [rad/s] and damping ratios of a sum of damped sinusoids (matrix pencil).

    Hua and Sarkar (1990): Hankel matrix of ``y`` (samples ``dt`` apart),
    truncated SVD of rank ``2 order``, the poles ``z = exp(s dt)`` as the
    eigenvalues of the pencil of its shifted bases; returns the ``order``
    conjugate pairs with positive imaginary part, ascending in frequency.

    Parameters
    ----------
    y : ndarray
        The samples.
    dt : float
        Their spacing [s].
    order : int
        The number of damped sinusoids.

    Returns
    -------
    omega : ndarray
        Natural frequencies [rad/s].
    zeta : ndarray
        Damping ratios [-].

    Raises
    ------
    ConfigurationError
        If there are fewer than ``8 order`` samples.
    """
    y = np.asarray(y, float)
    N = len(y)
    L = N // 2
    if N < 8 * order:
        raise ConfigurationError(f"need at least {8 * order} samples, got {N}")
    H = scipy.linalg.hankel(y[: N - L], y[N - L - 1 :])
    U, S, Vt = np.linalg.svd(H, full_matrices=False)
    r = 2 * order
    V = Vt[:r].T
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    s = np.log(z.astype(complex)) / dt
    s = s[s.imag > 0]
    s = s[np.argsort(s.imag)]
    w = np.abs(s)
    return w, -s.real / w
