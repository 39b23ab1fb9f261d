"""Scenarios of the nonlinear model: a move or a step of the first joint under a law.

:func:`simulate_scenario` sets up and runs what ``flexmodel simulate`` runs: the
joints free, on velocity servos following a minimum-jerk move, or a step of the
first joint under a sampled LQR / Eq. (14) law on that joint's subsystem, its
gains fixed at the start or scheduled on the configuration, its reference step
optionally shaped for the lightly damped closed-loop modes.

>>> from flexmodel import load_model
>>> from flexmodel.dynamics import simulate_scenario
>>> model = load_model("flebot2")
>>> start = model.theta({"theta2": -0.1745, "theta3": 0.7156})
>>> run = simulate_scenario(model, 1.0, 1e-3, start, law="lqr", step=0.1745)  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexmodel.analysis import Line, singular_lines
from flexmodel.control import closed_loop
from flexmodel.control.loop import LAWS
from flexmodel.control.weights import Weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.plane import Plane
from flexmodel.core.validation import check_scalar
from flexmodel.dynamics.nonlinear import (
    Gains,
    MinimumJerk,
    SimulationResult,
    fixed_gains,
    scheduled_gains,
    simulate_nonlinear,
)
from flexmodel.dynamics.shaped_steps import closed_loop_shaper
from flexmodel.shaping import DEFAULT_VTOL

__all__ = [
    "SCENARIO_LAWS",
    "DEFAULT_SCENARIO_LAW",
    "MOVE_TIME",
    "ScenarioRun",
    "law_subsystem",
    "simulate_scenario",
]

#: What drives the joints: ``"none"`` (all free), ``"servo"`` (the velocity
#: servos follow the move), or a law of :mod:`flexmodel.control` on the
#: subsystem of the first joint.
SCENARIO_LAWS: tuple[str, ...] = ("none", "servo", *LAWS)

#: The default of :data:`SCENARIO_LAWS`.
DEFAULT_SCENARIO_LAW = "servo"

#: Duration of the minimum-jerk move [s].
MOVE_TIME = 2.0


@dataclass(frozen=True)
class ScenarioRun:
    """A simulated scenario.

    Parameters
    ----------
    result : SimulationResult
        The run.
    law : str
        One of :data:`SCENARIO_LAWS`.
    subsystem : str or None
        The subsystem the law acts on (None for ``"none"`` and ``"servo"``).
    gains : Gains or None
        The law's gains (fixed, or scheduled: ``gains.fixed is None``).
    """

    result: SimulationResult
    law: str
    subsystem: str | None
    gains: Gains | None


def law_subsystem(model: Model) -> Subsystem | None:
    """The subsystem a law of :func:`simulate_scenario` acts on, or None.

    The subsystem of the model's first joint, if that joint is its only input
    (FLEBOT II: the horizontal subsystem of ``theta1``).

    Parameters
    ----------
    model : Model
        The robot.

    Returns
    -------
    Subsystem or None
        The subsystem, or None.
    """
    first = model.joints[0]
    sub = next(
        (model.subsystem(n) for n in model.subsystem_names if first in model.subsystem(n).joints),
        None,
    )
    return sub if sub is not None and sub.n_joints == 1 else None


def simulate_scenario(
    model: Model,
    duration: float,
    dt: float,
    start: Sequence[float] | np.ndarray,
    end: Sequence[float] | np.ndarray | None = None,
    *,
    law: str = DEFAULT_SCENARIO_LAW,
    step: float = 0.0,
    move_time: float = MOVE_TIME,
    schedule: bool = False,
    plane: Plane | None = None,
    shaper: str | None = None,
    vtol: float = DEFAULT_VTOL,
    params: Parameters | None = None,
    initial: Mapping[str, float] | None = None,
    weights: Weights | None = None,
    **options: Any,
) -> ScenarioRun:
    """Set up and run one scenario of the full nonlinear model.

    Parameters
    ----------
    model : Model
        The robot.
    duration, dt : float
        Simulated time and output step [s].
    start : sequence of float
        Joint angles at the start, every joint of the model in chain order [rad].
    end : sequence of float, optional
        Joint angles at the end of the move [rad]; default ``start`` (no move).
    law : str
        One of :data:`SCENARIO_LAWS`: ``"none"``: every joint free (the move is
        not followed); ``"servo"``: the velocity servos follow the minimum-jerk
        move from ``start`` to ``end``, the first joint to ``start[0] + step``;
        ``"lqr"`` or ``"structured"``: the law on :func:`law_subsystem` steps
        the first joint's reference by ``step`` while the other joints' servos
        follow the move.
    step : float
        Step of the first joint [rad] (``"servo"`` and the laws).
    move_time : float
        Duration of the move [s], > 0.
    schedule : bool
        The law's gains scheduled on the configuration over the box of the
        move in ``plane`` (frozen near the singular lines), instead of fixed
        at ``start``.
    plane : Plane, optional
        The plane of two angles of the schedule; default ``model.plane()``.
    shaper : str, optional
        A shaper type of :data:`flexmodel.shaping.SHAPER_TYPES`: the law's
        reference step shaped for the lightly damped poles of the closed loop
        at ``start`` (:func:`flexmodel.dynamics.closed_loop_shaper`).
    vtol : float
        Tolerable vibration of the shaper [-].
    params : Parameters, optional
        Model parameters (default: nominal).
    initial : mapping, optional
        Coordinates [rad, m] set by name at the start, over ``start``.
    weights : Weights, optional
        The LQ weights of the laws (default: :func:`~flexmodel.control.default_weights`,
        Bryson's rule).
    **options
        Further keyword arguments of :func:`flexmodel.dynamics.simulate_nonlinear`
        (``control_period``, ``gravity_compensation``, ``gravity_deflection``,
        ``rtol``, ``atol``, ``progress``, ...).

    Returns
    -------
    ScenarioRun
        The run, the law's subsystem and its gains.

    Raises
    ------
    ConfigurationError
        If ``law`` is unknown, a law is asked of a model without
        :func:`law_subsystem`, a schedule of a plane without two angles, or a
        value is out of range (``move_time <= 0``, ``duration``, ``dt``, a
        move longer than the run, ...).
    """
    if law not in SCENARIO_LAWS:
        raise ConfigurationError(f"law must be one of {', '.join(SCENARIO_LAWS)}, got {law!r}")
    step = check_scalar(step, "step of the first joint", "rad")
    end = start if end is None else end
    duration = check_scalar(duration, "duration", "s", low=0.0, low_open=True)
    move_time = check_scalar(move_time, "move time", "s", low=0.0, low_open=True)
    moves = bool(np.any(np.asarray(end, dtype=float) != np.asarray(start, dtype=float)))
    if (moves or (law == "servo" and step != 0)) and move_time > duration:
        raise ConfigurationError(
            f"the move time {move_time:g} s is longer than the duration {duration:g} s: the "
            "move would not end within the simulation"
        )
    first = model.joints[0]
    init = dict(zip(model.joints, start))
    init.update(initial or {})
    move = MinimumJerk(tuple(start), tuple(end), 0.0, move_time)
    law_sub = None
    gains = None
    modes: dict[str, str] = {}
    steps = None
    reference = None
    if law == "none":
        modes = {j: "free" for j in model.joints}
    elif law == "servo":
        end_first = list(end)
        end_first[0] = start[0] + step
        move = MinimumJerk(tuple(start), tuple(end_first), 0.0, move_time)
    else:
        sub = law_subsystem(model)
        if sub is None:
            raise ConfigurationError(
                f"law {law!r} acts on the single-input subsystem of {first}; model "
                f"{model.name} has none"
            )
        law_sub = sub.name
        if schedule:
            plane = model.plane() if plane is None else plane
            if len(plane.vary) != 2:
                raise ConfigurationError("a schedule needs a plane of two angles")
            lines: list[Line] = singular_lines(sub, params, plane=plane)
            ia, ib = plane.index
            box = (
                (min(start[ia], end[ia]), max(start[ia], end[ia])),
                (min(start[ib], end[ib]), max(start[ib], end[ib])),
            )
            gains = scheduled_gains(
                sub, box, params, law, lines=lines, plane=plane, weights=weights
            )
        else:
            gains = fixed_gains(sub, start, params, law, weights)
        reference = {first: float(start[0] + step)}
        if shaper is not None:
            loop = closed_loop(sub, start, params, law, weights)
            sh = closed_loop_shaper(loop, shaper, vtol)
            if sh is not None:
                steps = [
                    (t, {first: float(start[0] + step * c)})
                    for t, c in zip(sh.times_s, np.cumsum(sh.amplitudes))
                ]
    res = simulate_nonlinear(
        model, duration, dt, params=params, initial=init, modes=modes or None, move=move,
        law_subsystem=law_sub, gains=gains, reference=reference, reference_steps=steps,
        **options,
    )  # fmt: skip
    return ScenarioRun(res, law, law_sub, gains)
