"""Commands that write files or measure: ``reproduce``, ``figures``, ``export``, ``bench``.

:mod:`flexmodel.face.reproduce` and :mod:`flexmodel.face.figures` (Matplotlib)
are imported only when their command runs; the figure formats are read from
the latter when ``--format`` is parsed (:class:`~flexmodel.face.cli.common.LibraryChoices`).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.face import bench, export, paper
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]

_BENCH_REPEATS = C.library_default(bench.run, "repeats")

#: The paper's figures the ``figures`` command draws.
_FIGURE_NUMBERS = (3, 4, 5, 6, 7)


def _figure_formats() -> Sequence[str]:
    from flexmodel.face import figures

    return figures.FORMATS


# ---------------------------------------------------------------------------
# reproduce
# ---------------------------------------------------------------------------


def _add_reproduce(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "reproduce",
        help="the main job: every figure and number of the paper, with a report",
        description="Compute everything the FLEBOT II paper shows and write fig3-fig7 "
        "(.png, .svg), summary.json and report.md into --out.",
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
    p.add_argument(
        "--model", default=C.DEFAULT_MODEL, metavar="NAME|PATH", help=f"(default {C.DEFAULT_MODEL})"
    )
    p.set_defaults(func=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    out = C.check_out(args.out)
    from flexmodel.face.reproduce import FIGURES, OUTPUT_FILES, paper_model, reproduce

    paper_model(model)
    t0 = time.perf_counter()
    reproduce(out, params, progress=not args.quiet, model=model)
    print(f"wrote {len(OUTPUT_FILES)} files to {out.resolve()} in {time.perf_counter() - t0:.1f} s")
    print(
        f"  report: {out / 'report.md'}; summary: {out / 'summary.json'}; figures: "
        + ", ".join(FIGURES)
        + " (.png, .svg)"
    )
    return 0


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------


def _add_figures(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "figures", help="write the paper's figures (PNG and SVG, or --format)"
    )
    p.add_argument(
        "--fig",
        type=int,
        action="append",
        choices=list(_FIGURE_NUMBERS),
        required=True,
        help="figure number (repeatable)",
    )
    p.add_argument(
        "--out", default="figures", metavar="DIR", help="output folder (default: figures)"
    )
    p.add_argument(
        "--at", action="append", metavar="NAME=A,B", help="a named configuration to mark [deg]"
    )
    p.add_argument(
        "--format",
        action="append",
        choices=C.LibraryChoices(_figure_formats),
        metavar="FORMAT",  # not the choices: listing them at start would load Matplotlib
        help="file format: %(choices)s (repeatable; default: png and svg)",
    )
    C.add_subsystem(p, model)
    C.add_plane(p)
    C.add_common(p, model)
    p.set_defaults(func=_cmd_figures)


def _cmd_figures(args: argparse.Namespace, model: Model) -> int:
    params = C.params(args, model)
    sub = model.subsystem(args.subsystem)
    plane = C.plane(args, model)
    # the paper's configurations A and B and its vertical-axis points are FLEBOT II's
    paper_plane = (
        model.origin == f"shipped:{paper.MODEL}"
        and sub.name == paper.SUBSYSTEM
        and plane.vary == ("theta2", "theta3")
    )
    points = dict(paper.POINTS) if paper_plane else {}
    for item in args.at or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise ConfigurationError(f"--at expects NAME=A,B in degrees, got {item!r}")
        points[name] = C.pair(text, f"--at {name}", plane.vary)
    if 7 in args.fig and not points:
        raise ConfigurationError("figure 7 needs configurations: --at NAME=A,B")
    formats = C.given(formats=tuple(args.format) if args.format else None)
    out = C.writable_dir(args.out)
    from flexmodel.face import figures

    written = []
    for n in sorted(set(args.fig)):
        if n == 3:
            fig = figures.fig3(sub, params, plane=plane)
        elif n == 4:
            fig = figures.fig4(sub, params, points=points, plane=plane, axis_points=paper_plane)
        elif n == 5:
            fig = figures.fig5(sub, params, plane=plane)
        elif n == 6:
            fig = figures.fig6(sub, params, plane=plane)
        else:
            fig = figures.fig7(sub, points, params, plane=plane)
        written += figures.save(fig, out, f"fig{n}", **formats)

    def paths() -> Iterator[str]:
        for path in written:
            yield str(path)

    return C.emit(args, {"files": [str(p) for p in written]}, paths)


# ---------------------------------------------------------------------------
# export
# ---------------------------------------------------------------------------


def _add_export(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "export",
        help="write every CasADi Function of a model (serialized and C) with its metadata",
        description="Function.save files (loadable by CasADi in Python, MATLAB/Octave, C++), "
        "generated C with headers, and metadata.json, into --out.",
    )
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--format", action="append", choices=export.FORMATS, help="(default all)")
    C.add_common(p, model)
    p.set_defaults(func=_cmd_export)


def _cmd_export(args: argparse.Namespace, model: Model) -> int:
    if args.set:  # parsed by the shared options; an export has no parameter values to set
        raise ConfigurationError(
            "--set does not apply to export: every exported Function takes the parameters "
            "as its input p (metadata.json names its entries)"
        )
    formats = C.given(formats=tuple(args.format) if args.format else None)
    paths = export.export_model(model, Path(args.out), **formats)
    out = {"model": model.name, "files": [str(p) for p in paths]}
    return C.emit(
        args,
        out,
        lambda: [
            f"exported {len(paths)} files of model {model.name} to {Path(args.out).resolve()}"
        ],
    )


# ---------------------------------------------------------------------------
# bench
# ---------------------------------------------------------------------------


def _add_bench(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "bench",
        help="benchmark the batched maps against the naive per-point loop",
        description="Rates (configurations per second) and ratios to the naive loop on the "
        "paper's model, median of --repeats runs; a benchmark, not a test.",
    )
    p.add_argument("--repeats", type=int, default=_BENCH_REPEATS)
    p.add_argument("--quick", action="store_true", help="coarse grids (a smoke run)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--model", default=C.DEFAULT_MODEL, help=argparse.SUPPRESS)
    p.set_defaults(func=_cmd_bench)


def _cmd_bench(args: argparse.Namespace, model: Model) -> int:
    if args.model != C.DEFAULT_MODEL:
        raise ConfigurationError(
            f"bench measures the paper's model {C.DEFAULT_MODEL}; --model {args.model} "
            "does not apply"
        )
    res = bench.run(repeats=args.repeats, quick=args.quick)
    print(bench.main_json(res) if args.json else bench.report(res))  # its own JSON layout
    return 0


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "reproduce": _add_reproduce,
    "figures": _add_figures,
    "export": _add_export,
    "bench": _add_bench,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
