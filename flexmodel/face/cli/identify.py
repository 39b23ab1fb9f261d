"""The ``identify`` command: fit parameters to measured frequencies, or design the measurements.

``flexmodel identify --measured FILE.csv --vary NAME[,NAME...]`` fits
(:func:`flexmodel.studies.identify`); ``flexmodel identify --design --vary ...
--candidates GRID --count N`` chooses the measurements
(:func:`flexmodel.studies.design`).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from flexmodel import studies
from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.core.model import Model
from flexmodel.face.cli import common as C
from flexmodel.studies.measurements import KINDS

__all__ = ["COMMANDS", "register"]

_REL_SIGMA = C.library_default(studies.read_measurements, "relative_sigma")


def _add_identify(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "identify",
        help="identify parameters from measured frequencies; or design the measurements",
        description="Weighted least squares of the parameters --vary on the measured "
        "frequencies of --measured FILE.csv (columns subsystem, <joint>_deg, kind, mode, "
        "omega_rad_s[, sigma_rad_s]; docs/user-guide/identify.md): estimates, standard "
        "deviations, correlations, and the combinations the data cannot determine.  With "
        "--design: the --count measurements among --candidates that determine --vary best.",
    )
    p.add_argument("--measured", metavar="FILE.csv", help="the measured frequencies")
    p.add_argument(
        "--vary", required=True, metavar="NAME[,NAME...]", help="the parameters to identify"
    )
    p.add_argument(
        "--start", action="append", metavar="NAME=VALUE",
        help="start value of a varied parameter [SI] (default: the model's value; repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--prior", action="append", metavar="NAME=VALUE:SD",
        help="Gaussian prior on a varied parameter [SI] (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--sigma-rel", type=float, default=_REL_SIGMA, metavar="REL",
        help="standard deviation of a frequency without sigma_rad_s, relative "
        f"(default {_REL_SIGMA:g})",
    )  # fmt: skip
    p.add_argument("--plot", metavar="FILE", help="measured and fitted frequencies")
    p.add_argument("--design", action="store_true", help="design the measurements instead")
    p.add_argument(
        "--candidates", metavar="GRID|FILE.csv",
        help="with --design: candidate rows, e.g. theta2=0:180:15,theta3=-90:90:30 "
        "[,subsystem=A+B][,kind=clamped+free][,mode=1+2]",
    )  # fmt: skip
    p.add_argument("--count", type=int, metavar="N", help="with --design: rows to choose")
    p.add_argument("--out", metavar="FILE.csv", help="with --design: write the chosen rows")
    C.add_common(p, model)
    p.set_defaults(func=_cmd_identify)


def _vary(text: str, model: Model) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise ParameterError("--vary expects NAME[,NAME...]")
    for n in names:
        if n not in model.Params.NAMES:
            raise ParameterError(
                f"unknown parameter {n!r} in --vary for model {model.name}; "
                f"known: {', '.join(model.Params.NAMES)}"
            )
    return names


def _priors(items: Sequence[str] | None, model: Model) -> dict[str, studies.Prior]:
    out: dict[str, studies.Prior] = {}
    for item in items or []:
        name, sep, rest = item.partition("=")
        value, sep2, sd = rest.partition(":")
        name = name.strip()
        if not (sep and sep2 and name):
            raise ParameterError(f"--prior expects NAME=VALUE:SD, got {item!r}")
        unit = model.Params.UNITS.get(name, "SI")
        try:
            out[name] = studies.Prior(float(value), float(sd))
        except ValueError:
            raise ParameterError(
                f"--prior {name}: VALUE and SD must be numbers [{unit}], got {rest!r}"
            ) from None
    return out


def _cmd_identify(args: argparse.Namespace, model: Model) -> int:
    if not (math.isfinite(args.sigma_rel) and 0 < args.sigma_rel < 1):
        raise ConfigurationError(f"--sigma-rel must be in (0, 1) [-], got {args.sigma_rel}")
    vary = _vary(args.vary, model)
    start = C.assignments(args.start, "--start")
    priors = _priors(args.prior, model)
    params = C.params(args, model)
    if args.design:
        return _design(args, model, vary, priors, params)
    for opt in ("candidates", "count", "out"):
        if getattr(args, opt) is not None:
            raise ConfigurationError(f"--{opt} belongs to --design")
    if args.measured is None:
        raise ConfigurationError("identify needs --measured FILE.csv (or --design)")
    plot = C.plot_file(args.plot)
    rows = studies.read_measurements(args.measured, model, args.sigma_rel)
    res = studies.identify(model, rows, vary, start, priors, params)
    out: dict[str, Any] = {"model": model.name, **res.to_json()}
    if plot is not None:
        C.save_plot(_figure(model, res), plot)
        out["plot"] = str(plot)

    def text() -> Iterator[str]:
        yield (
            f"{model.name}: {len(rows)} measured frequencies, {len(vary)} parameters, "
            f"{res.iterations} iterations, cost {res.cost:.6g}"
        )
        yield f"{'parameter':>10}  {'estimate':>14}  {'std':>12}  {'std/est':>9}  unit"
        for n in vary:
            e, s = res.estimates[n], res.std[n]
            rel = s / e if math.isfinite(s) else math.inf
            yield f"{n:>10}  {e:>14.8g}  {s:>12.4g}  {rel:>9.3%}  {model.Params.UNITS[n]}"
        yield "identifiable: " + ("yes" if res.identifiable else "no")
        for note in res.notes:
            yield "note: " + note
        yield "singular values of the scaled Jacobian: " + ", ".join(
            f"{x:.4g}" for x in res.singular_values
        )
        yield f"{'line':>5}  {'subsystem':>10}  {'kind':>7}  {'mode':>4}  {'measured':>12}  " + (
            f"{'model':>12}  {'(m-o)/sigma':>11}"
        )
        for r in res.residuals:
            yield (
                f"{r['line']:>5}  {r['subsystem']:>10}  {r['kind']:>7}  {r['mode']:>4}  "
                f"{r['omega_rad_s']:>12.6f}  {r['model_rad_s']:>12.6f}  {r['normalised']:>11.3f}"
                + ("  ambiguous" if r["ambiguous"] else "")
            )
        if plot is not None:
            yield f"plot: {plot}"

    return C.emit(args, out, text)


def _design(
    args: argparse.Namespace,
    model: Model,
    vary: tuple[str, ...],
    priors: dict[str, studies.Prior],
    params: Any,
) -> int:
    for opt in ("measured", "plot", "start"):
        if getattr(args, opt) is not None:
            raise ConfigurationError(f"--{opt} does not apply to --design")
    if args.candidates is None or args.count is None:
        raise ConfigurationError("--design needs --candidates GRID|FILE.csv and --count N")
    out_file = None
    if args.out is not None:
        out_file = Path(args.out)
        if out_file.is_dir():
            raise ConfigurationError(f"--out {args.out!r} is a folder")
        C.check_out(out_file.parent, f"--out {args.out!r}: folder")
    cands = studies.parse_candidates(args.candidates, model, args.sigma_rel)
    d = studies.design(model, cands, vary, args.count, params, priors, args.sigma_rel)
    out: dict[str, Any] = {"model": model.name, **d.to_json()}
    if out_file is not None:
        C.writable_dir(out_file.parent, f"--out {args.out!r}: folder")
        out_file.write_text(studies.measurements_csv(d.rows, model))
        out["out"] = str(out_file)

    def text() -> Iterator[str]:
        yield (
            f"{model.name}: {args.count} of {d.candidates} candidate measurements "
            f"(D-optimal, log det {d.log_det:.6g}, relative sigma {args.sigma_rel:g})"
        )
        for r in d.rows:
            where = ", ".join(f"{j} = {math.degrees(v):g} deg" for j, v in r.config.items())
            yield (
                f"  {r.subsystem:>10} {where or '(no angle)':<30} {r.kind:>7} mode {r.mode}: "
                f"{r.omega:.6f} rad/s"
            )
        yield "predicted standard deviations:"
        for n in vary:
            s, v = d.std[n], getattr(params, n)
            yield f"  {n:>10}  {s:.4g} {model.Params.UNITS[n]}  ({s / v:.3%})"
        yield "identifiable: " + ("yes" if d.identifiable else "no")
        for dvec in d.null_directions:
            yield "  cannot determine " + " + ".join(f"{c:.3g} d ln {n}" for n, c in dvec.items())
        if out_file is not None:
            yield f"rows written to {out_file}"

    return C.emit(args, out, text)


def _figure(model: Model, res: Any) -> Any:
    """Measured (with 1 sigma) and fitted frequencies, row by row, grouped by configuration."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.5), layout="constrained")
    ax = fig.subplots()
    labels = []
    for i, r in enumerate(res.residuals):
        angles = "/".join(f"{r[k]:g}" for k in r if k.endswith("_deg"))
        labels.append(f"{r['subsystem'][:1]} {angles} {r['kind'][:1]}{r['mode']}")
        colour = "C0" if r["kind"] == KINDS[0] else "C1"
        ax.errorbar(
            i, r["omega_rad_s"], yerr=r["sigma_rad_s"], fmt="o", color=colour, ms=4, capsize=2
        )
        ax.plot(i, r["model_rad_s"], "x", color="k", ms=6)
    ax.set_xticks(range(len(labels)), labels, rotation=70, fontsize=6)
    ax.set(
        ylabel="frequency [rad/s]", title=f"{model.name}: measured (o, clamped/free) and fitted (x)"
    )
    return fig


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {"identify": _add_identify}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
