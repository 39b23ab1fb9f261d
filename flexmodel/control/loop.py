"""The closed loop at one configuration, the step experiment of Section 5, damping bands.

:func:`closed_loop` designs a law (``"lqr"`` or ``"structured"``, Eq. 14) on
the design plant of :mod:`flexmodel.control` and reports poles, per-mode
poles, gains and cost -- or, where the plant is not stabilisable, the
uncontrollable pair that no gain can move.

:func:`step_response` simulates the experiment of Section 5: the reference
of the subsystem's first joint (FLEBOT II: ``theta1``) steps from 0 to 10 deg.  The structured law is simulated as Eq.
(14) is written, in velocity form with one controller integrator per input:
``u = dtheta_c`` jumps by ``Fpt * step`` at ``t = 0`` (the kick of the
proportional term on a reference step), then ``u' = -(Fit (theta - theta_d)
+ Fie e + Fpt theta' + Fpe e')``.  The LQR law is ``v = -K (x - x_ref)``.
The linear closed loop is integrated exactly (matrix exponential on a uniform
grid).  :func:`identify_damping` estimates each mode's damping ratio from the
simulated response alone: projection of the deflections on the clamped modes
and a logarithmic-decrement fit of the peaks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from flexmodel.control.assignment import ModePole, closed_loop_modes
from flexmodel.control.lq import LQResult, NotStabilizableError, lqr
from flexmodel.control.plant import design_plant
from flexmodel.control.structured_law import StructuredResult, structured
from flexmodel.control.weights import Weights, default_weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Config, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_angle

__all__ = [
    "ClosedLoop",
    "closed_loop",
    "StepResponse",
    "step_response",
    "identify_damping",
]

LAWS = ("lqr", "structured")


@dataclass(frozen=True)
class ClosedLoop:
    """A designed law at one configuration (``theta``: the joint vector [rad]).

    When ``stabilizable`` is False, ``gain`` and ``poles`` are None and
    ``modes`` holds the uncontrollable pair for the mode it belongs to (and
    None for the others).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    law : str
        ``"lqr"`` or ``"structured"``.
    theta : ndarray
        The joint vector [rad].
    weights : Weights
        The LQ weights.
    stabilizable : bool
        Whether a gain stabilises the plant.
    gain : LQResult or None
        The designed gain.
    poles : ndarray or None
        The closed-loop poles [rad/s].
    modes : list of ModePole or None
        The pole pair of each vibration mode.
    uncontrollable : ndarray, optional
        The uncontrollable pair, where not stabilisable [rad/s].
    A, B : ndarray, optional
        The design plant.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    """

    sub: Subsystem
    law: str
    theta: np.ndarray
    weights: Weights
    stabilizable: bool
    gain: LQResult | None
    poles: np.ndarray | None
    modes: list[ModePole | None]
    uncontrollable: np.ndarray = field(default_factory=lambda: np.array([]))
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    params: Parameters | None = None  # the parameter set the law was designed for


def _law(law: str) -> str:
    if law not in LAWS:
        raise ConfigurationError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    return law


def closed_loop(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    law: str = "lqr",
    weights: Weights | None = None,
) -> ClosedLoop:
    """Design ``law`` on the design plant of ``sub`` at a configuration [rad].

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law (default LQR).
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).

    Returns
    -------
    ClosedLoop
        Poles, per-mode poles and gains (or the uncontrollable pair).

    Raises
    ------
    ConfigurationError
        If ``law`` is unknown or the configuration invalid.
    NumericalError
        If the design fails.
    """
    _law(law)
    theta = sub.theta(config)
    par = sub.model.Params() if params is None else params
    w = default_weights(sub, par) if weights is None else weights
    A, B = design_plant(sub, theta, par)
    try:
        res = lqr(A, B, w.Q, w.R) if law == "lqr" else structured(A, B, w.Q, w.R, sub.n_joints)
    except NotStabilizableError as exc:
        freqs = sub.modes(theta, par).clamped_rad_s
        modes: list[ModePole | None] = [None for _ in range(sub.n_elastic)]
        for pole in exc.poles:
            if pole.imag < 0:
                continue
            om = abs(pole.imag)
            i = int(np.argmin(np.abs(freqs - om)))
            modes[i] = ModePole(i + 1, float(pole.real), om, 0.0)
        return ClosedLoop(sub, law, theta, w, False, None, None, modes, exc.poles, A, B, par)
    lam, mp = closed_loop_modes(sub, theta, A - B @ res.K, par)
    return ClosedLoop(sub, law, theta, w, True, res, lam, list(mp), np.array([]), A, B, par)


@dataclass(frozen=True)
class StepResponse:
    """Simulated step of the reference of one joint of a subsystem.

    Parameters
    ----------
    t : ndarray
        Times [s].
    x : ndarray
        States ``[q; q'; u]`` at each time [rad, m, rad/s, m/s].
    v : ndarray
        The command rates [rad/s^2].
    step_rad : float
        The reference step [rad].
    loop : ClosedLoop
        The loop simulated.
    coordinates : tuple of str
        The subsystem's coordinates.
    joint : int, optional
        The stepped joint.
    """

    t: np.ndarray  # [s]
    x: np.ndarray  # (len(t), n) states [q; q'; u]
    v: np.ndarray  # command rate [rad/s^2]
    step_rad: float
    loop: ClosedLoop
    coordinates: tuple[str, ...]

    @property
    def modes(self) -> list[ModePole]:
        """The closed-loop poles of the vibration modes (the loop is stabilised)."""
        return [m for m in self.loop.modes if m is not None]

    joint: int = 0

    @property
    def stepped(self) -> np.ndarray:
        """The stepped joint's angle [rad]."""
        return self.x[:, self.joint]

    @property
    def theta1(self) -> np.ndarray:
        """The first joint's angle [rad] (FLEBOT II: theta1)."""
        return self.x[:, 0]

    @property
    def deflections(self) -> np.ndarray:
        """Elastic coordinates e(t) [m], (len(t), m)."""
        sub = self.loop.sub
        return self.x[:, sub.n_joints : len(sub.coordinates)]


def step_response(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    law: str = "structured",
    step_deg: float = 10.0,
    duration: float = 6.0,
    dt: float = 1e-3,
    weights: Weights | None = None,
    joint: int = 0,
) -> StepResponse:
    """Step the reference of joint ``joint`` (of the subsystem) by ``step_deg``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"structured", "lqr"}, optional
        The law (default: Eq. 14).
    step_deg : float, optional
        The reference step [deg] (default 10, as in Section 5).
    duration : float, optional
        Simulated time [s].
    dt : float, optional
        Output step [s].
    weights : Weights, optional
        The LQ weights (default: :func:`default_weights`, Bryson's rule).
    joint : int, optional
        The stepped joint (index among the subsystem's joints).

    Returns
    -------
    StepResponse
        The simulated response.

    Raises
    ------
    NotStabilizableError
        On a singular line (no law stabilises the plant there).
    """
    if not (duration > 0 and 0 < dt <= duration and duration / dt <= 1e7):
        raise ConfigurationError(
            f"need duration > 0 s, 0 < dt <= duration and at most 1e7 steps; got duration "
            f"{duration} s, dt {dt} s"
        )
    if not 0 <= joint < sub.n_joints:
        raise ConfigurationError(f"joint must index one of the {sub.n_joints} joints of {sub.name}")
    loop = closed_loop(sub, config, params, law, weights)
    if not loop.stabilizable:
        where = ", ".join(f"{j}={v}" for j, v in zip(sub.model.joints, loop.theta))
        raise NotStabilizableError(
            f"no law stabilises the plant at {where} rad", loop.uncontrollable, 0.0
        )
    assert loop.gain is not None and loop.A is not None and loop.B is not None
    A, B, K = loop.A, loop.B, loop.gain.K
    n = A.shape[0]
    step = math.radians(check_angle("step_deg", step_deg, "deg"))
    x_ref = np.zeros(n)
    x_ref[joint] = step
    x0 = np.zeros(n)
    if law == "structured":
        assert isinstance(loop.gain, StructuredResult)
        nj = sub.n_joints
        # the kick of Fpt on the step: u jumps by Fpt * step on the command states
        x0[n - nj :] = loop.gain.Fpt[:, joint] * step
    Acl = A - B @ K
    steps = int(round(duration / dt))
    Phi = scipy.linalg.expm(Acl * dt)
    x = np.empty((steps + 1, n))
    x[0] = x0
    dx = x0 - x_ref
    for k in range(1, steps + 1):
        dx = Phi @ dx
        x[k] = x_ref + dx
    v = -(x - x_ref) @ K.T
    t = dt * np.arange(steps + 1)
    return StepResponse(t, x, v[:, joint], step, loop, sub.coordinates, joint)


def identify_damping(
    resp: StepResponse, params: Parameters | None = None, cycles: int = 10, floor: float = 0.05
) -> list[dict[str, float]]:
    """Damping ratio of each vibration mode estimated from the simulated response.

    The deflections are projected on the clamped modes, ``eta = Phi^T M22 e``;
    for mode ``i`` the peaks of ``|eta_i|`` over at most ``cycles`` periods,
    while above ``floor`` times the first peak, give the decay rate ``s`` (a
    least-squares line through ``log|peak|``) and the damped frequency
    ``wd`` (peak spacing): ``zeta = s / hypot(s, wd)``.  NaN when fewer than
    three peaks are available (an overdamped mode).  ``params`` defaults to
    the parameter set the response was simulated with.

    Parameters
    ----------
    resp : StepResponse
        A simulated response.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    cycles : int, optional
        Periods used at most.
    floor : float, optional
        Peaks below this fraction of the first are ignored [-].

    Returns
    -------
    list of dict
        Per mode: ``mode``, ``zeta`` [-], ``omega_d`` [rad/s], ``peaks``.
    """
    sub = resp.loop.sub
    params = resp.loop.params if params is None else params
    mats = sub.matrices(resp.loop.theta, params)
    phi = sub.modes(resp.loop.theta, params).clamped_shapes
    eta = resp.deflections @ (mats["M22"] @ phi)  # (T, m)
    out = []
    nyquist = math.pi / float(resp.t[1] - resp.t[0])
    w_c = sub.modes(resp.loop.theta, params).clamped_rad_s
    for i in range(sub.n_elastic):
        pole = resp.loop.modes[i] if i < len(resp.loop.modes) else None
        overdamped = pole is not None and pole.imag == 0.0
        if w_c[i] > 0.5 * nyquist or overdamped:  # too few samples per period, or no oscillation
            out.append({"mode": i + 1, "zeta": math.nan, "omega_d": math.nan, "peaks": 0})
            continue
        y = eta[:, i]  # the equilibrium has e = 0
        a = np.abs(y)
        idx = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
        # refine each peak by a parabola through its neighbours
        tp, ap = [], []
        for k in idx:
            y0, y1, y2 = a[k - 1], a[k], a[k + 1]
            den = y0 - 2 * y1 + y2
            d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            tp.append(resp.t[k] + d * (resp.t[1] - resp.t[0]))
            ap.append(y1 - 0.25 * (y0 - y2) * d)
        tp_arr, ap_arr = np.array(tp), np.array(ap)
        if len(ap_arr) >= 2:
            # start at the largest peak; |y| peaks every half period
            j0 = int(np.argmax(ap_arr[: max(3, len(ap_arr) // 4)]))
            keep = (np.arange(len(ap_arr)) >= j0) & (ap_arr >= floor * ap_arr[j0])
            sel = np.flatnonzero(keep)[: 2 * cycles + 1]
        else:
            sel = np.array([], dtype=int)
        if len(sel) < 3:
            out.append({"mode": i + 1, "zeta": math.nan, "omega_d": math.nan, "peaks": len(sel)})
            continue
        ts, lg = tp_arr[sel], np.log(ap_arr[sel])
        slope = np.polyfit(ts, lg, 1)[0]
        half = np.mean(np.diff(ts))
        wd = math.pi / half
        s = -slope
        out.append(
            {
                "mode": i + 1,
                "zeta": float(s / math.hypot(s, wd)),
                "omega_d": float(wd),
                "peaks": len(sel),
            }
        )
    return out
