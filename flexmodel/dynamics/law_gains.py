"""The gains of a law on one subsystem in a run: fixed, or scheduled on the configuration.

:func:`fixed_gains` designs one gain at a configuration; :func:`scheduled_gains`
designs them on a grid of the subsystem's configuration and interpolates,
frozen near the singular lines where the design degenerates.  Both return a
:class:`Gains`, whose ``gain(theta)`` the simulation asks at every control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.analysis.lines import Line, distance_to_lines
from flexmodel.control.loop import closed_loop
from flexmodel.control.weights import Weights, default_weights
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.numerics.continuation import wrap

__all__ = [
    "Gains",
    "fixed_gains",
    "scheduled_gains",
]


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
    _built : dict, optional
        Internal: the interpolants joined in one Function, built on first use.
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
    _built: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def _shape(self) -> tuple[int, int]:
        return len(self.interpolants), len(self.interpolants[0])

    def _table(self) -> ca.Function:
        """Every entry's interpolant in one Function of (a, b): one call per control period."""
        if "table" not in self._built:
            x = ca.MX.sym("ab", 2)
            cols = [row[c](x) for c in range(self._shape()[1]) for row in self.interpolants]
            self._built["table"] = ca.Function("K_table", [x], [ca.vertcat(*cols)])
        return self._built["table"]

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
        K = np.array(self._table()(np.array([wrap(a), wrap(b)]))).reshape(self._shape(), order="F")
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
