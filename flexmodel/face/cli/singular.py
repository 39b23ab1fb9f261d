"""Commands about where controllability is lost: ``singular``, ``lines``, ``subspace``, ``crossings``."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from flexmodel.analysis import (
    DEFAULT_MODES,
    branches,
    controllability_number,
    crossings,
    lines_json,
    min_ratio_bounds,
    select_modes,
    singular_lines,
    singular_points,
    subspace_map,
)
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.core.validation import check_angle
from flexmodel.face.cli import common as C
from flexmodel.face.cli import observe as O
from flexmodel.numerics import wrap

__all__ = ["COMMANDS", "register"]


def _add_modes(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--modes",
        metavar="K-L",
        help=f"the modes to look at, e.g. 1-3 or 1,4-6 (default the first {DEFAULT_MODES})",
    )


def _modes(args: argparse.Namespace, sub: Any, out: dict[str, Any]) -> tuple[int, ...]:
    """The selected modes; when not every mode, said in ``out`` (JSON) and returned."""
    chosen = select_modes(getattr(args, "modes", None), sub.n_elastic)
    if len(chosen) < sub.n_elastic:
        out["modes"] = list(chosen)
        out["modes_note"] = (
            f"modes {', '.join(map(str, chosen))} of {sub.n_elastic} (--modes to choose)"
        )
    return chosen


# ---------------------------------------------------------------------------
# singular
# ---------------------------------------------------------------------------


def _add_singular(subparsers: C.Subparsers, model: Model) -> None:
    try:
        plane = model.plane() if len(model.configuration) <= 2 else None
    except ConfigurationError:  # (a prismatic configuration variable: said when the command runs)
        plane = None
    first = plane.vary[0] if plane is not None and len(plane.vary) == 2 else None
    p = subparsers.add_parser(
        "singular",
        help="every configuration of a cut where a vibration mode is uncontrollable",
        description="On a plane of two angles: every second angle in (-180, 180] at the "
        "given first angle(s) (repeatable); on one angle: every value; by Newton on the "
        "labelled system.",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model, repeat=first)
    C.add_plane(p)
    _add_modes(p)
    O.add_sensor(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_singular)


def _cmd_singular(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    points: list[dict[str, Any]] = []
    out: dict[str, Any] = {"points": points}
    modes = _modes(args, sub, out) if sub.n_elastic else None
    sensors = getattr(args, "sensor", None)

    def find(v: float | None, plane: Any) -> list[Any]:
        if sensors:  # where the sensor set cannot see a mode (flexmodel.analysis.observability)
            out["sensors"] = list(sensors)
            return O.sensor_points(sub, sensors, v, params, plane, modes)
        return singular_points(sub, v, params, plane=plane, modes=modes)

    if sub.d == 0 or not model.configuration:
        c = controllability_number(sub, params)
        out["configuration_dimension"] = 0
        out["controllability"] = c
        out["note"] = (
            f"the {sub.name} subsystem depends on no joint angle: no singular set, one "
            "controllability number"
        )
    else:
        if len(sub.configuration) == 1 and getattr(args, "vary", None) is None:
            plane = model.plane(sub.configuration)
        else:
            plane = C.plane(args, model)
        cut = plane.vary[0] if len(plane.vary) == 2 else None
        for j in model.joints:
            if j != cut and getattr(args, f"joint_{j}", None) is not None:
                raise ConfigurationError(
                    f"--{j} is not a cut of this plane: singular takes "
                    + (f"the cuts --{cut} DEG (repeatable)" if cut else "no joint angle here")
                    + "; the other joints are fixed with --fix JOINT=DEG"
                )
        if len(plane.vary) == 2:
            a = plane.vary[0]
            values = getattr(args, f"joint_{a}", None) or []
            if not isinstance(values, list):  # only the default plane's cut repeats
                values = [values]
            if not values:
                raise ConfigurationError(f"give --{a} DEG (repeatable): the cuts of the plane")
            for v in values:
                va = check_angle(f"--{a}", v, "deg")
                for pt in find(math.radians(va), plane):
                    points.append(
                        {
                            f"{a}_deg": va,
                            "mode": pt.mode,
                            f"{plane.vary[1]}_deg": math.degrees(pt.angles[-1]),
                        }
                    )
        else:
            b = plane.vary[0]
            for pt in find(None, plane):
                points.append({"mode": pt.mode, f"{b}_deg": math.degrees(pt.angles[-1])})

    def text() -> Iterator[str]:
        if "note" in out:
            yield f"{out['note']}: sigma_min/sigma_max = {out['controllability']['ratio']:.3e}"
            return
        if "modes_note" in out:
            yield out["modes_note"]
        if not points:
            yield f"the {sub.name} subsystem has no singular points on the given cuts"
        for row in points:
            yield ", ".join(f"{k} = {v:.9g}" for k, v in row.items())

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# lines
# ---------------------------------------------------------------------------


def _add_lines(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "lines",
        help="the complete map of singular lines (polylines, split at the seams)",
        description="Singular lines traced by pseudo-arclength continuation on the torus.",
    )
    C.add_subsystem(p, model)
    C.add_plane(p)
    _add_modes(p)
    O.add_sensor(p)
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="processes tracing the modes at once (default 1; each loads the model)",
    )
    C.add_common(p, model)
    p.set_defaults(func=_cmd_lines)


def _cmd_lines(args: argparse.Namespace, model: Model) -> int:
    """One schema for every subsystem shape (docs/user-guide/cli.md, the command line).

    ``model``, ``subsystem``, ``inputs`` (its joints), ``plane`` (the two angle
    names), ``modes`` (those traced), ``lines`` (polylines, empty where there
    are none), ``untraced`` (the branches the continuation could not follow to
    their end, with why), ``note`` (why there are no lines, else null),
    ``workers`` (the processes that traced them) and ``min_sigma_ratio`` (the
    smallest sigma_min/sigma_max of Gc on a 2-deg grid of the plane, with its
    angles).
    """
    if args.workers < 1:
        raise ConfigurationError(f"--workers must be at least 1 [-], got {args.workers}")
    if args.workers > 1 and getattr(args, "sensor", None):
        raise ConfigurationError(
            "--workers: the observability lines of --sensor are traced in one process"
        )
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    plane = C.plane(args, model)
    out: dict[str, Any] = {
        "model": model.name,
        "subsystem": sub.name,
        "inputs": sub.n_joints,
        "plane": list(plane.vary),
        "modes": [],
        "lines": [],
        "untraced": [],
        "note": None,
        "workers": 1,
    }
    lines: list[Any] = []
    modes_note = None
    if len(plane.vary) != 2 or sub.d < 2:
        out["note"] = (
            f"the {sub.name} subsystem of model {model.name} depends on "
            f"{', '.join(sub.configuration) or 'no joint angle'}: no singular lines "
            "(its singular set is points or nothing: flexmodel singular)"
        )
    elif getattr(args, "sensor", None):
        chosen_s: dict[str, Any] = {}
        out["modes"] = list(_modes(args, sub, chosen_s))
        modes_note = chosen_s.get("modes_note")
        out.update(O.sensor_lines(sub, args.sensor, params, plane, tuple(out["modes"])))
        lines = out.pop("_lines", [])
    elif sub.n_joints != 1:
        out["note"] = (
            f"the {sub.name} subsystem has {sub.n_joints} inputs: no singular lines "
            "(the lines are where one input loses a mode)"
        )
    else:
        chosen: dict[str, Any] = {}
        modes = _modes(args, sub, chosen)
        out["modes"] = list(modes)
        modes_note = chosen.get("modes_note")
        lines = singular_lines(
            sub, params, plane=plane, modes=modes, progress=True, workers=args.workers
        )
        out["workers"] = min(args.workers, len(modes))
        out["lines"] = lines_json(lines)
        out["untraced"] = [{"mode": ln.mode, "failure": ln.failure} for ln in lines if ln.failure]
    least = min_ratio_bounds(sub, params, plane=plane)
    at: dict[str, float] = {}
    if len(plane.vary) == 2:
        at = dict(zip(plane.vary, (least.a, least.b)))
    elif len(plane.vary) == 1:
        at = {plane.vary[0]: least.b}
    out["min_sigma_ratio"] = {
        # a ratio without a correct digit is not printed as a number (relative_sv)
        "ratio": least.ratio if least.resolved else None,
        "lower": least.lower,
        "upper": least.upper,
        "resolved": least.resolved,
        "grid_points": least.points,
        **({f"{k}_deg": math.degrees(v) for k, v in at.items()} if least.resolved else {}),
    }

    def text() -> Iterator[str]:
        if out["note"] is not None:
            yield out["note"]
        if modes_note:
            yield modes_note
        for ln in lines:
            yield (
                f"mode {ln.mode}: {'closed' if ln.closed else 'open'} line of {len(ln.a)} "
                f"points, {plane.vary[0]} in [{np.degrees(ln.a.min()):.2f}, "
                f"{np.degrees(ln.a.max()):.2f}] deg (unwrapped)"
                + (f"; not followed to its end: {ln.failure}" if ln.failure else "")
            )
        if not least.resolved:
            yield (
                f"min sigma_min/sigma_max: below {least.upper:.1e}, not resolved in double "
                f"precision ({least.points} of {least.grid} grid points: the Krylov matrix of "
                f"{sub.n_elastic} modes; read the time-scaled ratio, flexmodel modes)"
            )
            return
        where = ", ".join(
            f"{k[:-4]} = {v:.1f} deg"
            for k, v in out["min_sigma_ratio"].items()
            if k.endswith("_deg")
        )
        yield (
            f"min sigma_min/sigma_max on a 2-deg grid = {least.ratio:.3e} at {where}"
            if where
            else f"sigma_min/sigma_max = {least.ratio:.3e} (no joint angle to vary)"
        )

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# subspace
# ---------------------------------------------------------------------------


def _add_subspace(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "subspace",
        help="the controllable subspace of a configuration (Section 4.5)",
        description="ID of the region of the elbow branch, separated by the singular lines, "
        "that contains the configuration (null on a line).",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    C.add_plane(p)
    _add_modes(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_subspace)


def _cmd_subspace(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    plane = C.plane(args, model)
    if len(plane.vary) != 2:
        raise ConfigurationError("controllable subspaces need a plane of two joint angles")
    a, b = plane.vary
    for j in model.joints:
        if j not in plane.vary and getattr(args, f"joint_{j}", None) is not None:
            raise ConfigurationError(
                f"--{j} is not an angle of the plane ({a}, {b}): the other joints are fixed "
                "with --fix JOINT=DEG"
            )
    vals = []
    for j in (a, b):
        v = getattr(args, f"joint_{j}", None)
        if v is None:
            raise ConfigurationError(f"give --{j} DEG")
        vals.append(check_angle(f"--{j}", v, "deg"))
    t2, t3 = vals
    w3 = float(wrap(math.radians(t3)))
    if w3 == 0.0 or abs(w3) == math.pi:
        raise ConfigurationError(
            f"{b} = 0 or 180 deg lies on no elbow branch (arm folded or straight)"
        )
    names = branches(plane)
    branch = names[0] if w3 < 0 else names[1]
    note: dict[str, Any] = {}
    modes = _modes(args, sub, note)
    smap = subspace_map(sub, params, branch, plane, modes=None if "modes" not in note else modes)
    sid = smap.subspace_of_joint(math.radians(t2), math.radians(t3))
    out = {
        f"{a}_deg": t2,
        f"{b}_deg": t3,
        "subspace": sid,
        "branch": branch,
        "count": smap.count,
        "bounded_by": None if sid is None else smap.bounded_by(sid),
        **note,
    }

    def text() -> Iterator[str]:
        if note:
            yield note["modes_note"]
        if sid is None:
            yield f"({t2:g}, {t3:g}) deg lies on a singular line ({branch})"
        else:
            lines = ", ".join(f"mode {b_['mode']} line {b_['line']}" for b_ in smap.bounded_by(sid))
            yield (
                f"({t2:g}, {t3:g}) deg is in subspace {sid} of {smap.count} ({branch}), "
                f"bounded by {lines}"
            )

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# crossings
# ---------------------------------------------------------------------------


def _add_crossings(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "crossings",
        help="singular-line crossings of a straight joint-space segment",
        description="Every crossing of the segment from --from to --to (linear in the given "
        "angles, no wrap-around), in order along it.",
    )
    p.add_argument(
        "--from", dest="start", required=True, metavar="A,B", help="start [deg], e.g. --from=-10,41"
    )
    p.add_argument("--to", dest="end", required=True, metavar="A,B", help="end [deg]")
    C.add_subsystem(p, model)
    C.add_plane(p)
    _add_modes(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_crossings)


def _cmd_crossings(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    plane = C.plane(args, model)
    if len(plane.vary) != 2:
        raise ConfigurationError("crossings need a plane of two joint angles")
    a, b = C.pair(args.start, "--from", plane.vary), C.pair(args.end, "--to", plane.vary)
    note: dict[str, Any] = {}
    modes = _modes(args, sub, note) if sub.n_elastic else None
    cr = crossings(
        sub, tuple(np.radians(a)), tuple(np.radians(b)), params, plane=plane, modes=modes
    )
    ka, kb = (f"{n}_deg" for n in plane.vary)
    rows = [{ka: math.degrees(c.a), kb: math.degrees(c.b), "mode": c.mode, "s": c.s} for c in cr]
    out = {"subsystem": sub.name, "plane": list(plane.vary), "from_deg": list(a),
           "to_deg": list(b), "crossings": rows, **note}  # fmt: skip

    def text() -> Iterator[str]:
        if note:
            yield note["modes_note"]
        if not cr:
            yield "the segment crosses no singular line"
        for c in rows:
            yield f"s = {c['s']:.9f}: mode {c['mode']} line at ({c[ka]:.9f}, {c[kb]:.9f}) deg"

    return C.emit(args, out, text)


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "singular": _add_singular,
    "lines": _add_lines,
    "subspace": _add_subspace,
    "crossings": _add_crossings,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
