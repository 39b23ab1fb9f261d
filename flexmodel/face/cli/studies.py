"""Commands over many parameter sets: ``sweep`` and ``design`` (:mod:`flexmodel.studies`)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Iterator

from flexmodel import studies
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.core.validation import check_integer
from flexmodel.face.cli import common as C
from flexmodel.studies import sweeps  # write_outputs: not re-exported by flexmodel.studies

__all__ = ["COMMANDS", "register"]

_SWEEP_STEP = C.library_default(studies.sweep, "step_deg")
_SWEEP_TIMEOUT = C.library_default(studies.sweep, "scheduler_timeout")


def _two_angle_model(model: Model, command: str) -> None:
    if len(model.configuration) != 2:
        raise ConfigurationError(
            f"{command} works on models whose configuration is a plane of two angles; model "
            f"{model.name} depends on {len(model.configuration)} "
            f"({', '.join(model.configuration) or 'none'}), and {command} does not take slices"
        )


# ---------------------------------------------------------------------------
# sweep
# ---------------------------------------------------------------------------


def _add_sweep(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "sweep",
        help="singular lines, distances and subspaces over a grid of parameters (Dask)",
        description="For every parameter set of the grid: frequencies at --at, every singular "
        "line, the distance from --at to the nearest line, subspaces per branch, the smallest "
        "sigma ratio; results.csv, lines.npz and distance.png in --out.",
    )
    p.add_argument("--vary", dest="vary_param", action="append", metavar="NAME=LO:HI:N")
    p.add_argument("--at", dest="at_config", action="append", metavar="A,B", help="[deg]")
    p.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="an existing Dask scheduler, [tcp://]HOST:PORT",
    )  # fmt: skip
    p.add_argument(
        "--scheduler-timeout", type=float, default=None, metavar="S",
        help=f"how long to wait for --scheduler to answer [s] (default {_SWEEP_TIMEOUT:g})",
    )  # fmt: skip
    p.add_argument(
        "--workers", type=int, default=None, metavar="N",
        help="LocalCluster worker processes, >= 1 (default: the machine's cores)",
    )  # fmt: skip
    p.add_argument("--serial", action="store_true", help="no Dask")
    p.add_argument("--cold", action="store_true", help="no warm starts")
    p.add_argument(
        "--step", type=float, default=_SWEEP_STEP, metavar="DEG",
        help=f"largest spacing of the lines' points (default {_SWEEP_STEP:g}; distances are exact)",
    )  # fmt: skip
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--quiet", action="store_true")
    C.add_subsystem(p, model)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace, model: Model) -> int:
    _two_angle_model(model, "sweep")
    if not (math.isfinite(args.step) and 0 < args.step <= 2):
        raise ConfigurationError(f"--step must be in (0, 2] deg, got {args.step}")
    vary = studies.parse_vary(args.vary_param or [], model)
    at = [C.pair(a, "--at", model.plane().vary) for a in (args.at_config or [])]
    if not at:
        raise ConfigurationError("give at least one --at A,B [deg]")
    params = C.params(args, model)
    both = sorted(set(vary) & {item.partition("=")[0].strip() for item in args.set or []})
    if both:
        raise ConfigurationError(f"{both[0]} is given by both --set and --vary: give one")
    if args.workers is not None:
        check_integer(args.workers, "--workers", low=1)
    if args.scheduler is not None:
        sweeps.check_scheduler_address(args.scheduler)
    timeout = _SWEEP_TIMEOUT if args.scheduler_timeout is None else args.scheduler_timeout
    if not (math.isfinite(timeout) and timeout > 0):
        raise ConfigurationError(f"--scheduler-timeout must be > 0 [s], got {timeout:g}")
    if args.serial:  # no Dask: its options would be parsed and ignored
        for name, value in (("--scheduler", args.scheduler), ("--workers", args.workers),
                            ("--scheduler-timeout", args.scheduler_timeout)):  # fmt: skip
            if value is not None:
                raise ConfigurationError(f"--serial runs without Dask: {name} does not apply")
    if args.scheduler_timeout is not None and args.scheduler is None:
        raise ConfigurationError(
            "--scheduler-timeout is how long to wait for --scheduler: give one (a local "
            "cluster is started, not waited for)"
        )
    C.check_out(args.out)
    res = studies.sweep(
        model, vary, at, args.subsystem, scheduler=args.scheduler, workers=args.workers,
        warm=not args.cold, distributed=not args.serial, progress=not args.quiet,
        step_deg=args.step, params=params, scheduler_timeout=timeout,
    )  # fmt: skip
    out = C.writable_dir(args.out)
    paths = sweeps.write_outputs(res, out, model.plane().vary)
    from flexmodel.face.figures.sweeps import sweep_distance  # Matplotlib: only when drawing

    fig = sweep_distance(res, model.plane().vary)
    if fig is not None:
        fig.savefig(out / "distance.png", dpi=130)
        paths.append(out / "distance.png")
    summary = {
        "sets": len(res.lines), "rows": len(res.rows), "engine": res.engine,
        "parameters_changed": res.manifest["changed"],
        "seconds": res.seconds, "warm_starts": res.warm_starts, "cold_starts": res.cold_starts,
        "files": [str(p) for p in paths],
    }  # fmt: skip

    def text() -> Iterator[str]:
        yield (
            f"{summary['sets']} parameter sets ({res.warm_starts} warm, {res.cold_starts} cold) "
            f"in {res.seconds:.1f} s on {res.engine}"
        )
        if res.manifest["changed"]:
            yield "parameters changed: " + ", ".join(
                f"{k}={v:g}" for k, v in res.manifest["changed"].items()
            )
        for p_ in paths:
            yield str(p_)

    return C.emit(args, summary, text)


# ---------------------------------------------------------------------------
# design
# ---------------------------------------------------------------------------


def _add_design(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "design",
        help="choose parameters that keep configurations clear of the singular lines",
        description="Maximise the smallest distance [deg] from the --keep-clear configurations "
        "to any singular line over the --vary bounds, or, with --margin, meet that distance at "
        "the least change from the nominal values (trust-region SLP with casadi.nlpsol and "
        "exact sensitivities); the optimum is verified by tracing the lines afresh.",
    )
    p.add_argument("--keep-clear", dest="keep_clear", action="append", metavar="A,B",
                   help="a configuration of the plane's two angles [deg] (repeatable)")  # fmt: skip
    p.add_argument("--vary", dest="vary_bounds", action="append", metavar="NAME=LO:HI",
                   help="a parameter and its bounds [SI units] (repeatable)")  # fmt: skip
    p.add_argument("--margin", type=float, default=None, metavar="DEG",
                   help="required distance [deg]: least change that meets it")  # fmt: skip
    p.add_argument("--grid", type=int, default=None, metavar="N",
                   help="points per parameter of the starting scan (default 5, or 3 for three)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    C.add_subsystem(p, model)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_design)


def _cmd_design(args: argparse.Namespace, model: Model) -> int:
    _two_angle_model(model, "design")
    plane = model.plane()
    keep = [C.pair(a, "--keep-clear", plane.vary) for a in (args.keep_clear or [])]
    if not keep:
        raise ConfigurationError("give at least one --keep-clear A,B [deg]")
    bounds = studies.parse_bounds(args.vary_bounds or [], model)
    if args.grid is not None and args.grid < 0:
        raise ConfigurationError(f"--grid must be >= 0, got {args.grid}")
    sub = model.subsystem(args.subsystem)
    res = studies.design_clearance(
        sub, keep, bounds, args.margin, C.params(args, model), plane, grid=args.grid,
        progress=not args.quiet,
    )  # fmt: skip
    out = {"model": model.name, "subsystem": sub.name, **res.to_json()}

    def text() -> Iterator[str]:
        units = model.Params.UNITS
        yield ", ".join(f"{n} = {v:.6g} {units[n]}" for n, v in res.values.items()) + (
            f" (nominal {', '.join(f'{v:g}' for v in res.nominal.values())})"
        )
        for d in out["distances"]:
            yield (
                f"  ({d['theta2_deg']:g}, {d['theta3_deg']:g}) deg: {d['distance_deg']:.4f} deg "
                f"from a line of mode {d['nearest_mode']}"
            )
        v = res.verified
        yield (
            f"verified by tracing afresh: smallest distance {v['min_distance_deg']:.4f} deg "
            f"(difference {v['max_difference_deg']:.1e} deg)"
        )

    C.emit(args, out, text)
    if res.margin_deg is not None and not res.met:
        print(
            f"flexmodel design: the margin of {res.margin_deg:g} deg cannot be met within the "
            f"bounds; the result keeps {res.verified['min_distance_deg']:.4f} deg",
            file=sys.stderr,
        )
        return 1
    return 0


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "sweep": _add_sweep,
    "design": _add_design,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
