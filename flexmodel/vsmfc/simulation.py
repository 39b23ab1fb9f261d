"""The sampled closed loop on the full model: exact propagation between samples
in the plant's free modes, hub Coulomb friction with located stick/slip events,
the controller under a zero-order hold (VSMFC or LQR), and the same propagation
in open loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.validation import check_scalar
from flexmodel.vsmfc.designs import LQRDesign, VSMFCDesign
from flexmodel.vsmfc.plant import LinkPlant
from flexmodel.vsmfc.sampled import DEFAULT_DT, hold_coefficients
from flexmodel.vsmfc.surface import SlidingSurface

__all__ = [
    "DEFAULT_STEP_DEG",
    "DEFAULT_DURATION",
    "CLI_DURATION",
    "Simulation",
    "open_loop",
    "simulate_vsmfc",
]

#: Tip step of :func:`simulate` and :func:`~flexmodel.vsmfc.study.vsmfc_run`
#: [deg of hub-equivalent angle].
DEFAULT_STEP_DEG = 10.0
#: Simulated time [s].
DEFAULT_DURATION = 2.0
#: Simulated time of the ``flexmodel vsmfc`` command [s] (the study's runs take
#: :data:`DEFAULT_DURATION`).
CLI_DURATION = 3.0


@dataclass(frozen=True, eq=False)
class Simulation:
    """One closed-loop run on the full model (samples at ``t_k = k dt``).

    Parameters
    ----------
    law : str
        ``"vsmfc"`` or ``"lqr"``.
    t : ndarray
        Sample times [s].
    tip : ndarray
        Plant tip ``y / L`` [rad of hub-equivalent angle].
    reference : ndarray
        Reference model's tip ``y_m / L`` [rad].
    u : ndarray
        Control torque ``tau`` (held over ``[t_k, t_k + dt)``) [N m].
    s : ndarray
        Sliding variable [N m s] (VSMFC; the LQR's is that of the companion
        design when given, else NaN).
    truncated : ndarray
        Tip displacement due to the truncated (plant) modes [m]: spillover.
    truncated_energy : ndarray
        Their vibration energy ``sum (eta_i'^2 + omega_i^2 eta_i^2) / 2`` [J].
    friction : ndarray
        Hub friction torque [N m] at the samples.
    disturbance : ndarray
        Hub torque disturbance [N m] at the samples.
    step_rad : float
        Tip set point [rad].
    phi, k, dt : float
        Boundary layer [N m s], switching gain [N m], sample period [s].
    events : int
        Friction events located (stops, breakaways).
    """

    law: str
    t: np.ndarray
    tip: np.ndarray
    reference: np.ndarray
    u: np.ndarray
    s: np.ndarray
    truncated: np.ndarray
    truncated_energy: np.ndarray
    friction: np.ndarray
    disturbance: np.ndarray
    step_rad: float
    phi: float
    k: float
    dt: float
    events: int


class _Stepper:
    """Exact propagation of the full model with piecewise-constant inputs and friction.

    Slipping (or no friction): the free modes, each in closed form.  Sticking
    (hub locked): ``x = [e; e']``, ``x' = A_s x + g F`` propagated through the
    eigendecomposition of ``A_s`` (with the plant's damping); the friction
    torque that holds the hub is ``-T``, ``T = tau + g_F F + h x``.
    """

    def __init__(self, plant: LinkPlant, dt: float, friction: float) -> None:
        self.p = plant
        self.dt = dt
        self.Fc = friction
        self.omega = plant.omega
        self.z = plant.damping
        self.b = plant.b
        self.c = plant.c
        self.v_row = plant.shapes[0]  # hub rate from modal rates
        self.W = plant.shapes.T @ plant.M  # physical -> modal
        self.fixed = hold_coefficients(plant.omega, plant.damping, dt)
        self.eta = np.zeros(len(plant.omega))
        self.etad = np.zeros(len(plant.omega))
        self.stuck = False
        self.theta_s = 0.0
        self.sigma = 0.0
        self.events = 0
        self.friction_torque = 0.0
        if friction > 0:
            M, K, D = plant.M, plant.K, plant.D
            m = len(M) - 1
            M22 = M[1:, 1:]
            As = np.block(
                [
                    [np.zeros((m, m)), np.eye(m)],
                    [-np.linalg.solve(M22, K[1:, 1:]), -np.linalg.solve(M22, D[1:, 1:])],
                ]
            )
            e_tip = np.zeros(m)
            e_tip[plant.tip_index - 1] = 1.0
            g = np.r_[np.zeros(m), np.linalg.solve(M22, e_tip)]
            lam, V = np.linalg.eig(As)
            self.s_lam = lam
            self.s_V = V
            self.s_Vinv = np.linalg.inv(V)
            self.s_w = self.s_Vinv @ np.linalg.solve(As, g)  # per unit F
            M12 = M[:1, 1:]
            self.h = (M12 @ np.linalg.solve(M22, np.hstack([K[1:, 1:], D[1:, 1:]]))).ravel()
            self.g_F = plant.length - float((M12 @ np.linalg.solve(M22, e_tip))[0])
            self.x = np.zeros(2 * m)

    # -- state ---------------------------------------------------------------
    def modal(self) -> tuple[np.ndarray, np.ndarray]:
        """Free-mode coordinates of the current state."""
        if self.stuck:
            m = len(self.x) // 2
            q = np.r_[self.theta_s, self.x[:m]]
            qd = np.r_[0.0, self.x[m:]]
            return self.W @ q, self.W @ qd
        return self.eta, self.etad

    def _to_stick(self) -> None:
        q, qd = self.p.shapes @ self.eta, self.p.shapes @ self.etad
        self.theta_s = float(q[0])
        self.x = np.r_[q[1:], qd[1:]]
        self.stuck = True

    def _to_slip(self, sigma: float) -> None:
        self.eta, self.etad = self.modal()
        self.stuck = False
        self.sigma = sigma

    def _stick_at(self, t: Any, F: float) -> np.ndarray:
        """``x(t)`` while sticking (rows for an array ``t``)."""
        tt = np.asarray(t, dtype=float)[..., None]
        z0 = self.s_Vinv @ self.x
        w = self.s_w * F
        z = np.exp(self.s_lam * tt) * (z0 + w) - w
        return np.asarray((z @ self.s_V.T).real)

    def _stick_torque(self, tau: float, F: float, x: np.ndarray) -> np.ndarray:
        return np.asarray(tau + self.g_F * F + x @ self.h)

    # -- stepping ------------------------------------------------------------
    def step(self, tau: float, F: float) -> None:
        """Advance by dt with hub torque ``tau`` (control + disturbance) and tip force ``F``."""
        if self.Fc == 0:
            a1, a2, a3, a4, a5 = self.fixed
            f = self.b * tau + self.c * F
            e, ed = self.eta, self.etad
            self.eta = a1 * e + a2 * ed + a3 * f
            self.etad = a4 * e + a5 * ed + a2 * f
            return
        self._step_friction(tau, F)

    def _free_at(self, t: Any, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a1, a2, a3, a4, a5 = hold_coefficients(self.omega, self.z, t)
        e, ed = self.eta, self.etad
        return a1 * e + a2 * ed + a3 * f, a4 * e + a5 * ed + a2 * f

    def _step_friction(self, tau: float, F: float) -> None:
        remaining = self.dt
        count = 0
        Fc = self.Fc
        if not self.stuck and self.sigma == 0.0:
            v = float(self.v_row @ self.etad)
            if v != 0.0:
                self.sigma = math.copysign(1.0, v)
            else:
                self._to_stick()
        while remaining > 1e-15 * self.dt:
            count += 1
            if count > 200:
                raise NumericalError("friction: more than 200 stick/slip events in one sample")
            grid = remaining * np.arange(1, 9) / 8.0
            if self.stuck:
                T0 = float(self._stick_torque(tau, F, self.x))
                if abs(T0) > Fc:
                    self._to_slip(math.copysign(1.0, T0))
                    self.events += 1
                    continue
                Tg = self._stick_torque(tau, F, self._stick_at(grid, F))
                over = np.nonzero(np.abs(Tg) > Fc)[0]
                if over.size == 0:
                    self.x = self._stick_at(remaining, F)
                    self.friction_torque = -float(self._stick_torque(tau, F, self.x))
                    return
                j = int(over[0])
                sgn = math.copysign(1.0, float(Tg[j]))
                lo = 0.0 if j == 0 else float(grid[j - 1])

                def guard(t: float, sgn: float = sgn) -> float:
                    return float(sgn * self._stick_torque(tau, F, self._stick_at(t, F)) - Fc)

                ts = scipy.optimize.brentq(guard, lo, float(grid[j]), xtol=1e-15, rtol=1e-15)
                self.x = self._stick_at(ts, F)
                self._to_slip(sgn)
                self.events += 1
                remaining -= ts
                continue
            # slipping with friction -Fc sigma
            sigma = self.sigma
            f = self.b * (tau - Fc * sigma) + self.c * F
            _, edg = self._free_at(grid, f)
            vg = sigma * (edg @ self.v_row)
            neg = np.nonzero(vg <= 0)[0]
            if neg.size == 0:
                self.eta, self.etad = self._free_at(remaining, f)
                self.friction_torque = -Fc * sigma
                return
            j = int(neg[0])
            lo = 0.0 if j == 0 else float(grid[j - 1])

            def vguard(t: float, sigma: float = sigma, f: np.ndarray = f) -> float:
                return float(sigma * (self._free_at(t, f)[1] @ self.v_row))

            if vguard(lo) <= 0:
                lo = remaining * 1e-9
                if vguard(lo) <= 0:
                    # the hub cannot move against the friction: it sticks here
                    self._to_stick()
                    self.events += 1
                    continue
            ts = scipy.optimize.brentq(vguard, lo, float(grid[j]), xtol=1e-15, rtol=1e-15)
            self.eta, self.etad = self._free_at(ts, f)
            remaining -= ts
            self.events += 1
            # the hub stops: it sticks, or reverses
            self._to_stick()
            T = float(self._stick_torque(tau, F, self.x))
            if abs(T) > Fc:
                self._to_slip(math.copysign(1.0, T))


def open_loop(
    plant: LinkPlant,
    torque: Any,
    dt: float,
    friction: float = 0.0,
    initial_hub_rate: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, int]:
    """The exact propagation of :func:`simulate` in open loop.

    Parameters
    ----------
    plant : LinkPlant
        The plant.
    torque : array (n,)
        Hub torque held over each sample [N m].
    dt : float
        Sample period [s].
    friction : float
        Hub Coulomb friction [N m].
    initial_hub_rate : float
        Initial hub rate [rad/s] (the link undeformed).

    Returns
    -------
    q, qd : ndarray (n + 1, nq)
        Coordinates [rad, m] and rates at ``t_k = k dt``.
    events : int
        Friction events located.

    Raises
    ------
    ConfigurationError
        If a value is out of range (named with its unit).
    """
    dt = check_scalar(dt, "dt", "s", low=0.0, low_open=True)
    Fc = check_scalar(friction, "friction", "N m", low=0.0)
    v0 = check_scalar(initial_hub_rate, "initial_hub_rate", "rad/s")
    tau = np.asarray(torque, dtype=float).ravel()
    st = _Stepper(plant, dt, Fc)
    qd0 = np.zeros(len(plant.omega))
    qd0[0] = v0
    st.etad = st.W @ qd0
    Q = np.empty((len(tau) + 1, len(plant.omega)))
    QD = np.empty_like(Q)
    for k in range(len(tau) + 1):
        eta, etad = st.modal()
        Q[k], QD[k] = plant.shapes @ eta, plant.shapes @ etad
        if k < len(tau):
            st.step(float(tau[k]), 0.0)
    return Q, QD, st.events


def _signal(value: float, start: float, t: float) -> float:
    return value if t >= start - 1e-12 else 0.0


def simulate_vsmfc(
    plant: LinkPlant,
    design: VSMFCDesign | LQRDesign,
    step_deg: float = DEFAULT_STEP_DEG,
    duration: float = DEFAULT_DURATION,
    dt: float = DEFAULT_DT,
    disturbance: float = 0.0,
    disturbance_time: float = 0.0,
    friction: float = 0.0,
    tip_force: float = 0.0,
    tip_force_time: float = 0.0,
    initial_hub_deg: float = 0.0,
    surface: SlidingSurface | None = None,
    estimator: Any = None,
) -> Simulation:
    """Run the sampled closed loop on the full model ``plant``.

    Parameters
    ----------
    plant : LinkPlant
        The plant (all its modes; its parameters may differ from the design's).
    design : VSMFCDesign or LQRDesign
        The law.
    step_deg : float
        Tip step [deg of hub-equivalent angle] at ``t = 0``.
    duration, dt : float
        Simulated time and controller sample period [s].
    disturbance, disturbance_time : float
        Hub torque step [N m] from ``disturbance_time`` [s] (matched).
    friction : float
        Hub Coulomb friction level ``F_c`` [N m] (matched, nonsmooth).
    tip_force, tip_force_time : float
        Lateral tip force step [N] from ``tip_force_time`` [s] (unmatched).
    initial_hub_deg : float
        Initial hub angle of the plant [deg] (the reference starts at 0):
        a reaching phase.
    surface : SlidingSurface, optional
        For the LQR: a surface whose ``s`` is recorded (else NaN).
    estimator : object, optional
        Replaces the modal filter: ``estimator.estimate(eta, etad)`` gives the
        retained modal state from the plant's modes at each sample (what its
        sensors see of them), ``estimator.update(u)`` is told the torque held
        over the next sample (:class:`flexmodel.vsmfc.observer.ObserverRun`).

    Returns
    -------
    Simulation
        The run's signals.

    Raises
    ------
    ConfigurationError
        Bad values.
    NumericalError
        A non-finite state or too many friction events.
    """
    step_deg = check_scalar(step_deg, "step_deg", "deg")
    duration = check_scalar(duration, "duration", "s", low=0.0, low_open=True)
    dt = check_scalar(dt, "dt", "s", low=0.0, low_open=True)
    if dt > duration:
        raise ConfigurationError(f"dt must not exceed duration [s], got {dt:g} > {duration:g}")
    nst = int(round(duration / dt))
    if nst > 2_000_000:
        raise ConfigurationError(f"duration / dt = {nst} samples is too many (at most 2e6) [s / s]")
    d_val = check_scalar(disturbance, "disturbance", "N m")
    d_t = check_scalar(disturbance_time, "disturbance_time", "s", low=0.0)
    Fc = check_scalar(friction, "friction", "N m", low=0.0)
    F_val = check_scalar(tip_force, "tip_force", "N")
    F_t = check_scalar(tip_force_time, "tip_force_time", "s", low=0.0)
    th0 = math.radians(check_scalar(initial_hub_deg, "initial_hub_deg", "deg"))
    red, ref = design.reduced, design.reference
    if len(plant.omega) != red.projection.shape[1]:
        raise ConfigurationError("the plant and the design are of different models")
    step = math.radians(step_deg)
    r = ref.setpoint(red, step)
    # reference model: exact discretisation (constant r)
    n2 = red.n_states
    aug = np.zeros((n2 + 1, n2 + 1))
    aug[:n2, :n2] = ref.A
    aug[:n2, n2] = ref.B * r
    Ed = scipy.linalg.expm(aug * dt)
    Amd, Bmd = Ed[:n2, :n2], Ed[:n2, n2]
    # the modal filter of the nominal model, applied to the plant's modes
    Pm = red.projection @ plant.shapes
    N = red.modes + 1
    trunc_c = plant.c.copy()
    trunc_c[:N] = 0.0
    cm = red.c[0] / red.length
    stepper = _Stepper(plant, dt, Fc)
    if th0 != 0.0:
        q0 = np.zeros(len(plant.omega))
        q0[0] = th0
        stepper.eta = plant.shapes.T @ plant.M @ q0
    is_vsmfc = isinstance(design, VSMFCDesign)
    if is_vsmfc:
        assert isinstance(design, VSMFCDesign)
        C = design.surface.C
        g_m = C @ ref.A
        g_r = float(C @ ref.B) * r
        g_x = C @ red.A
        k, lam, phi = design.k, design.lam, design.phi
        law = "vsmfc"
    else:
        assert isinstance(design, LQRDesign)
        C = surface.C if surface is not None else np.full(n2, np.nan)
        Kl = design.K
        xset = np.zeros(n2)
        xset[0] = r
        k, lam, phi = math.nan, math.nan, math.nan
        g_m = g_x = np.zeros(n2)
        g_r = 0.0
        law = "lqr"
    T = np.arange(nst + 1) * dt
    tip = np.empty(nst + 1)
    yref = np.empty(nst + 1)
    U = np.empty(nst + 1)
    S = np.empty(nst + 1)
    TR = np.empty(nst + 1)
    TE = np.empty(nst + 1)
    w2 = plant.omega[N:] ** 2
    FR = np.empty(nst + 1)
    DI = np.empty(nst + 1)
    xm = np.zeros(n2)
    xh = np.empty(n2)
    Lp = plant.length
    for kk in range(nst + 1):
        t = kk * dt
        eta, etad = stepper.modal()
        if estimator is None:
            xh[0::2] = Pm @ eta
            xh[1::2] = Pm @ etad
        else:
            xh[:] = estimator.estimate(eta, etad)
        e = xm - xh
        s = float(C @ e)
        if is_vsmfc:
            ueq = float(g_m @ xm) + g_r - float(g_x @ xh)
            if phi == 0:
                sw = 1.0 if s > 0 else (-1.0 if s < 0 else 0.0)
            else:
                sw = min(1.0, max(-1.0, s / phi))
            u = ueq + k * sw + lam * s
        else:
            u = -float(Kl @ (xh - xset))
        if estimator is not None:
            estimator.update(u)
        d = _signal(d_val, d_t, t)
        F = _signal(F_val, F_t, t)
        tip[kk] = float(plant.c @ eta) / Lp
        yref[kk] = cm * xm[0]
        U[kk] = u
        S[kk] = s
        TR[kk] = float(trunc_c @ eta)
        TE[kk] = 0.5 * float(etad[N:] @ etad[N:] + w2 @ (eta[N:] * eta[N:]))
        DI[kk] = d
        if kk == nst:
            FR[kk] = stepper.friction_torque
            break
        stepper.step(u + d, F)
        FR[kk] = stepper.friction_torque
        xm = Amd @ xm + Bmd
        if kk % 256 == 0 and not (math.isfinite(u) and np.all(np.isfinite(stepper.etad))):
            raise NumericalError(f"the closed loop diverged at t = {t:.4g} s")
    if not (np.all(np.isfinite(tip)) and np.all(np.isfinite(U))):
        raise NumericalError("the closed loop produced non-finite values")
    return Simulation(law, T, tip, yref, U, S, TR, TE, FR, DI, step, phi, k, dt, stepper.events)
