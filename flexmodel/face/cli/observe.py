"""Commands about what a sensor set sees: ``observe`` (and ``--sensor`` of ``singular``/``lines``).

``flexmodel observe --sensor SPEC [--sensor ...] --<joint> DEG ...`` prints the per-mode
readings of the set, the singular values of the servo-loop observability matrix and whether
every mode is observable (:func:`flexmodel.analysis.observability.observe`).  The sensor
specs are those of :mod:`flexmodel.core.sensors`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from typing import Any

from flexmodel.analysis.lines import lines_json
from flexmodel.analysis.observability import (
    observe,
    unobservable_lines,
    unobservable_points,
    unobservable_set_points,
)
from flexmodel.core.model import Model, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register", "add_sensor", "sensor_points", "sensor_lines"]


def add_sensor(p: argparse.ArgumentParser, required: bool = False) -> None:
    """``--sensor SPEC`` (repeatable; the specs of :mod:`flexmodel.core.sensors`)."""
    p.add_argument(
        "--sensor",
        action="append",
        required=required,
        metavar="SPEC",
        help="a sensor KIND:TARGET[:AXIS][@NOISE_SD]: coord:NAME, rate:NAME, strain:LINK:x|y, "
        "torsion:LINK, accel:LINK:x|y|z (repeatable; with singular/lines: where the set "
        "cannot see a mode instead of where the actuators lose it)",
    )


def _add_observe(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "observe",
        help="what a sensor set sees of each vibration mode at a configuration",
        description="Per clamped mode: each sensor's reading of unit modal amplitude, "
        "their norm; the singular values of the servo-loop observability matrix.",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    add_sensor(p, required=True)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_observe)


def _cmd_observe(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    config = C.config(args, model, sub)
    out: dict[str, Any] = {
        "model": model.name,
        "subsystem": sub.name,
        "configuration_deg": {j: C.degrees(v) for j, v in config.items()},
        **observe(sub, args.sensor, config, params),
    }

    def text() -> Iterator[str]:
        for md in out["modes"]:
            reads = ", ".join(f"{k} {v:.4g}" for k, v in md["per_sensor"].items())
            yield (
                f"mode {md['mode']} ({md['frequency_rad_s']:.4g} rad/s): ||C psi|| = "
                f"{md['observability']:.4g} ({reads})"
                + ("" if md["observable"] else "  UNOBSERVABLE")
            )
        yield "sigma: " + ", ".join(f"{s:.4g}" for s in out["sigma"])
        yield "every mode observable" if out["observable"] else "some mode is unobservable"

    return C.emit(args, out, text)


def sensor_points(
    sub: Subsystem,
    sensors: list[str],
    value: float | None,
    params: Parameters,
    plane: Plane,
    modes: tuple[int, ...] | None,
) -> list[Any]:
    """The unobservable points of a cut (the ``singular --sensor`` path).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : list of str
        The sensor specs.
    value : float or None
        The cut's first angle [rad] (a 2-D plane).
    params : Parameters
        The parameters.
    plane : Plane
        The plane.
    modes : tuple of int or None
        The modes looked at.

    Returns
    -------
    list of UnobservablePoint
        The points (``mode``, ``angles``).
    """
    return unobservable_points(sub, sensors, value, params, plane, modes)


def sensor_lines(
    sub: Subsystem,
    sensors: list[str],
    params: Parameters,
    plane: Plane,
    modes: tuple[int, ...] | None,
) -> dict[str, Any]:
    """``lines`` and ``untraced`` (one sensor) or ``points`` (a set) of the ``lines --sensor`` path.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : list of str
        The sensor specs.
    params : Parameters
        The parameters.
    plane : Plane
        A 2-D plane.
    modes : tuple of int or None
        The modes traced.

    Returns
    -------
    dict
        ``lines`` (JSON polylines), ``untraced``, ``points`` (a set's isolated points,
        ``mode`` and ``<angle>_deg``) and ``sensors``.
    """
    out: dict[str, Any] = {"sensors": list(sensors), "lines": [], "untraced": [], "points": []}
    if len(sensors) == 1:
        lines = unobservable_lines(sub, sensors[0], params, plane, modes)
        out["lines"] = lines_json(lines)
        out["untraced"] = [{"mode": ln.mode, "failure": ln.failure} for ln in lines if ln.failure]
        out["_lines"] = lines
    else:
        for pt in unobservable_set_points(sub, sensors, params, plane, modes):
            out["points"].append(
                {
                    "mode": pt.mode,
                    **{f"{n}_deg": math.degrees(a) for n, a in zip(pt.names, pt.angles)},
                }
            )
    return out


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {"observe": _add_observe}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
