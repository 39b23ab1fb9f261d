"""The minimum-jerk point-to-point move of the joints, the servos' reference in a run."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.core.errors import ConfigurationError

__all__ = [
    "MinimumJerk",
]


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
