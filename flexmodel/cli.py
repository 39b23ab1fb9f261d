"""Command-line interface: ``flexmodel COMMAND ...``.

Every command takes ``--set NAME=VALUE`` (repeatable) to override a Table 1
parameter by its public name, and ``--json`` for machine-readable output.
Bad input exits with status 2 and a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from . import closedloop, controllability, singular
from .errors import ConfigurationError, FlexmodelError
from .model import SUBSYSTEM_NAMES, check_angle, subsystem
from .paper import POINTS
from .params import PARAM_NAMES, Flebot2Params, parse_assignments
from .util import jsonable

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _params(args: argparse.Namespace) -> Flebot2Params:
    return Flebot2Params().with_values(parse_assignments(args.set or []))


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help=f"override a parameter (SI units); names: {', '.join(PARAM_NAMES)}",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _add_angles(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument(
        "--theta2", type=float, required=required, metavar="DEG",
        help="shoulder angle from the vertical [deg]",
    )  # fmt: skip
    p.add_argument(
        "--theta3", type=float, required=required, metavar="DEG",
        help="elbow angle relative to link 2 [deg]",
    )  # fmt: skip


def _cmd_modes(args: argparse.Namespace) -> int:
    params = _params(args)
    t2 = check_angle("--theta2", args.theta2, "deg")
    t3 = check_angle("--theta3", args.theta3, "deg")
    sub = subsystem(args.subsystem)
    r2, r3 = math.radians(t2), math.radians(t3)
    modes = sub.modes(r2, r3, params)
    sv = controllability.sigma(sub.name, r2, r3, params)
    coupling = controllability.modal_coupling(sub.name, r2, r3, params)
    out = {
        "subsystem": sub.name,
        "theta2_deg": t2,
        "theta3_deg": t3,
        "params": params.to_dict(),
        "free_rad_s": modes.free_rad_s,
        "clamped_rad_s": modes.clamped_rad_s,
        "free_hz": modes.free_rad_s / (2 * math.pi),
        "clamped_hz": modes.clamped_rad_s / (2 * math.pi),
        "sigma": sv["sigma"],
        "sigma_ratio": sv["ratio"],
        "sigma_scaled": sv["sigma_scaled"],
        "sigma_ratio_scaled": sv["ratio_scaled"],
        "det_C2": sv["det_C2"],
        "coupling": coupling["participation"],
        "coupling_reaction": coupling["reaction"],
    }
    if args.json:
        print(json.dumps(jsonable(out)))
        return 0
    print(f"{sub.name} subsystem at theta2 = {t2:g} deg, theta3 = {t3:g} deg")
    changed = {k: v for k, v in params.to_dict().items() if v != getattr(Flebot2Params(), k)}
    if changed:
        print(
            "parameters changed from Table 1: "
            + ", ".join(f"{k}={v:g}" for k, v in changed.items())
        )
    print(
        f"{'mode':>4}  {'clamped [rad/s]':>16}  {'free [rad/s]':>14}  {'clamped [Hz]':>13}  {'free [Hz]':>10}"
    )
    for i, (c, f) in enumerate(zip(modes.clamped_rad_s, modes.free_rad_s), start=1):
        print(
            f"{i:>4}  {c:>16.6f}  {f:>14.6f}  {c / (2 * math.pi):>13.6f}  {f / (2 * math.pi):>10.6f}"
        )
    print("singular values of Gc: " + ", ".join(f"{x:.6g}" for x in np.atleast_1d(sv["sigma"])))
    print(f"sigma_min/sigma_max = {sv['ratio']:.3e} (scaled: {sv['ratio_scaled']:.3e})")
    print(
        "modal participation (0 = uncontrollable): "
        + ", ".join(f"mode {i + 1}: {x:.3e}" for i, x in enumerate(coupling["participation"]))
    )
    return 0


def _cmd_singular(args: argparse.Namespace) -> int:
    params = _params(args)
    values = [check_angle("--theta2", v, "deg") for v in args.theta2]
    points = []
    for t2 in values:
        for pt in singular.singular_points(args.subsystem, math.radians(t2), params):
            points.append(
                {"theta2_deg": t2, "mode": pt.mode, "theta3_deg": math.degrees(pt.theta3)}
            )
    if args.json:
        print(json.dumps(jsonable({"points": points})))
        return 0
    if not points:
        print(f"the {args.subsystem} subsystem has no singular points at the given theta2")
    for row in points:
        print(
            f"theta2 = {row['theta2_deg']:g} deg: mode {row['mode']} uncontrollable "
            f"at theta3 = {row['theta3_deg']:.9f} deg"
        )
    return 0


def _cmd_lines(args: argparse.Namespace) -> int:
    params = _params(args)
    lines = singular.singular_lines(args.subsystem, params)
    if args.json:
        print(json.dumps(jsonable({"lines": singular.lines_json(lines)})))
        return 0
    if not lines:
        ratio, _, t3 = singular.vertical_min_ratio(params)
        print(
            f"the {args.subsystem} subsystem has no singular lines (min sigma_min/sigma_max "
            f"= {ratio:.3e} at theta3 = {math.degrees(t3):.1f} deg)"
        )
    for ln in lines:
        print(
            f"mode {ln.mode}: {'closed' if ln.closed else 'open'} line of {len(ln.theta2)} "
            f"points, theta2 in [{np.degrees(ln.theta2.min()):.2f}, "
            f"{np.degrees(ln.theta2.max()):.2f}] deg (unwrapped)"
        )
    return 0


def _state_names(name: str) -> list[str]:
    coords = list(subsystem(name).coordinates)
    nj = subsystem(name).n_joints
    return coords + ["d" + c for c in coords] + [f"u{i + 1}" for i in range(nj)]


def _loop_json(loop: closedloop.ClosedLoop, params: Flebot2Params) -> dict[str, Any]:
    modes: list[dict[str, Any] | None] = [
        None if m is None else {"mode": m.mode, "real": m.real, "imag": m.imag, "zeta": m.zeta}
        for m in loop.modes
    ]
    for i, m in enumerate(modes):
        if m is None:
            modes[i] = {"mode": i + 1, "real": None, "imag": None, "zeta": None}
    out: dict[str, Any] = {
        "subsystem": loop.name,
        "theta2_deg": math.degrees(loop.theta2),
        "theta3_deg": math.degrees(loop.theta3),
        "law": loop.law,
        "params": params.to_dict(),
        "stabilizable": loop.stabilizable,
        "state_order": _state_names(loop.name),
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


def _cmd_poles(args: argparse.Namespace) -> int:
    params = _params(args)
    t2 = check_angle("--theta2", args.theta2, "deg")
    t3 = check_angle("--theta3", args.theta3, "deg")
    loop = closedloop.closed_loop(
        args.subsystem, math.radians(t2), math.radians(t3), params, args.law
    )
    out = _loop_json(loop, params)
    out["theta2_deg"], out["theta3_deg"] = t2, t3
    if args.json:
        print(json.dumps(jsonable(out)))
        return 0
    print(f"{loop.law} law, {loop.name} subsystem at theta2 = {t2:g} deg, theta3 = {t3:g} deg")
    if not loop.stabilizable:
        print(
            "NOT stabilisable: the pair "
            + ", ".join(f"{p.real:.3g}{p.imag:+.6g}j" for p in loop.uncontrollable)
            + " rad/s cannot be moved by any gain"
        )
    for m in loop.modes:
        if m is not None:
            print(f"mode {m.mode}: pole {m.real:.6g} {m.imag:+.6g}j rad/s, zeta = {m.zeta:.4g}")
    if loop.gain is not None:
        print(f"cost trace(P) = {loop.gain.cost:.8g}")
        print("K = " + np.array2string(loop.gain.K, precision=6))
    return 0


def _point(args: argparse.Namespace) -> tuple[float, float]:
    if args.point is not None:
        if args.theta2 is not None or args.theta3 is not None:
            raise ConfigurationError("give either --point or --theta2/--theta3, not both")
        return POINTS[args.point]
    if args.theta2 is None or args.theta3 is None:
        raise ConfigurationError("give --point A|B or both --theta2 and --theta3 [deg]")
    return check_angle("--theta2", args.theta2, "deg"), check_angle("--theta3", args.theta3, "deg")


def _cmd_step(args: argparse.Namespace) -> int:
    params = _params(args)
    t2, t3 = _point(args)
    plot = Path(args.plot) if args.plot else None
    if plot is not None:
        _writable_dir(str(plot.parent) if str(plot.parent) else ".")
    r = closedloop.step_response(
        math.radians(t2), math.radians(t3), params, law=args.law, duration=args.duration
    )
    ident = closedloop.identify_damping(r, params)
    every = max(1, int(round(0.005 / (r.t[1] - r.t[0]))))
    out = {
        "theta2_deg": t2,
        "theta3_deg": t3,
        "law": args.law,
        "step_deg": math.degrees(r.step_rad),
        "modes": [
            {"mode": m.mode, "real": m.real, "imag": m.imag, "zeta": m.zeta} for m in r.modes
        ],
        "identified": ident,
        "t_s": r.t[::every],
        "theta1_deg": np.degrees(r.theta1[::every]),
        "deflections_mm": {
            c: r.deflections[::every, i] * 1e3 for i, c in enumerate(r.coordinates[1:])
        },
    }
    if plot is not None:
        from . import figures

        fig = figures.step_figure(r, ident)
        fig.savefig(plot, dpi=150)
        out["plot"] = str(plot)
    if args.json:
        print(json.dumps(jsonable(out)))
        return 0
    print(
        f"step of {out['step_deg']:g} deg in theta1 at theta2 = {t2:g} deg, theta3 = {t3:g} deg ({args.law} law)"
    )
    for m, d in zip(r.modes, ident):
        print(
            f"mode {m.mode}: pole zeta = {m.zeta:.4f}; identified from the response: "
            + (
                f"{d['zeta']:.4f} ({d['peaks']} peaks)"
                if math.isfinite(d["zeta"])
                else "none (fewer than 3 peaks: well damped)"
            )
        )
    if plot is not None:
        print(plot)
    return 0


def _cmd_subspace(args: argparse.Namespace) -> int:
    params = _params(args)
    t2 = check_angle("--theta2", args.theta2, "deg")
    t3 = check_angle("--theta3", args.theta3, "deg")
    from .singular import wrap
    from .workspace import subspace_map

    w3 = float(wrap(math.radians(t3)))
    if w3 == 0.0 or abs(w3) == math.pi:
        raise ConfigurationError(
            "theta3 = 0 or 180 deg lies on no elbow branch (arm folded or straight)"
        )
    branch = "theta3_negative" if w3 < 0 else "theta3_positive"
    smap = subspace_map(params, branch)
    sid = smap.subspace_of_joint(math.radians(t2), math.radians(t3))
    out = {
        "theta2_deg": t2,
        "theta3_deg": t3,
        "subspace": sid,
        "branch": branch,
        "count": smap.count,
        "bounded_by": None if sid is None else smap.bounded_by(sid),
    }
    if args.json:
        print(json.dumps(jsonable(out)))
        return 0
    if sid is None:
        print(f"({t2:g}, {t3:g}) deg lies on a singular line ({branch})")
    else:
        lines = ", ".join(f"mode {b['mode']} line {b['line']}" for b in smap.bounded_by(sid))
        print(
            f"({t2:g}, {t3:g}) deg is in subspace {sid} of {smap.count} ({branch}), bounded by {lines}"
        )
    return 0


def _pair(text: str, what: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise ConfigurationError(f"{what} expects T2,T3 in degrees, got {text!r}")
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise ConfigurationError(f"{what} expects T2,T3 in degrees, got {text!r}") from None
    return (
        check_angle(f"{what} theta2", vals[0], "deg"),
        check_angle(f"{what} theta3", vals[1], "deg"),
    )


def _cmd_crossings(args: argparse.Namespace) -> int:
    params = _params(args)
    a, b = _pair(args.start, "--from"), _pair(args.end, "--to")
    from .workspace import crossings

    cr = crossings(tuple(np.radians(a)), tuple(np.radians(b)), params)
    out = {
        "from_deg": list(a),
        "to_deg": list(b),
        "crossings": [
            {
                "theta2_deg": math.degrees(c.theta2),
                "theta3_deg": math.degrees(c.theta3),
                "mode": c.mode,
                "s": c.s,
            }
            for c in cr
        ],
    }
    if args.json:
        print(json.dumps(jsonable(out)))
        return 0
    if not cr:
        print("the segment crosses no singular line")
    for c in out["crossings"]:  # type: ignore[attr-defined]
        print(
            f"s = {c['s']:.9f}: mode {c['mode']} line at ({c['theta2_deg']:.9f}, {c['theta3_deg']:.9f}) deg"
        )
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from . import bench

    res = bench.run(repeats=args.repeats, quick=args.quick)
    print(bench.main_json(res) if args.json else bench.report(res))
    return 0


def _check_out(path: str) -> Path:
    """Check that ``path`` can be a new or existing output folder, creating nothing."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigurationError(f"--out {path!r} exists and is not a folder")
    probe = out.absolute()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigurationError(f"--out {path!r} cannot be created: {str(probe)!r} is a file")
    try:  # a real probe: permissions, read-only file systems, quotas
        fd, tmp = tempfile.mkstemp(prefix=".flexmodel-probe-", dir=probe)
        os.close(fd)
        os.remove(tmp)
    except OSError as exc:
        raise ConfigurationError(f"--out {path!r} is not writable: {exc.strerror}") from None
    return out


