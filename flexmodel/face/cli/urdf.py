"""The URDF commands: ``import-urdf`` (URDF + annotations -> description) and ``export-urdf``."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]


def _add_import(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "import-urdf",
        help="write a description of a URDF, with its flexible links and elastic joints",
        description="Read a URDF (the serial chain from its root link, by parent/child) and an "
        "optional annotation file of the links that bend and the joints that are elastic "
        "(docs/howto/urdf.md), and write a flexmodel description (.toml). Geometry is ignored.",
    )
    p.add_argument("urdf", metavar="ROBOT.urdf", help="the URDF file")
    p.add_argument("--flexible", metavar="FLEX.toml", help="the annotation file")
    p.add_argument("--tip", metavar="LINK", help="the link the chain ends at (a tree)")
    p.add_argument(
        "--lock",
        action="append",
        metavar="JOINT=VALUE",
        help="hold a joint fixed at VALUE [rad, or m for a prismatic joint] (repeatable): a "
        "side branch's joints, a mimic joint",
    )
    p.add_argument("--out", required=True, metavar="DESC.toml", help="the description to write")
    p.set_defaults(func=_cmd_import)


def _locks(items: list[str] | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ConfigurationError(f"--lock expects JOINT=VALUE [rad or m], got {item!r}")
        try:
            value = float(text)
        except ValueError:
            raise ConfigurationError(
                f"--lock {name.strip()}: {text!r} is not a number [rad or m]"
            ) from None
        if not math.isfinite(value):
            raise ConfigurationError(f"--lock {name.strip()}: {text!r} is not finite [rad or m]")
        out[name.strip()] = value
    return out


def _write(path: Path, text: str, option: str) -> None:
    """Write ``text`` to ``path`` atomically (nothing is left half-written)."""
    folder = C.check_out(path.parent if str(path.parent) else Path("."), option)
    if path.exists() and path.is_dir():
        raise ConfigurationError(f"{option} {str(path)!r} is a folder")
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _derive_api():  # type: ignore[no-untyped-def]
    try:
        from flexmodel.derive import urdf
        from flexmodel.derive.description import DescriptionError, parse_description
    except ImportError as exc:  # pragma: no cover - the derive package ships with flexmodel
        raise ConfigurationError(f"the URDF commands need flexmodel.derive ({exc})") from None
    return urdf, DescriptionError, parse_description


def _cmd_import(args: argparse.Namespace, model: Model | None) -> int:
    urdf, DescriptionError, parse_description = _derive_api()
    out = Path(args.out)
    if out.suffix != ".toml":
        raise ConfigurationError(f"--out {args.out!r}: a description is a .toml file")
    C.check_out(out.parent if str(out.parent) else Path("."), "--out")
    try:
        text = urdf.import_urdf(
            urdf.read_text(args.urdf, "URDF"),
            None if args.flexible is None else urdf.read_text(args.flexible, "annotation file"),
            tip=args.tip,
            lock=_locks(args.lock),
            where=Path(args.urdf).name,
            flexible_where=Path(args.flexible).name if args.flexible else "<annotations>",
        )
        parse_description(text, where=str(out))  # (a description the format accepts)
    except DescriptionError as exc:
        raise ConfigurationError(str(exc)) from None
    _write(out, text, "--out")
    print(out)
    return 0


def _add_export(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "export-urdf",
        help="write the rigid equivalent of a model as URDF, and its annotation file",
        description="Write the model's rigid equivalent as URDF (every lumped mass and body an "
        "inertial, every offset an origin, at the parameters' defaults) and, beside it as "
        "ROBOT.flex.toml, the annotation file that makes import-urdf give the model back.",
    )
    p.add_argument("--out", required=True, metavar="ROBOT.urdf", help="the URDF to write")
    p.add_argument(
        "--model",
        default=C.DEFAULT_MODEL,
        metavar="NAME|PATH",
        help="shipped model, .toml description or .urdf (with --flexible) "
        f"(default {C.DEFAULT_MODEL})",
    )
    C.add_flexible(p)
    p.set_defaults(func=_cmd_export)


def _description_text(args: argparse.Namespace, model: Model) -> tuple[str, str]:
    """(text, where) of the model's description: what export-urdf writes out."""
    urdf, _, _ = _derive_api()
    ref = str(args.model)
    path = Path(ref)
    if path.suffix == ".toml":
        return urdf.read_text(path, "description"), path.name
    if path.suffix == ".urdf":
        return (
            urdf.import_urdf(
                urdf.read_text(path, "URDF"),
                None if args.flexible is None else urdf.read_text(args.flexible, "annotation file"),
                where=path.name,
            ),
            path.name,
        )
    if model.origin.startswith("shipped:"):
        from flexmodel.derive.robots import robots_dir

        shipped = robots_dir() / f"{model.name}.toml"
        return urdf.read_text(shipped, "description"), shipped.name
    raise ConfigurationError(
        f"export-urdf needs the model's description: {ref!r} is a generated module; give its "
        ".toml description (or the URDF and annotation file it came from)"
    )


def _cmd_export(args: argparse.Namespace, model: Model | None) -> int:
    assert model is not None
    urdf, DescriptionError, parse_description = _derive_api()
    out = Path(args.out)
    if out.suffix != ".urdf":
        raise ConfigurationError(f"--out {args.out!r}: the URDF's name must end in .urdf")
    C.check_out(out.parent if str(out.parent) else Path("."), "--out")
    try:
        text, where = _description_text(args, model)
        robot, annotations = urdf.export_urdf(parse_description(text, where=where))
    except DescriptionError as exc:
        raise ConfigurationError(str(exc)) from None
    flex = out.with_suffix(".flex.toml")
    _write(out, robot, "--out")
    _write(flex, annotations, "--out")
    print(out)
    print(flex)
    return 0


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {
    "import-urdf": _add_import,
    "export-urdf": _add_export,
}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
