"""Command-line interface: ``flexmodel COMMAND ...``.

Every command takes ``--set NAME=VALUE`` (repeatable) to override a Table 1
parameter by its public name, and ``--json`` for machine-readable output.
Bad input exits with status 2 and a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from .errors import FlexmodelError
from .model import SUBSYSTEM_NAMES, check_angle, subsystem
from .params import PARAM_NAMES, Flebot2Params, parse_assignments

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _jsonable(x: Any) -> Any:
    """Convert numpy values to JSON, NaN and inf to ``null``."""
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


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


def _cmd_modes(args: argparse.Namespace) -> int:
    params = _params(args)
    t2 = check_angle("--theta2", args.theta2, "deg")
    t3 = check_angle("--theta3", args.theta3, "deg")
    sub = subsystem(args.subsystem)
    modes = sub.modes(math.radians(t2), math.radians(t3), params)
    out = {
        "subsystem": sub.name,
        "theta2_deg": t2,
        "theta3_deg": t3,
        "params": params.to_dict(),
        "free_rad_s": modes.free_rad_s,
        "clamped_rad_s": modes.clamped_rad_s,
        "free_hz": modes.free_rad_s / (2 * math.pi),
        "clamped_hz": modes.clamped_rad_s / (2 * math.pi),
    }
    if args.json:
        print(json.dumps(_jsonable(out)))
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
    p.add_argument(
        "--theta2",
        type=float,
        required=True,
        metavar="DEG",
        help="shoulder angle from the vertical [deg]",
    )
    p.add_argument(
        "--theta3",
        type=float,
        required=True,
        metavar="DEG",
        help="elbow angle relative to link 2 [deg]",
    )
    _add_common(p)
    p.set_defaults(func=_cmd_modes)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except FlexmodelError as exc:
        print(f"flexmodel {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
