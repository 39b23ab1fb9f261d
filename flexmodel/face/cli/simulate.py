"""The ``simulate`` command: the full nonlinear model (:func:`flexmodel.dynamics.simulate_scenario`)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from flexmodel import dynamics, shaping
from flexmodel.control import loop as closedloop
from flexmodel.control import warn_large_deflection
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.core.validation import check_angle, check_scalar
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]

_RTOL = C.library_default(dynamics.simulate_nonlinear, "rtol")
_ATOL = C.library_default(dynamics.simulate_nonlinear, "atol")
_STEP = C.library_default(dynamics.simulate_scenario, "step")


def _add_simulate(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="simulate the full nonlinear model (servo, laws, scheduled gains, shaped steps)",
        description="Integrate Eq. (1)-(2) with CVODES: the joints free, on velocity servos "
        "following a minimum-jerk move, or under a sampled LQR / Eq. (14) law on the first "
        "joint's subsystem; q in rad and m. The linear model of Eq. (4) is about e = 0: with "
        "gravity the static deflection (a few mm for FLEBOT II) shifts the frequencies (5.6e-4 "
        "relative for mode 2 at A); compare with it at --set g=0.",
    )
    p.add_argument("--from", dest="start", metavar="A,B", help="start of the move [deg]")
    p.add_argument("--to", dest="end", metavar="A,B", help="end of the move [deg]")
    C.add_joints(p, model)
    p.add_argument(
        f"--{model.joints[0]}-step", dest="first_step", type=float, default=None,
        metavar="DEG", help=f"step of {model.joints[0]} [deg] (default {math.degrees(_STEP):g})",
    )  # fmt: skip
    p.add_argument(
        "--law", choices=(*dynamics.SCENARIO_LAWS, "lqg"), default=dynamics.DEFAULT_SCENARIO_LAW
    )
    p.add_argument(
        "--sensor", action="append", metavar="SPEC",
        help="lqg: a sensor (coord:NAME, rate:NAME, strain:LINK:x|y, torsion:LINK, "
        "accel:LINK:x|y|z, optional @SD)",
    )  # fmt: skip
    p.add_argument(
        "--noise", action="append", type=float, metavar="SD",
        help="lqg: noise standard deviation per sample of each --sensor, in order [its unit]",
    )  # fmt: skip
    p.add_argument(
        "--seed", type=int, default=None, help="lqg: seed of the measurement noise (default 0)"
    )
    p.add_argument("--schedule", action="store_true", help="gains scheduled on the configuration")
    p.add_argument("--shaper", choices=shaping.SHAPER_TYPES)
    p.add_argument(
        "--vtol",
        type=float,
        default=None,
        help=f"tolerable vibration of the --shaper [-] (default {shaping.DEFAULT_VTOL:g})",
    )
    p.add_argument("--initial", action="append", metavar="NAME=VALUE", help="a coordinate [rad, m]")
    p.add_argument("--gravity-deflection", action="store_true", help="start at e0 (Eq. 3)")
    p.add_argument(
        "--no-gravity-compensation",
        action="store_true",
        help="tau = 0 instead of g1(q) at free joints",
    )
    p.add_argument(
        "--move-time",
        type=float,
        default=None,
        metavar="S",
        help=f"duration of the move or the servo's step [s] (default {dynamics.MOVE_TIME:g})",
    )
    p.add_argument(
        "--control-period", type=float, default=None, metavar="S", help="law sampling [s]"
    )
    p.add_argument("--duration", type=float, required=True, metavar="S")
    p.add_argument("--dt", type=float, required=True, metavar="S", help="output step [s]")
    p.add_argument("--rtol", type=float, default=_RTOL)
    p.add_argument("--atol", type=float, default=_ATOL)
    p.add_argument("--plot", metavar="FILE", help="write a plot")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    C.add_plane(p)
    C.add_bryson(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args: argparse.Namespace, model: Model) -> int:
    if args.law == "lqg":
        return _cmd_lqg(args, model)
    if args.sensor or args.noise or args.seed is not None:
        raise ConfigurationError("--sensor, --noise and --seed go with --law lqg")
    if args.vtol is not None and args.shaper is None:
        raise ConfigurationError("--vtol is the tolerable vibration of a --shaper: give one")
    params = C.params(args, model)
    plot = C.plot_file(args.plot)
    first = model.joints[0]
    moving = args.start is not None or args.end is not None
    # the plane matters only for a move --from/--to and for a schedule
    if moving or args.schedule:
        plane = C.plane(args, model) if model.configuration else model.plane()
    elif args.vary is not None or args.fix:
        raise ConfigurationError(
            "--vary and --fix choose the plane of a move --from/--to or of --schedule; "
            "without them give the joint angles (" + ", ".join(f"--{j}" for j in model.joints) + ")"
        )
    else:
        plane = None
    joints_given = [j for j in model.joints if getattr(args, f"joint_{j}", None) is not None]
    # start and end configurations
    if moving:
        assert plane is not None
        if args.start is None or args.end is None or len(plane.vary) != 2:
            raise ConfigurationError("--from and --to go together, on a plane of two angles")
        if joints_given:
            raise ConfigurationError(
                f"--{joints_given[0]} and --from/--to both set the start: the joints outside "
                "the plane are fixed with --fix JOINT=DEG"
            )
        a = np.radians(C.pair(args.start, "--from", plane.vary))
        b = np.radians(C.pair(args.end, "--to", plane.vary))
        start = plane.theta(a[0], a[1])
        end = plane.theta(b[0], b[1])
    else:
        cfg = {}
        for j in joints_given:
            cfg[j] = math.radians(check_angle(f"--{j}", getattr(args, f"joint_{j}"), "deg"))
        start = end = model.theta(cfg)
    step = _first_step(args, first)
    initial = C.assignments(args.initial, "--initial")
    for name in initial:
        if name in model.joints and (moving or name in joints_given):
            raise ConfigurationError(
                f"--initial {name} and "
                + ("--from" if moving else f"--{name}")
                + f" both set the starting angle of {name}: give one"
            )
    move_time = check_scalar(
        dynamics.MOVE_TIME if args.move_time is None else args.move_time, "--move-time", "s"
    )
    duration = check_scalar(args.duration, "--duration", "s", low=0.0, low_open=True)
    if move_time > duration and (args.move_time is not None or moving or args.law == "servo"):
        raise ConfigurationError(
            f"--move-time {move_time:g} s is longer than --duration {duration:g} s: the move "
            "would not end within the simulation"
        )
    _check_law_options(args, model, moving)
    # The law's options, checked in the CLI's words (simulate_scenario checks them too,
    # in its own) once the library has accepted the move (a move of no time first).
    if args.law in closedloop.LAWS and move_time > 0:
        if dynamics.law_subsystem(model) is None:
            raise ConfigurationError(
                f"--law {args.law} acts on the single-input subsystem of {first}; model "
                f"{model.name} has none"
            )
        if args.schedule and (plane is None or len(plane.vary) != 2):
            raise ConfigurationError("--schedule needs a plane of two angles")
    law_sub = dynamics.law_subsystem(model) if args.law in closedloop.LAWS else None
    weights = None if law_sub is None else C.weights(args, law_sub, params)
    if args.bryson and weights is None:
        raise ConfigurationError("--bryson sets the LQ weights of --law lqr or structured")
    run = dynamics.simulate_scenario(
        model, args.duration, args.dt, start, end, law=args.law, step=step,
        move_time=move_time, schedule=args.schedule, plane=plane, shaper=args.shaper,
        vtol=shaping.DEFAULT_VTOL if args.vtol is None else args.vtol, params=params,
        initial=initial, weights=weights,
        control_period=args.control_period,
        gravity_compensation=not args.no_gravity_compensation,
        gravity_deflection=args.gravity_deflection, rtol=args.rtol, atol=args.atol,
        progress=None if not args.quiet else False,
    )  # fmt: skip
    res = run.result
    deflection: dict[str, Any] = {}
    for name in model.subsystem_names:
        s = model.subsystem(name)
        cols = [model.coordinates.index(c) for c in s.coordinates[s.n_joints :]]
        deflection.update(warn_large_deflection(s, res.q[:, cols], params, "the simulation"))
    residual_sub = run.subsystem or C.default_subsystem(model)
    residual = dynamics.residual_modal_amplitudes(res, residual_sub, params)
    out: dict[str, Any] = {
        "model": model.name,
        "t": res.t,
        "q": {c: res.q[:, i] for i, c in enumerate(model.coordinates)},
        "qdot": {c: res.qd[:, i] for i, c in enumerate(model.coordinates)},
        "energy": res.total_energy,
        "residual": residual,
        "deflection": deflection,
        "run_time_s": res.seconds,
    }
    gains = run.gains
    if gains is not None and gains.fixed is None:
        out["gains"] = {
            "frozen_samples": sum(1 for n in res.gain_notes if n == "frozen"),
            "not_stabilizable_grid_deg": np.degrees(np.array(gains.grid_not_stabilizable)),
        }

    def text() -> Iterator[str]:
        yield f"{model.name}: {args.law} law, {len(res.t)} samples in {res.seconds:.2f} s"
        E = res.total_energy
        yield f"energy: {E[0]:.6g} J -> {E[-1]:.6g} J"
        for k, v in residual.items():
            yield f"residual vibration of {k} ({residual_sub}): {v:.3e} sqrt(kg) m"
        if plot is not None:
            yield str(plot)

    if plot is not None:
        from flexmodel.face import figures

        C.save_plot(figures.simulation_figure(res, residual_sub), plot)
        out["plot"] = str(plot)
    return C.emit(args, out, text)


def _first_step(args: argparse.Namespace, first: str) -> float:
    """The step of the first joint [rad] (``--<first>-step``, default the library's)."""
    deg = math.degrees(_STEP) if args.first_step is None else args.first_step
    return math.radians(check_angle(f"--{first}-step", deg, "deg"))


def _check_law_options(args: argparse.Namespace, model: Model, moving: bool) -> None:
    """Refuse the options the chosen law does not use (rather than parse and ignore them)."""
    if args.law not in closedloop.LAWS:
        for opt, name in (("shaper", "--shaper"), ("schedule", "--schedule"),
                          ("control_period", "--control-period")):  # fmt: skip
            if getattr(args, opt) not in (None, False):
                raise ConfigurationError(
                    f"{name} acts on the sampled law of --law {' or '.join(closedloop.LAWS)}; "
                    f"--law {args.law} has none"
                )
    cp, dt = args.control_period, args.dt
    if cp is not None and cp != 0 and dt is not None and math.isfinite(cp) and dt > 0:
        k = round(cp / dt)
        if k < 1 or abs(k * dt - cp) > 1e-9 * cp:  # the library would round it to k dt
            raise ConfigurationError(
                f"--control-period {cp:g} s must be 0 (a continuous law) or a whole multiple "
                f"of --dt {dt:g} s: the law is sampled on the output grid"
            )
    if args.law == "none":
        given = [n for n, v in ((f"--{model.joints[0]}-step", args.first_step),
                                ("--move-time", args.move_time)) if v is not None]  # fmt: skip
        if moving:
            given.append("--from/--to")
        if given:
            raise ConfigurationError(
                f"{given[0]} sets a move or a step, and --law none frees every joint (it "
                "follows none): start from the joint angles or --initial"
            )


def _cmd_lqg(args: argparse.Namespace, model: Model) -> int:
    """``--law lqg``: the LQR on the Kalman estimate, against full-state LQR."""
    from flexmodel.dynamics import output_feedback as of

    params = C.params(args, model)
    first = model.joints[0]
    sub = dynamics.law_subsystem(model)
    if sub is None:
        raise ConfigurationError(
            f"--law lqg acts on the single-input subsystem of {first}; model {model.name} has none"
        )
    if not args.sensor:
        raise ConfigurationError("--law lqg needs at least one --sensor SPEC")
    # every option of the other laws: refused here rather than parsed and ignored
    for opt in ("shaper", "vtol", "start", "end", "control_period", "schedule", "initial",
                "gravity_deflection", "no_gravity_compensation", "move_time", "bryson",
                "vary", "fix", "plot"):  # fmt: skip
        if getattr(args, opt) not in (None, False):
            name = {"start": "from", "end": "to"}.get(opt, opt).replace("_", "-")
            raise ConfigurationError(
                f"--{name} does not go with --law lqg (the law and the filter run at --dt, "
                "from rest at the joint angles given, on the nominal LQ weights)"
            )
    outputs, sensors = of.sensor_outputs(sub, args.sensor, params)
    if args.noise and len(args.noise) != len(sensors):
        raise ConfigurationError(
            f"--noise gives {len(args.noise)} levels for {len(sensors)} sensors: one per --sensor"
        )
    sd = args.noise or [s.noise_sd for s in sensors]
    for s, v in zip(sensors, sd):
        check_scalar(v, f"--noise of {s.spec}", s.unit, low=0.0, low_open=True)
    cfg = {}
    for j in model.joints:
        if getattr(args, f"joint_{j}", None) is not None:
            cfg[j] = math.radians(check_angle(f"--{j}", getattr(args, f"joint_{j}"), "deg"))
    start = model.theta(cfg)
    step = _first_step(args, first)
    cmp = of.compare_lqg(
        model, args.duration, args.dt, start, outputs, sd, params=params, step=step,
        seed=0 if args.seed is None else args.seed, rtol=args.rtol, atol=args.atol,
    )  # fmt: skip
    run, full = cmp["lqg"], cmp["lqr"]
    res = run.result
    states = list(sub.coordinates) + [f"d{c}" for c in sub.coordinates]
    states += [f"u_{j}" for j in sub.joints]
    out: dict[str, Any] = {
        "model": model.name,
        "law": "lqg",
        "sensors": [s.spec for s in sensors],
        "noise_sd": list(sd),
        "seed": 0 if args.seed is None else args.seed,
        "t": res.t,
        "q": {c: res.q[:, i] for i, c in enumerate(model.coordinates)},
        "q_full_state_lqr": {c: full.q[:, i] for i, c in enumerate(model.coordinates)},
        "residual_lqg": cmp["residual_lqg"],
        "residual_lqr": cmp["residual_lqr"],
        "final_error_lqg_rad": cmp["final_error_lqg_rad"],
        "final_error_lqr_rad": cmp["final_error_lqr_rad"],
        "rms_difference_rad": cmp["rms_difference_rad"],
        "estimation_error_rms": dict(zip(states, cmp["estimation_error_rms"])),
        "filter_poles": {"real": cmp["filter_poles"].real, "imag": cmp["filter_poles"].imag},
        "run_time_s": res.seconds,
    }

    def text() -> Iterator[str]:
        yield (f"{model.name}: lqg ({', '.join(s.spec for s in sensors)}, seed {out['seed']}) "
               f"against full-state lqr, {len(res.t)} samples")  # fmt: skip
        yield (f"{first} error at the end: lqg {cmp['final_error_lqg_rad']:.3e} rad, "
               f"lqr {cmp['final_error_lqr_rad']:.3e} rad; RMS difference "
               f"{cmp['rms_difference_rad']:.3e} rad")  # fmt: skip
        for k in cmp["residual_lqg"]:
            yield (f"residual vibration of {k}: lqg {cmp['residual_lqg'][k]:.3e}, "
                   f"lqr {cmp['residual_lqr'][k]:.3e} sqrt(kg) m")  # fmt: skip
        slow = min(cmp["filter_poles"], key=lambda z: -z.real)
        yield f"slowest filter pole: {slow.real:.4g}{slow.imag:+.4g}j rad/s"

    return C.emit(args, out, text)


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {"simulate": _add_simulate}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
