"""Output feedback in the nonlinear model: LQG, the LQR acting on a Kalman estimate.

The full nonlinear model of :mod:`flexmodel.dynamics.nonlinear` with the first
joint's subsystem under a sampled law ``v = -K (x_hat - x_ref)``, where ``x_hat``
is the estimate of the design state ``x = [q; q'; u]`` by the steady-state
Kalman filter of :func:`flexmodel.control.kalman` running on the measured outputs::

    y_k = C x(t_k) + D v_(k-1) + n_k,      n_k ~ N(0, diag(sd^2)), seeded

(``x(t_k)`` the true design state: the elastic coordinates from the static
deflection ``e0``, as the gauges are zeroed there).  The filter's ODE
``x_hat' = A x_hat + B v + L (y - C x_hat - D v)`` is integrated exactly over each
control period with ``v`` and ``y`` held (:func:`flexmodel.control.discrete_filter`);
the measurement noise of standard deviation ``sd`` per sample is the density
``V = sd^2 T`` of the continuous design (:func:`flexmodel.control.measurement_psd`).
The gains are fixed at the start, or scheduled over the box of the move (the
law's by :func:`flexmodel.dynamics.scheduled_gains`, the filter's by
:func:`flexmodel.control.scheduled_filter`, its model ``A`` and ``B`` at the
current configuration; the other joints' angles come from their encoders).

:func:`simulate_lqg` runs it; :func:`compare_lqg` runs the same scenario under
full-state LQR and reports the differences.  (The integration loop mirrors that
of :func:`flexmodel.dynamics.simulate_nonlinear`, whose plant it shares.)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.analysis.singular import singular_lines
from flexmodel.control.estimation import (
    STATE_PSD,
    TORQUE_PSD,
    KalmanResult,
    kalman,
    measurement_psd,
    process_noise,
)
from flexmodel.control.filter_schedule import ScheduledFilter, discrete_filter, scheduled_filter
from flexmodel.control.plant import design_plant
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Model, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.sensors import Sensor, output_matrices, parse_sensors
from flexmodel.core.validation import check_integer, check_scalar
from flexmodel.dynamics.full_plant import design_state, joint_modes, law_reference, plant_ode
from flexmodel.dynamics.nonlinear import (
    Gains,
    MinimumJerk,
    SimulationResult,
    fixed_gains,
    residual_modal_amplitudes,
    scheduled_gains,
)
from flexmodel.dynamics.scenarios import MOVE_TIME, law_subsystem

__all__ = ["LQGRun", "sensor_outputs", "simulate_lqg", "compare_lqg"]

#: ``outputs(theta, A, B) -> (C, D)``: the sensors' output matrices on the design
#: state at the joint vector ``theta`` [rad] (A, B: the design plant there).
Outputs = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def sensor_outputs(
    sub: Subsystem, sensors: Sequence[str | Sensor], params: Parameters | None = None
) -> tuple[Outputs, tuple[Sensor, ...]]:
    """The ``outputs(theta, A, B) -> (C, D)`` of a sensor set on the design state, and the parsed sensors.

    With ``y = Cq q + Cv q' + Ca q''`` (:func:`flexmodel.core.sensors.output_matrices`)
    and ``q'' = A_2 x + B_2 v`` the acceleration rows of the design plant:
    ``C = [Cq, Cv, 0] + Ca A_2`` and ``D = Ca B_2``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem of the law.
    sensors : sequence of str or Sensor
        The sensors (specs such as ``coord:theta1``, ``strain:link2:y``).
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    outputs : callable
        ``outputs(theta, A, B) -> (C, D)``.
    parsed : tuple of Sensor
        The sensors (their ``noise_sd`` and ``unit``).

    Raises
    ------
    ConfigurationError
        If a spec is invalid or the set is empty.
    """
    parsed = parse_sensors(sensors, sub.model)
    if not parsed:
        raise ConfigurationError("LQG needs at least one sensor")
    nq, nj = len(sub.coordinates), sub.n_joints

    def outputs(theta: np.ndarray, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Cq, Cv, Ca = output_matrices(sub, parsed, theta, params)
        C = np.hstack([Cq, Cv, np.zeros((len(parsed), nj))]) + Ca @ A[nq : 2 * nq]
        return C, Ca @ B[nq : 2 * nq]

    return outputs, parsed


@dataclass(frozen=True)
class LQGRun:
    """A run under LQG.

    Parameters
    ----------
    result : SimulationResult
        The run.
    t_control : ndarray (K,)
        The control instants [s].
    measured : ndarray (K, ny)
        The measured outputs there (with noise).
    estimate : ndarray (K, n)
        The filter's estimate of the design state (before the update at that instant).
    state : ndarray (K, n)
        The true design state there.
    gains : Gains
        The law's gains.
    filter : KalmanResult
        The filter designed at the start.
    """

    result: SimulationResult
    t_control: np.ndarray
    measured: np.ndarray
    estimate: np.ndarray
    state: np.ndarray
    gains: Gains
    filter: KalmanResult

    @property
    def estimation_error_rms(self) -> np.ndarray:
        """RMS of ``x - x_hat`` per design state over the run [SI]."""
        return np.asarray(np.sqrt(np.mean((self.state - self.estimate) ** 2, axis=0)))


def simulate_lqg(
    model: Model,
    duration: float,
    dt: float,
    start: Sequence[float] | np.ndarray,
    outputs: Outputs,
    noise_sd: Sequence[float],
    *,
    end: Sequence[float] | np.ndarray | None = None,
    step: float = 0.0,
    move_time: float = MOVE_TIME,
    seed: int = 0,
    schedule: bool = False,
    plane: Plane | None = None,
    params: Parameters | None = None,
    torque_psd: float = TORQUE_PSD,
    state_psd: float = STATE_PSD,
    gravity_compensation: bool = True,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> LQGRun:
    """A step of the first joint under LQG (the other joints' servos follow the move).

    Parameters
    ----------
    model : Model
        The robot (with a single-input subsystem of its first joint).
    duration, dt : float
        Simulated time and output step [s]; the law and the filter are sampled at ``dt``.
    start : sequence of float
        Joint angles at the start [rad].
    outputs : callable
        The sensors, ``outputs(theta, A, B) -> (C, D)``.
    noise_sd : sequence of float
        Standard deviation of each sensor's noise per sample [its unit], > 0.
    end : sequence of float, optional
        Joint angles at the end of the move [rad] (default: no move).
    step : float, optional
        Step of the first joint's reference [rad].
    move_time : float, optional
        Duration of the move [s].
    seed : int, optional
        Seed of the measurement noise.
    schedule : bool, optional
        Gains and filter scheduled on the configuration (else fixed at ``start``).
    plane : Plane, optional
        The plane of the schedule (default: the model's).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    torque_psd, state_psd : float, optional
        The process noise of the design (:func:`flexmodel.control.process_noise`).
    gravity_compensation : bool, optional
        Add the gravity torque to the joints.
    rtol, atol : float, optional
        CVODES' tolerances.

    Returns
    -------
    LQGRun
        The run, the measurements and the estimates.

    Raises
    ------
    ConfigurationError
        If the model has no single-input subsystem of its first joint, a value is out of range,
        or the number of noise levels differs from the number of sensors.
    NotDetectableError
        If the sensors do not detect the design plant at the start.
    NumericalError
        If the integration fails.
    """
    sub = law_subsystem(model)
    if sub is None:
        raise ConfigurationError(f"LQG acts on the single-input subsystem of {model.joints[0]}; "
                                 f"model {model.name} has none")  # fmt: skip
    dur = check_scalar(duration, "duration", "s", low=0.0, low_open=True)
    T = check_scalar(dt, "dt", "s", low=0.0, low_open=True)
    if T > dur or dur / T > 2e6:
        raise ConfigurationError(f"need 0 < dt <= duration, at most 2e6 steps; got {dur} s, {T} s")
    seed = check_integer(seed, "seed", low=0)
    step = check_scalar(step, "step of the first joint", "rad")
    start = np.asarray(start, dtype=float)
    end = start if end is None else np.asarray(end, dtype=float)
    p = model.pvec(params)
    nj, nc = len(model.joints), len(model.coordinates)
    A0, B0 = design_plant(sub, start, params)
    C0, D0 = outputs(start, A0, B0)
    ny = C0.shape[0]
    sd = np.asarray(noise_sd, dtype=float).ravel()
    if len(sd) != ny:
        raise ConfigurationError(f"{ny} sensors need {ny} noise levels, got {len(sd)}")
    V = measurement_psd(sd, T)
    filt = kalman(A0, C0, process_noise(sub, start, params, torque_psd, state_psd), V)
    sched: ScheduledFilter | None = None
    if schedule:
        plane = model.plane() if plane is None else plane
        ia, ib = plane.index
        box = ((min(start[ia], end[ia]), max(start[ia], end[ia])),
               (min(start[ib], end[ib]), max(start[ib], end[ib])))  # fmt: skip
        lines = singular_lines(sub, params, plane=plane)
        gains = scheduled_gains(sub, box, params, "lqr", lines=lines, plane=plane)
        sched = scheduled_filter(sub, box, outputs, V, params, torque_psd, state_psd, plane=plane)
    else:
        gains = fixed_gains(sub, start, params, "lqr")
    modes = joint_modes(model, None, sub.name)
    move = MinimumJerk(tuple(start), tuple(end), 0.0, check_scalar(move_time, "move_time", "s",
                                                                   low=0.0, low_open=True))  # fmt: skip
    F = plant_ode(model, modes, move, 10.0, {}, gravity_compensation, (0.0, 0.0))
    opts: dict[str, Any] = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000,
                            "linear_multistep_method": "adams",
                            "nonlinear_solver_iteration": "functional"}  # fmt: skip
    integ = ca.integrator("lqg_period", "cvodes", F, 0.0, [T], opts)
    x = np.zeros(2 * nc + nj)
    x[:nj] = start
    x_ref = law_reference(model, sub, {model.joints[0]: float(start[0] + step)}, p)
    xh = design_state(model, sub, x, p)  # the encoders give the start; no deflection known
    xh[sub.n_joints : len(sub.coordinates)] = 0.0
    Fd, Gd, Hd = discrete_filter(A0, B0, C0, D0, filt.L, T)
    rng = np.random.default_rng(seed)
    nst = int(round(dur / T))
    out, meas, est, true, notes = [x.copy()], [], [], [], []
    v_sub = np.zeros(sub.n_joints)
    t0 = time.perf_counter()
    for k in range(nst):
        theta = x[:nj]
        xs = design_state(model, sub, x, p)
        if sched is not None:
            A, B = design_plant(sub, theta, params)
            Cm, Dm = outputs(theta, A, B)
            Fd, Gd, Hd = discrete_filter(A, B, Cm, Dm, sched.gain(theta), T)
        else:
            Cm, Dm = C0, D0
        y = Cm @ xs + Dm @ v_sub + sd * rng.standard_normal(ny)
        meas.append(y)
        est.append(xh.copy())
        true.append(xs)
        K, note = gains.gain(theta)
        notes.append(note)
        v_sub = -K @ (xh - x_ref)
        vcmd = np.zeros(nj)
        for jj, j in enumerate(sub.joints):
            vcmd[model.joints.index(j)] = v_sub[jj]
        try:
            res = integ(x0=x, p=np.concatenate([p, vcmd, [k * T]]))
        except RuntimeError as exc:
            raise NumericalError(f"the integrator failed at t = {k * T:.6g} s: {exc}") from None
        x = np.array(res["xf"]).ravel()
        xh = Fd @ xh + Gd @ v_sub + Hd @ y
        out.append(x.copy())
    X = np.array(out)
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(xh))):
        raise NumericalError("the LQG run produced non-finite values")
    q, qd, u = X[:, :nc], X[:, nc : 2 * nc], X[:, 2 * nc :]
    E = model.function("energy").map(len(X), "serial")
    Tk, U, Vg = E(q.T, qd.T, np.repeat(p[:, None], len(X), axis=1))
    energy = np.stack([np.array(a).ravel() for a in (Tk, U, Vg)], axis=1)
    tgrid = T * np.arange(nst + 1)
    res_ = SimulationResult(model, tgrid, q, qd, u, energy, tuple(notes), time.perf_counter() - t0)
    return LQGRun(res_, tgrid[:-1], np.array(meas), np.array(est), np.array(true), gains, filt)


def compare_lqg(
    model: Model,
    duration: float,
    dt: float,
    start: Sequence[float] | np.ndarray,
    outputs: Outputs,
    noise_sd: Sequence[float],
    params: Parameters | None = None,
    **options: Any,
) -> dict[str, Any]:
    """LQG against full-state LQR on the same step: the numbers of the comparison.

    Both runs sample the law at ``dt``; the full-state run feeds the LQR the exact
    design state (:func:`flexmodel.dynamics.simulate_nonlinear`).

    Parameters
    ----------
    model : Model
        The robot.
    duration, dt : float
        Simulated time and the control period [s].
    start : sequence of float
        Joint angles [rad].
    outputs : callable
        The sensors, ``outputs(theta, A, B) -> (C, D)``.
    noise_sd : sequence of float
        Each sensor's noise per sample [its unit].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    **options
        Further keyword arguments of :func:`simulate_lqg` (``step``, ``seed``, ``end``,
        ``schedule``, ...).

    Returns
    -------
    dict
        ``lqg`` (the :class:`LQGRun`), ``lqr`` (the full-state :class:`SimulationResult`),
        and the numbers: ``residual_lqg`` / ``residual_lqr`` (each clamped mode's amplitude at
        the end [sqrt(kg) m]), ``final_error_lqg_rad`` / ``final_error_lqr_rad`` (the first
        joint's distance to its reference at the end), ``rms_difference_rad`` (RMS of the
        first joint's difference between the runs), ``estimation_error_rms`` (per design
        state), ``filter_poles`` [rad/s].

    Raises
    ------
    ConfigurationError, NotDetectableError, NumericalError
        As :func:`simulate_lqg`.
    """
    from flexmodel.dynamics.nonlinear import simulate_nonlinear

    run = simulate_lqg(model, duration, dt, start, outputs, noise_sd, params=params, **options)
    sub = run.gains.sub
    step = float(options.get("step", 0.0))
    end = options.get("end")
    move = MinimumJerk(tuple(start), tuple(start if end is None else end), 0.0,
                       float(options.get("move_time", MOVE_TIME)))  # fmt: skip
    first = model.joints[0]
    ref = {first: float(start[0] + step)}
    lqr_res = simulate_nonlinear(
        model, duration, dt, params=params, initial=dict(zip(model.joints, start)), move=move,
        law_subsystem=sub.name, gains=run.gains, reference=ref, progress=False,
        rtol=options.get("rtol", 1e-10), atol=options.get("atol", 1e-12),
    )  # fmt: skip
    th_g = run.result.coordinate(first)
    th_r = lqr_res.coordinate(first)
    target = ref[first]
    res_g: Mapping[str, float] = residual_modal_amplitudes(run.result, sub.name, params)
    res_r: Mapping[str, float] = residual_modal_amplitudes(lqr_res, sub.name, params)
    return {
        "lqg": run,
        "lqr": lqr_res,
        "residual_lqg": dict(res_g),
        "residual_lqr": dict(res_r),
        "final_error_lqg_rad": float(abs(th_g[-1] - target)),
        "final_error_lqr_rad": float(abs(th_r[-1] - target)),
        "rms_difference_rad": float(math.sqrt(np.mean((th_g - th_r) ** 2))),
        "estimation_error_rms": run.estimation_error_rms,
        "filter_poles": run.filter.poles,
    }
