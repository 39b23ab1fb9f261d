"""VSMFC fed by an observer: a hub encoder and a root strain gauge instead of the modal state.

The sensors of the single link (:func:`sensor_matrix`), linear in the free
modal coordinates ``eta`` of :func:`~flexmodel.vsmfc.plant.link_plant`:

* the hub encoder, ``theta = sum_i phi_i[0] eta_i`` [rad];
* a strain gauge at the root, read as the root bending moment
  ``M_0 = EI w''(0) = sum_i r_i eta_i`` [N m].  For the continuous beam
  ``EI w''(0) = int_0^L x (EI w'''') dx``: the moment about the root of the
  elastic load that holds the deflection.  The lumped model's elastic load
  at the nodes is ``f = K22 w`` (``w`` the lateral node displacements in the
  hub frame), so ``r_i = x^T K22 psi_i`` with ``x`` the nodes' distances from
  the hub (uniform segments, node ``k`` at ``k L / segments``) and ``psi_i``
  the elastic part of mode ``i``.  (A gauge of half-thickness ``c`` reads the
  strain ``M_0 c / EI``.)  On the first hub-locked mode of the shipped link
  with a negligible payload, ``M_0 / w(L)`` is within 1 % (0.21 % low) of the
  Euler-Bernoulli cantilever's ``EI beta_1^2``, ``beta_1 L = 1.8751``.

The observer (:func:`design_observer`) is the steady-state Kalman filter
(:func:`flexmodel.control.kalman`) of the design model (the rigid mode and the
retained flexible modes) from these two sensors, with a white hub torque
of density ``torque_psd`` [(N m)^2 s] as process noise (plus
:data:`~flexmodel.control.STATE_PSD` on every state) and the sensors' noise
``sd`` per sample as the density ``sd^2 dt``; it runs sampled at the
controller's period (:func:`flexmodel.control.discrete_filter`: ``y`` and the
torque held), its estimate at ``t_k`` from the measurements up to
``t_(k-1)``.  The truncated modes are in the plant and the sensors see them
(``r_i`` does not vanish for them): *observation spillover*, which the
nominal modal filter of :mod:`flexmodel.vsmfc.simulation` does not have.
:class:`ObserverRun` records it: the part of each sensor's signal due to the
truncated modes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexmodel.control.estimation import (
    STATE_PSD,
    KalmanResult,
    kalman,
    measurement_psd,
)
from flexmodel.control.filter_schedule import discrete_filter
from flexmodel.core.loading import load_model
from flexmodel.core.validation import check_integer, check_scalar
from flexmodel.vsmfc.designs import LQRDesign, VSMFCDesign, design_vsmfc
from flexmodel.vsmfc.performance import metrics
from flexmodel.vsmfc.plant import LinkPlant, ReducedModel, link_plant
from flexmodel.vsmfc.sampled import DEFAULT_DT
from flexmodel.vsmfc.simulation import DEFAULT_DURATION, Simulation, simulate_vsmfc

__all__ = [
    "HUB_SD",
    "MOMENT_SD",
    "OBSERVER_TORQUE_PSD",
    "sensor_matrix",
    "Observer",
    "design_observer",
    "ObserverRun",
    "simulate_observed",
    "observer_comparison",
]

#: Default noise of the hub encoder per sample [rad] (about a 2^19-count encoder).
HUB_SD = 1e-5
#: Default noise of the root gauge per sample [N m of root moment].
MOMENT_SD = 0.1
#: Default density of the hub torque noise of the observer's design [(N m)^2 s].
OBSERVER_TORQUE_PSD = 1e-5


def sensor_matrix(plant: LinkPlant) -> np.ndarray:
    """Hub angle [rad] and root moment [N m] per free modal coordinate (2, nq).

    Parameters
    ----------
    plant : LinkPlant
        The full model.

    Returns
    -------
    ndarray (2, nq)
        Row 0: ``phi_i[0]``; row 1: ``r_i = x^T K22 psi_i`` (see the module).
    """
    info = {c.name: c for c in load_model(plant.model_name).metadata.coordinates}
    nodes = np.array([float(info[c].node or 0) for c in plant.coordinates[1:]])
    x = nodes / nodes.max() * plant.length
    K22 = plant.K[1:, 1:]
    r = x @ K22 @ plant.shapes[1:, :]
    return np.vstack([plant.shapes[0], r])


def _interleave(C_modal: np.ndarray) -> np.ndarray:
    """Rows on ``eta`` -> rows on ``[eta_0, eta_0', eta_1, eta_1', ...]`` (no rate term)."""
    out = np.zeros((C_modal.shape[0], 2 * C_modal.shape[1]))
    out[:, 0::2] = C_modal
    return out


@dataclass(frozen=True, eq=False)
class Observer:
    """A sampled Kalman observer of the design model.

    Parameters
    ----------
    C : ndarray (2, 2 (n+1))
        The sensors on the design state.
    filter : KalmanResult
        The continuous steady-state filter.
    F, G, H : ndarray
        Its zero-order-hold form ``x_hat+ = F x_hat + G tau + H y``.
    sd : ndarray (2,)
        The sensors' noise per sample [rad, N m].
    dt : float
        The period [s].
    """

    C: np.ndarray
    filter: KalmanResult
    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    sd: np.ndarray
    dt: float


def design_observer(
    reduced: ReducedModel,
    plant: LinkPlant,
    dt: float,
    hub_sd: float = HUB_SD,
    moment_sd: float = MOMENT_SD,
    torque_psd: float = OBSERVER_TORQUE_PSD,
    state_psd: float = STATE_PSD,
) -> Observer:
    """The Kalman observer of ``reduced`` from the hub encoder and the root gauge.

    Parameters
    ----------
    reduced : ReducedModel
        The design model.
    plant : LinkPlant
        The nominal full model (its sensor rows of the retained modes).
    dt : float
        The controller's period [s].
    hub_sd, moment_sd : float, optional
        The sensors' noise per sample [rad], [N m], > 0.
    torque_psd : float, optional
        Density of the hub torque noise [(N m)^2 s], >= 0.
    state_psd : float, optional
        Density of the noise on every state [SI^2/s], >= 0.

    Returns
    -------
    Observer
        The observer.

    Raises
    ------
    ConfigurationError
        If a noise level is out of range.
    """
    tp = check_scalar(torque_psd, "torque noise density", "(N m)^2 s", low=0.0)
    sp = check_scalar(state_psd, "state noise density", "SI^2/s", low=0.0)
    sd = np.array([check_scalar(hub_sd, "hub encoder noise", "rad", low=0.0, low_open=True),
                   check_scalar(moment_sd, "root gauge noise", "N m", low=0.0,
                                low_open=True)])  # fmt: skip
    N = reduced.modes + 1
    C = _interleave(sensor_matrix(plant)[:, :N])
    b = reduced.b[:, None]
    W = tp * b @ b.T + sp * np.eye(reduced.n_states)
    kf = kalman(reduced.A, C, W, measurement_psd(sd, dt))
    F, G, H = discrete_filter(reduced.A, b, C, np.zeros((2, 1)), kf.L, dt)
    return Observer(C, kf, F, G, H, sd, dt)


@dataclass(eq=False)
class ObserverRun:
    """The estimator of :func:`simulate_vsmfc` built on an :class:`Observer`; records the run.

    Parameters
    ----------
    observer : Observer
        The observer.
    plant : LinkPlant
        The simulated plant (its sensors see all its modes).
    seed : int, optional
        Seed of the sensors' noise.

    Attributes
    ----------
    measured : list of ndarray
        The measurements at each sample [rad, N m].
    truncated_signal : list of ndarray
        The part of each due to the truncated modes (observation spillover).
    error : list of ndarray
        The estimation error of the retained modal state at each sample.

    Raises
    ------
    ConfigurationError
        If the seed is not a non-negative integer.
    """

    observer: Observer
    plant: LinkPlant
    seed: int = 0
    measured: list[np.ndarray] = field(default_factory=list, init=False)
    truncated_signal: list[np.ndarray] = field(default_factory=list, init=False)
    error: list[np.ndarray] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(check_integer(self.seed, "seed", low=0))
        self._Cp = sensor_matrix(self.plant)
        self._N = self.observer.C.shape[1] // 2
        self._xh = np.zeros(self.observer.C.shape[1])
        self._y = np.zeros(2)

    def estimate(self, eta: np.ndarray, etad: np.ndarray) -> np.ndarray:
        """The estimate at this sample; measures the plant for the next.

        Parameters
        ----------
        eta, etad : ndarray
            The plant's free modal coordinates and rates.

        Returns
        -------
        ndarray
            The estimated retained modal state.
        """
        N = self._N
        y_clean = self._Cp @ eta
        self._y = y_clean + self.observer.sd * self._rng.standard_normal(2)
        self.measured.append(self._y)
        self.truncated_signal.append(self._Cp[:, N:] @ eta[N:])
        exact = np.empty(2 * N)
        exact[0::2], exact[1::2] = eta[:N], etad[:N]
        self.error.append(exact - self._xh)
        return self._xh.copy()

    def update(self, u: float) -> None:
        """Advance the estimate over the sample with the torque ``u`` [N m] held.

        Parameters
        ----------
        u : float
            The control torque [N m].
        """
        o = self.observer
        self._xh = o.F @ self._xh + o.G[:, 0] * u + o.H @ self._y

    def spillover(self) -> dict[str, float]:
        """Observation spillover: the truncated modes' share of each sensor's signal.

        Returns
        -------
        dict of str to float
            ``hub_rms_rad``, ``moment_rms_Nm``: RMS of the truncated modes' part of each
            sensor's signal; ``hub_ratio``, ``moment_ratio``: over the RMS of the signal
            minus its mean (its vibration) [-].
        """
        ts = np.array(self.truncated_signal)
        ym = np.array(self.measured) - np.array(self.measured).mean(axis=0)
        rms = np.sqrt(np.mean(ts**2, axis=0))
        tot = np.sqrt(np.mean(ym**2, axis=0))
        return {"hub_rms_rad": float(rms[0]), "moment_rms_Nm": float(rms[1]),
                "hub_ratio": float(rms[0] / tot[0]), "moment_ratio": float(rms[1] / tot[1])}  # fmt: skip


def simulate_observed(
    plant: LinkPlant,
    design: VSMFCDesign | LQRDesign,
    observer: Observer,
    seed: int = 0,
    **options: Any,
) -> tuple[Simulation, ObserverRun]:
    """:func:`~flexmodel.vsmfc.simulate_vsmfc` with the law fed by ``observer``.

    Parameters
    ----------
    plant : LinkPlant
        The simulated plant.
    design : VSMFCDesign or LQRDesign
        The law.
    observer : Observer
        The observer (its period the run's ``dt``).
    seed : int, optional
        Seed of the sensors' noise.
    **options
        Further keyword arguments of :func:`~flexmodel.vsmfc.simulate_vsmfc` (``step_deg``,
        ``duration``, ``friction``, ...; ``dt`` is the observer's).

    Returns
    -------
    sim : Simulation
        The run.
    record : ObserverRun
        The measurements, the estimation errors and the observation spillover.

    Raises
    ------
    ConfigurationError, NumericalError
        As :func:`~flexmodel.vsmfc.simulate_vsmfc`.
    """
    rec = ObserverRun(observer, plant, seed)
    sim = simulate_vsmfc(plant, design, dt=observer.dt, estimator=rec, **options)
    return sim, rec


def observer_comparison(
    damping: float = 0.0, duration: float = DEFAULT_DURATION, seed: int = 0
) -> dict[str, Any]:
    """The 10 deg tip step of the shipped link: VSMFC on the modal filter and on the observer.

    The nominal design (:func:`~flexmodel.vsmfc.design_vsmfc`, two flexible modes,
    ``dt`` = :data:`~flexmodel.vsmfc.DEFAULT_DT`) and the observer of
    :func:`design_observer` with its defaults, on the full model.

    Parameters
    ----------
    damping : float, optional
        The plant's modal damping ratio [-] (0: as shipped).
    duration : float, optional
        Simulated time [s].
    seed : int, optional
        Seed of the sensors' noise.

    Returns
    -------
    dict
        ``full`` and ``observed`` (the :class:`Simulation` runs), ``record`` (the
        :class:`ObserverRun`), ``metrics`` (``{"full", "observed"}``: their
        :class:`~flexmodel.vsmfc.Metrics` as dicts), ``spillover`` (observation spillover,
        :meth:`ObserverRun.spillover`), ``estimation_error_rms`` (per retained modal state)
        and ``observer_poles`` [rad/s].

    Raises
    ------
    ConfigurationError
        If a value is out of range.
    """
    nominal = link_plant("single_link")
    plant = nominal if damping == 0 else link_plant("single_link", damping=damping)
    vs = design_vsmfc(nominal, dt=DEFAULT_DT)
    obs = design_observer(vs.reduced, nominal, DEFAULT_DT)
    full = simulate_vsmfc(plant, vs, duration=duration, dt=DEFAULT_DT)
    observed, rec = simulate_observed(plant, vs, obs, seed=seed, duration=duration)
    err = np.array(rec.error)
    return {
        "full": full,
        "observed": observed,
        "record": rec,
        "metrics": {"full": metrics(full).to_dict(), "observed": metrics(observed).to_dict()},
        "spillover": rec.spillover(),
        "estimation_error_rms": np.sqrt(np.mean(err**2, axis=0)),
        "observer_poles": obs.filter.poles,
    }
