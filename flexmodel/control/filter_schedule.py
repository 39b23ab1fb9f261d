"""The Kalman filter of :mod:`flexmodel.control.estimation` sampled, and scheduled on the configuration.

:func:`discrete_filter` is the continuous filter under a zero-order hold of the
command and the measurement (exact for held inputs: what a sampled
controller runs); :func:`scheduled_filter` grids the filter gain over a box of
the plane as :func:`flexmodel.dynamics.scheduled_gains` grids the law's gains,
linearly interpolated between the nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from flexmodel.control.estimation import (
    STATE_PSD,
    TORQUE_PSD,
    NotDetectableError,
    kalman,
    process_noise,
)
from flexmodel.control.plant import design_plant
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_scalar

__all__ = ["discrete_filter", "ScheduledFilter", "scheduled_filter"]


def discrete_filter(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, L: np.ndarray, period: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The continuous filter under a zero-order hold of ``v`` and ``y``: ``x_hat+ = F x_hat + G v + H y``.

    Exact for ``v`` and ``y`` held over the period (the augmented exponential).

    Parameters
    ----------
    A, B, C, D : ndarray
        The plant and its sensors.
    L : ndarray (n, ny)
        The filter gain.
    period : float
        The sample period [s], > 0.

    Returns
    -------
    F : ndarray (n, n)
        ``expm((A - L C) T)``.
    G : ndarray (n, m)
        Input of the held ``v``.
    H : ndarray (n, ny)
        Input of the held ``y``.

    Raises
    ------
    ConfigurationError
        If the period is not positive.
    """
    T = check_scalar(period, "filter period", "s", low=0.0, low_open=True)
    n, m, ny = A.shape[0], B.shape[1], C.shape[0]
    aug = np.zeros((n + m + ny, n + m + ny))
    aug[:n, :n] = A - L @ C
    aug[:n, n : n + m] = B - L @ D
    aug[:n, n + m :] = L
    E = scipy.linalg.expm(aug * T)
    return E[:n, :n], E[:n, n : n + m], E[:n, n + m :]


@dataclass(frozen=True)
class ScheduledFilter:
    """Filter gains ``L(a, b)`` on a grid of a plane's box, interpolated (as the law's gains are).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    plane : Plane
        The plane of the schedule.
    interpolants : list of list
        ``casadi.interpolant`` per entry of ``L``.
    grid_not_detectable : list of (float, float)
        Grid nodes where the sensors do not detect the plant [rad] (filled from a neighbour).
    """

    sub: Subsystem
    plane: Plane
    interpolants: list[list[Any]]
    grid_not_detectable: list[tuple[float, float]]

    def gain(self, theta: np.ndarray) -> np.ndarray:
        """The filter gain at the joint vector ``theta`` [rad].

        Parameters
        ----------
        theta : ndarray
            The joint vector [rad].

        Returns
        -------
        ndarray (n, ny)
            ``L`` there.
        """
        a, b = (float(theta[i]) for i in self.plane.index)
        return np.array([[float(f([a, b])) for f in row] for row in self.interpolants])


def scheduled_filter(
    sub: Subsystem,
    box: tuple[tuple[float, float], tuple[float, float]],
    outputs: Any,
    V: np.ndarray,
    params: Parameters | None = None,
    torque_psd: float = TORQUE_PSD,
    state_psd: float = STATE_PSD,
    step_deg: float = 1.0,
    plane: Plane | None = None,
) -> ScheduledFilter:
    """Kalman gains on a grid of the plane's box [rad], linearly interpolated.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    box : ((float, float), (float, float))
        ``((a_lo, a_hi), (b_lo, b_hi))`` [rad].
    outputs : callable
        ``outputs(theta, A, B) -> (C, D)``: the sensors at a configuration.
    V : ndarray (ny, ny)
        Measurement noise density [unit^2 s].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    torque_psd, state_psd : float, optional
        The process noise of :func:`process_noise`.
    step_deg : float, optional
        Grid spacing [deg].
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    ScheduledFilter
        The interpolated gains.

    Raises
    ------
    ConfigurationError
        If the grid is too large.
    NumericalError
        If no grid node is detectable.
    """
    plane = sub.model.plane() if plane is None else plane
    h = math.radians(check_scalar(step_deg, "step_deg", "deg", low=0.0, low_open=True))
    ga = np.arange(box[0][0] - h, box[0][1] + 2 * h, h)
    gb = np.arange(box[1][0] - h, box[1][1] + 2 * h, h)
    if len(ga) * len(gb) > 40_000:
        raise ConfigurationError("the filter-scheduling grid is too large: use a coarser step_deg")
    Ls: dict[tuple[int, int], np.ndarray] = {}
    bad: list[tuple[float, float]] = []
    for i, a in enumerate(ga):
        for j, b in enumerate(gb):
            th = plane.theta(a, b)
            A, B = design_plant(sub, th, params)
            Cm, _ = outputs(th, A, B)
            try:
                Ls[i, j] = kalman(A, Cm, process_noise(sub, th, params, torque_psd, state_psd),
                                  V).L  # fmt: skip
            except (NotDetectableError, NumericalError):
                bad.append((float(a), float(b)))
    if not Ls:
        raise NumericalError("no grid node of the filter schedule is detectable")
    for i in range(len(ga)):
        for j in range(len(gb)):
            if (i, j) not in Ls:
                near = min(Ls, key=lambda ij: (ij[0] - i) ** 2 + (ij[1] - j) ** 2)
                Ls[i, j] = Ls[near]
    n, ny = Ls[0, 0].shape
    interps = []
    for r in range(n):
        row = []
        for c in range(ny):
            vals = np.array([[Ls[i, j][r, c] for j in range(len(gb))] for i in range(len(ga))])
            row.append(ca.interpolant(f"L_{r}_{c}", "linear", [ga, gb], vals.ravel(order="F")))
        interps.append(row)
    return ScheduledFilter(sub, plane, interps, bad)