def _cmd_reproduce(args: argparse.Namespace) -> int:
    params = _params(args)
    out = _check_out(args.out)
    from .reproduce import OUTPUT_FILES, reproduce

    t0 = time.perf_counter()
    reproduce(out, params, progress=not args.quiet)
    print(f"wrote {len(OUTPUT_FILES)} files to {out.resolve()} in {time.perf_counter() - t0:.1f} s")
    print(
        f"  report: {out / 'report.md'}; summary: {out / 'summary.json'}; figures: fig3-fig7 .png/.svg"
    )
    return 0


def _writable_dir(path: str) -> Path:
    """The output folder, checked before any work is done, then created."""
    out = _check_out(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigurationError(f"--out {path!r} cannot be created: {exc.strerror}") from None
    return out


def _cmd_figures(args: argparse.Namespace) -> int:
    params = _params(args)
    out = _writable_dir(args.out)
    from . import figures

    written = []
    for n in sorted(set(args.fig)):
        fig = getattr(figures, f"fig{n}")(params)
        written += figures.save(fig, out, f"fig{n}")
    for path in written:
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="flexmodel",
        description="Vibration controllability of the flexible manipulator FLEBOT II.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser(
        "modes",
        help="free and clamped vibration frequencies at a configuration",
        description="Free frequencies sqrt(eig((M^-1)_22 K_22)) and clamped frequencies "
        "(joints locked) of a subsystem, ascending, in rad/s.",
    )
    p.add_argument("--subsystem", choices=SUBSYSTEM_NAMES, default="horizontal")
    _add_angles(p)
    _add_common(p)
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser(
        "singular",
        help="every theta3 where a vibration mode is uncontrollable, for given theta2",
        description="Roots theta3 in (-180, 180] of every mode, by Newton on the labelled system.",
    )
    p.add_argument("--subsystem", choices=SUBSYSTEM_NAMES, default="horizontal")
    p.add_argument(
        "--theta2",
        type=float,
        action="append",
        required=True,
        metavar="DEG",
        help="repeatable [deg]",
    )
    _add_common(p)
    p.set_defaults(func=_cmd_singular)

    p = sub.add_parser(
        "lines",
        help="the complete map of singular lines (polylines, split at the seams)",
        description="Singular lines traced by pseudo-arclength continuation on the torus.",
    )
    p.add_argument("--subsystem", choices=SUBSYSTEM_NAMES, default="horizontal")
    _add_common(p)
    p.set_defaults(func=_cmd_lines)

    p = sub.add_parser(
        "subspace",
        help="the controllable subspace of a configuration (Section 4.5)",
        description="ID of the region of the elbow branch, separated by the singular lines, "
        "that contains the configuration (null on a line).",
    )
    _add_angles(p)
    _add_common(p)
    p.set_defaults(func=_cmd_subspace)

    p = sub.add_parser(
        "crossings",
        help="singular-line crossings of a straight joint-space segment",
        description="Every crossing of the segment from --from to --to (linear in the given "
        "angles, no wrap-around), in order along it.",
    )
    p.add_argument(
        "--from",
        dest="start",
        required=True,
        metavar="T2,T3",
        help="start [deg], e.g. --from=-10,41",
    )
    p.add_argument("--to", dest="end", required=True, metavar="T2,T3", help="end [deg]")
    _add_common(p)
    p.set_defaults(func=_cmd_crossings)

    p = sub.add_parser(
        "bench",
        help="benchmark the batched maps against the naive per-point loop",
        description="Rates (configurations per second) and ratios to the naive loop, "
        "median of --repeats runs; a benchmark, not a test.",
    )
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--quick", action="store_true", help="coarse grids (a smoke run)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser(
        "reproduce",
        help="the main job: every figure and number of the paper, with a report",
        description="Compute everything the paper shows and write fig3-fig7 (.png, .svg), "
        "summary.json and report.md into --out.",
    )
    p.add_argument(
        "--out",
        default="reproduce-out",
        metavar="DIR",
        help="output folder (default: reproduce-out)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress display on stderr")
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="override a parameter (SI units)"
    )
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser(
        "poles",
        help="closed-loop poles, gains and cost of a law at a configuration",
        description="Design the law on the design plant (Eq. 13 with the command as a "
        "state) and report the closed-loop poles, the per-mode poles and the gain.",
    )
    p.add_argument("--subsystem", choices=SUBSYSTEM_NAMES, default="horizontal")
    _add_angles(p)
    p.add_argument("--law", choices=closedloop.LAWS, default="lqr")
    _add_common(p)
    p.set_defaults(func=_cmd_poles)

    p = sub.add_parser(
        "step",
        help="simulate the 10 deg theta1 step of Section 5",
        description="Step the theta1 reference from 0 to 10 deg and integrate the closed loop.",
    )
    p.add_argument("--point", choices=sorted(POINTS), help="the paper's point A or B")
    _add_angles(p, required=False)
    p.add_argument("--law", choices=closedloop.LAWS, default="structured")
    p.add_argument("--duration", type=float, default=6.0, metavar="S", help="simulated time [s]")
    p.add_argument("--plot", metavar="FILE", help="write a plot of theta1 and the deflections")
    _add_common(p)
    p.set_defaults(func=_cmd_step)

    p = sub.add_parser("figures", help="write the paper's figures as PNG and SVG")
    p.add_argument(
        "--fig",
        type=int,
        action="append",
        choices=[3, 4, 5, 7],
        required=True,
        help="figure number (repeatable)",
    )
    p.add_argument(
        "--out", default="figures", metavar="DIR", help="output folder (default: figures)"
    )
    _add_common(p)
    p.set_defaults(func=_cmd_figures)
    return parser


#: Options whose value may start with "-" (negative angles such as -inf,
#: pairs such as -10,41), which argparse would otherwise take for an option.
_VALUE_OPTIONS = ("--theta2", "--theta3", "--from", "--to", "--set")


def _join_values(argv: Sequence[str]) -> list[str]:
    """Rewrite ``--theta2 -inf`` as ``--theta2=-inf`` (and likewise)."""
    out: list[str] = []
    it = iter(argv)
    for tok in it:
        if tok in _VALUE_OPTIONS:
            nxt = next(it, None)
            if nxt is None:
                out.append(tok)
            elif nxt.startswith("-") and not nxt.startswith("--"):
                out.append(f"{tok}={nxt}")
            else:
                out += [tok, nxt]
        else:
            out.append(tok)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_values(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.func(args))
    except FlexmodelError as exc:
        print(f"flexmodel {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a reader that stopped (e.g. head)
        sys.stderr.close()
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
