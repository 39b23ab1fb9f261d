"""Commands about the closed loop: ``poles``, ``step`` and ``sensitivity``.

The loop's functions are called through the module :mod:`flexmodel.control.loop`
(``closedloop.closed_loop``), looked up at each call.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from flexmodel import dynamics, shaping
from flexmodel.analysis import frequency_sensitivities, line_sensitivity
from flexmodel.control import closed_loop_sensitivities, warn_large_deflection
from flexmodel.control import loop as closedloop
from flexmodel.core.errors import ConfigurationError, FlexmodelError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.face import paper
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]

#: Spacing of the samples of the step's JSON [s] (every k-th step of the integration).
_STEP_SAMPLE_S = 0.005

# The defaults of the options are the library's (read once, at import).
_POLES_LAW = C.library_default(closedloop.closed_loop, "law")
_STEP_LAW = C.library_default(closedloop.step_response, "law")
_STEP_DURATION = C.library_default(closedloop.step_response, "duration")


# ---------------------------------------------------------------------------
# poles
# ---------------------------------------------------------------------------


def _add_poles(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "poles",
        help="closed-loop poles, gains and cost of a law at a configuration",
        description="Design the law on the design plant (Eq. 13 with the command as a "
        "state) and report the closed-loop poles, the per-mode poles and the gain.",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    p.add_argument("--law", choices=closedloop.LAWS, default=_POLES_LAW)
    C.add_bryson(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_poles)


def _state_names(sub: Subsystem) -> list[str]:
    coords = list(sub.coordinates)
    return coords + ["d" + c for c in coords] + [f"u{i + 1}" for i in range(sub.n_joints)]


def _loop_json(
    loop: closedloop.ClosedLoop, params: Parameters, config: dict[str, float]
) -> dict[str, Any]:
    modes: list[dict[str, Any] | None] = [
        None if m is None else {"mode": m.mode, "real": m.real, "imag": m.imag, "zeta": m.zeta}
        for m in loop.modes
    ]
    for i, m in enumerate(modes):
        if m is None:
            modes[i] = {"mode": i + 1, "real": None, "imag": None, "zeta": None}
    model = loop.sub.model
    out: dict[str, Any] = {
        "model": model.name,
        "subsystem": loop.sub.name,
        **C.angles_json(model, config),
        "law": loop.law,
        "params": params.to_dict(),
        "stabilizable": loop.stabilizable,
        "state_order": _state_names(loop.sub),
        "poles": None if loop.poles is None else [[p.real, p.imag] for p in loop.poles],
        "modes": modes,
        "uncontrollable": [[p.real, p.imag] for p in loop.uncontrollable],
        "K": None if loop.gain is None else loop.gain.K,
        "cost": None if loop.gain is None else loop.gain.cost,
        "Q": loop.weights.Q,
        "R": loop.weights.R,
    }
    if loop.law == "structured":
        g = loop.gain
        for key in ("Fpt", "Fit", "Fpe", "Fie"):
            out[key] = None if g is None else getattr(g, key)
    return out


def _cmd_poles(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    config = C.config(args, model, sub)
    loop = closedloop.closed_loop(sub, config, params, args.law, C.weights(args, sub, params))

    def text() -> Iterator[str]:
        yield f"{loop.law} law, {sub.name} subsystem {C.where(model, config)}"
        if not loop.stabilizable:
            pairs = [p for p in loop.uncontrollable if p.imag >= 0]
            yield (
                f"NOT stabilisable: {len(pairs)} uncontrollable "
                + ("pair " if len(pairs) == 1 else "pairs ")
                + ", ".join(f"{p.real:.3g} +-{p.imag:.6g}j" for p in pairs)
                + " rad/s that no gain can move"
            )
        for m in loop.modes:
            if m is not None:
                yield f"mode {m.mode}: pole {m.real:.6g} {m.imag:+.6g}j rad/s, zeta = {m.zeta:.4g}"
        if loop.gain is not None:
            yield f"cost trace(P) = {loop.gain.cost:.8g}"
            yield "K = " + np.array2string(loop.gain.K, precision=6)

    return C.emit(args, _loop_json(loop, params, config), text)


# ---------------------------------------------------------------------------
# step
# ---------------------------------------------------------------------------


def _add_step(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "step",
        help="simulate the 10 deg step of Section 5 (the subsystem's first joint)",
        description="Step the reference of the subsystem's first joint from 0 to 10 deg and "
        "integrate the closed loop.",
    )
    p.add_argument("--point", choices=sorted(paper.POINTS), help="the paper's point A or B")
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    p.add_argument("--law", choices=closedloop.LAWS, default=_STEP_LAW)
    p.add_argument(
        "--duration",
        type=float,
        default=_STEP_DURATION,
        metavar="S",
        help="simulated time [s]",
    )
    p.add_argument("--plot", metavar="FILE", help="write a plot of the joint and the deflections")
    p.add_argument(
        "--shaper",
        choices=shaping.SHAPER_TYPES,
        help="also run the step shaped for the lightly damped closed-loop modes",
    )
    p.add_argument(
        "--vtol",
        type=float,
        default=None,
        help=f"tolerable vibration of --shaper [-] (default {shaping.DEFAULT_VTOL:g})",
    )
    C.add_bryson(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_step)


def _step_config(args: argparse.Namespace, model: Model, sub: Subsystem) -> dict[str, float]:
    given = any(getattr(args, f"joint_{j}", None) is not None for j in model.joints)
    if args.point is not None:
        if given:
            raise ConfigurationError("give either --point or the joint angles, not both")
        plane = model.plane()
        if plane.vary != ("theta2", "theta3"):
            raise ConfigurationError(
                f"--point names the paper's configurations of (theta2, theta3); model "
                f"{model.name} has ({', '.join(plane.vary)})"
            )
        t2, t3 = paper.POINTS[args.point]
        return {"theta2": math.radians(t2), "theta3": math.radians(t3)}
    try:
        return C.config(args, model, sub)
    except ConfigurationError:
        if sub.configuration and not given:
            raise ConfigurationError(
                "give --point A|B or the joint angles "
                + ", ".join(f"--{j}" for j in sub.configuration)
                + " [deg]"
            ) from None
        raise


def _cmd_step(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    config = _step_config(args, model, sub)
    if args.vtol is not None and args.shaper is None:
        raise ConfigurationError("--vtol is the tolerable vibration of --shaper: give --shaper")
    vtol = shaping.DEFAULT_VTOL if args.vtol is None else args.vtol
    plot = C.plot_file(args.plot)
    w = C.weights(args, sub, params)
    r = closedloop.step_response(
        sub, config, params, law=args.law, duration=args.duration, weights=w
    )
    deflection = warn_large_deflection(sub, r.deflections, params, "the step response")
    ident = closedloop.identify_damping(r, params)
    shaped_out = None
    if args.shaper is not None:
        st = dynamics.shaped_step(
            sub, config, params, args.law, args.shaper, vtol, duration=args.duration, weights=w
        )
        shaped_out = {
            "shaper": None if st.shaper is None else shaping.shaper_report(st.shaper, vtol),
            "residual": {
                f"mode {i + 1}": {"unshaped": float(u), "shaped": float(v)}
                for i, (u, v) in enumerate(zip(st.residual_unshaped, st.residual_shaped))
            },
        }
    every = max(1, int(round(_STEP_SAMPLE_S / (r.t[1] - r.t[0]))))
    joint = sub.joints[r.joint]
    out = {
        "model": model.name,
        **C.angles_json(model, config),
        "law": args.law,
        "step_deg": math.degrees(r.step_rad),
        "modes": [
            {"mode": m.mode, "real": m.real, "imag": m.imag, "zeta": m.zeta} for m in r.modes
        ],
        "identified": ident,
        "deflection": deflection,
        "t_s": r.t[::every],
        # (not f"{joint}_deg": that is the configuration's angle of the joint, above)
        f"{joint}_response_deg": np.degrees(r.stepped[::every]),
        "deflections_mm": {
            c: r.deflections[::every, i] * 1e3 for i, c in enumerate(r.coordinates[sub.n_joints :])
        },
    }
    if shaped_out is not None:
        out["shaped"] = shaped_out
    if plot is not None:
        from flexmodel.face import figures

        C.save_plot(figures.step_figure(r, ident), plot)
        out["plot"] = str(plot)

    def text() -> Iterator[str]:
        yield f"step of {out['step_deg']:g} deg in {joint} {C.where(model, config)} ({args.law} law)"
        for m, d in zip(r.modes, ident):
            yield f"mode {m.mode}: pole zeta = {m.zeta:.4f}; identified from the response: " + (
                f"{d['zeta']:.4f} ({d['peaks']} peaks)"
                if math.isfinite(d["zeta"])
                else "none (fewer than 3 peaks: well damped)"
            )
        if deflection:
            c, d = max(deflection.items(), key=lambda kv: kv[1]["fraction"])
            yield (
                f"largest deflection: {d['link']} {d['max_m'] * 1e3:.4g} mm at {c} (relative to "
                f"its root), {100 * d['fraction']:.3g} % of its length"
            )
        if shaped_out is not None:
            residuals: dict[str, dict[str, float]] = shaped_out["residual"]  # type: ignore[assignment]
            for k, v in residuals.items():
                yield f"{k}: residual vibration {v['unshaped']:.3e} unshaped, {v['shaped']:.3e} shaped"
        if plot is not None:
            yield str(plot)

    return C.emit(args, out, text)


# ---------------------------------------------------------------------------
# sensitivity
# ---------------------------------------------------------------------------


def _add_sensitivity(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "sensitivity",
        help="exact derivatives of a singular line, the frequencies and the closed-loop poles",
        description="For the point of mode --mode's line nearest to the configuration along "
        "the second angle at its first angle: d(angle)/d(parameter); d(omega)/d(parameter) of "
        "every clamped and free mode; d Re(pole)/d(parameter) of the LQR loop.",
    )
    C.add_subsystem(p, model)
    C.add_joints(p, model)
    p.add_argument("--mode", type=int, default=None, help="the mode whose line (default: nearest)")
    C.add_bryson(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_sensitivity)


def _cmd_sensitivity(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    config = C.config(args, model, sub)
    out: dict[str, Any] = {
        "model": model.name,
        "subsystem": sub.name,
        **C.angles_json(model, config),
    }
    names = model.Params.NAMES
    if sub.n_joints == 1 and len(model.configuration) == 2:
        plane = model.plane()
        a, b = plane.vary
        modes = [args.mode] if args.mode else list(range(1, sub.n_elastic + 1))
        best = None
        for md in modes:
            try:
                r = line_sensitivity(sub, config, md, params)
            except ConfigurationError:
                if args.mode:
                    raise
                continue
            rb: float = r["b"]  # type: ignore[assignment]
            dist = abs(math.remainder(rb - model.theta(config)[plane.index[1]], 2 * math.pi))
            if best is None or dist < best[0]:
                best = (dist, r)
        if best is None:
            raise ConfigurationError("no singular point on this cut")
        r = best[1]
        db: dict[str, float] = r["db"]  # type: ignore[assignment]
        out["line"] = {
            "mode": r["mode"],
            f"{a}_deg": math.degrees(float(r["a"])),  # type: ignore[arg-type]
            f"{b}_deg": math.degrees(float(r["b"])),  # type: ignore[arg-type]
            f"d{b}_deg": {n: math.degrees(db[n]) for n in names},
        }
    fs = frequency_sensitivities(sub, config, params)
    out["frequencies"] = {"clamped": fs["clamped"], "free": fs["free"]}
    try:
        cl = closed_loop_sensitivities(sub, config, params, C.weights(args, sub, params))
        out["closed_loop"] = {"real": cl["real"], "dreal": cl["dreal"]}
    except (ConfigurationError, FlexmodelError) as exc:
        out["closed_loop"] = {"note": str(exc)}

    def table(title: str, unit: str, rows: dict[str, Any]) -> Iterator[str]:
        """One row per parameter that moves anything, one column per mode."""
        width = len(next(iter(rows.values()))) if rows else 0
        yield title
        yield f"  {'parameter':<10} {'unit':<11}" + "".join(
            f"{'mode ' + str(k + 1):>14}" for k in range(width)
        )
        for n, v in rows.items():
            if any(v):
                yield f"  {n:<10} {model.Params.UNITS[n]:<11}" + "".join(
                    f"{float(x):>+14.6g}" for x in v
                )
        yield f"  (values in {unit} per unit of the parameter; rows that are all zero omitted)"

    def text() -> Iterator[str]:
        yield f"{model.name}: {sub.name} subsystem {C.where(model, config)}"
        if "line" in out:
            ln = out["line"]
            yield f"mode {ln['mode']} line at " + ", ".join(
                f"{k} = {v:.6f}"
                for k, v in ln.items()
                if k.endswith("_deg") and not k.startswith("d")
            )
            for n, v in ln[f"d{model.plane().vary[1]}_deg"].items():
                if v:
                    yield f"  d/d{n}: {v:+.6g} deg per {model.Params.UNITS[n]}"
        yield from table("clamped frequencies, d omega / d p:", "rad/s", fs["clamped"])
        yield from table("free frequencies, d omega / d p:", "rad/s", fs["free"])
        if "note" in out["closed_loop"]:
            yield f"closed loop: {out['closed_loop']['note']}"
        else:
            yield "LQR closed-loop poles, Re s: " + ", ".join(
                f"{float(x):.6g}" for x in out["closed_loop"]["real"]
            )
            yield from table("d Re(s) / d p:", "1/s", out["closed_loop"]["dreal"])

    return C.emit(args, out, text)


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "poles": _add_poles,
    "step": _add_step,
    "sensitivity": _add_sensitivity,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
