"""What the commands share: the parser, the shared options, argument parsing, output.

* :class:`Parser` -- one-line errors, exit status 2;
* the option builders :func:`add_common` (``--model``, ``--set``, ``--json``),
  :func:`add_subsystem`, :func:`add_joints` (``--<joint> DEG``, named after the
  model's joints) and :func:`add_plane` (``--vary A,B --fix C=DEG``);
* their readers :func:`params`, :func:`config`, :func:`plane`, and the parsers
  of option values :func:`pair`, :func:`floats`, :func:`assignments` (bad input
  raises :class:`~flexmodel.core.errors.ConfigurationError`, which ``main``
  prints as one line and exit status 2);
* :func:`emit`, the one output path: one JSON object with ``--json``, else text;
* :func:`library_default` and :class:`LibraryChoices`: an option's default or
  choices read from the library, never copied;
* :func:`check_out` and :func:`writable_dir`: output folders checked before
  any work is done; :func:`plot_file` and :func:`save_plot`: the same for
  ``--plot FILE`` (and its format);
* :func:`join_values` and :func:`model_argument`: what ``main`` reads from the
  raw argument list before the parser exists.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, overload

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.loading import shipped_models
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters, parse_assignments
from flexmodel.core.plane import Plane
from flexmodel.core.util import jsonable
from flexmodel.core.validation import check_angle, check_scalar
from flexmodel.face import paper

if TYPE_CHECKING:
    from flexmodel.control.weights import Weights

__all__ = [
    "DEFAULT_MODEL",
    "Parser",
    "Subparsers",
    "add_common",
    "add_subsystem",
    "default_subsystem",
    "add_joints",
    "add_plane",
    "params",
    "plane",
    "config",
    "angles_json",
    "degrees",
    "where",
    "pair",
    "floats",
    "assignments",
    "emit",
    "given",
    "library_default",
    "LibraryChoices",
    "check_out",
    "writable_dir",
    "plot_file",
    "save_plot",
    "VALUE_OPTIONS",
    "join_values",
    "model_argument",
]

#: The model of every command without ``--model`` (but ``vsmfc``'s).
DEFAULT_MODEL = paper.MODEL

#: What ``ArgumentParser.add_subparsers`` returns (argparse's class is private): each
#: command group's ``register`` adds its commands to it; every command sets
#: ``func(args, model) -> exit status`` (``model`` None for the commands that need none).
Subparsers = Any


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


# ---------------------------------------------------------------------------
# Shared options
# ---------------------------------------------------------------------------


def add_common(
    p: argparse.ArgumentParser,
    model: Model,
    default: str | None = DEFAULT_MODEL,
    default_text: str | None = None,
) -> None:
    """``--model``, ``--set`` (the model's parameter names in the help) and ``--json``.

    ``default`` is the default of ``--model`` (shown in the help; None: the
    command resolves it, as ``default_text`` describes).
    """
    p.add_argument(
        "--model",
        default=default,
        metavar="NAME|PATH",
        help=f"shipped model ({', '.join(shipped_models())}), generated module, .toml "
        f"description or .urdf (default {default if default_text is None else default_text})",
    )
    add_flexible(p)
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help=f"override a parameter (SI units); names: {', '.join(model.Params.NAMES)}",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def add_bryson(p: argparse.ArgumentParser) -> None:
    """``--bryson KEY=VALUE`` (repeatable): a scale of the LQ weights' Bryson rule."""
    # the control layer: imported by the commands with --bryson only
    from flexmodel.control.weights import BRYSON_UNITS

    p.add_argument(
        "--bryson",
        action="append",
        metavar="KEY=VALUE",
        help="replace a maximum of Bryson's rule of the LQ weights (default: the "
        "description's [bryson] table, else from the model's link lengths and lowest "
        "frequency); keys: " + ", ".join(f"{k} [{u}]" for k, u in BRYSON_UNITS.items()),
    )


def weights(args: argparse.Namespace, sub: Subsystem, params: Parameters) -> Weights | None:
    """The LQ weights of ``--bryson`` (None without it: the library's default)."""
    from flexmodel.control.weights import default_weights  # as in add_bryson

    given = assignments(getattr(args, "bryson", None), "--bryson")
    return default_weights(sub, params, given) if given else None


def default_subsystem(model: Model) -> str:
    """The subsystem of a command without ``--subsystem``.

    The first with one joint and elastic coordinates (FLEBOT II: horizontal),
    else the first.
    """
    for name in model.subsystem_names:
        info = model.metadata.subsystems[name]
        if info.n_joints == 1 and len(info.coordinates) > 1:
            return name
    return model.subsystem_names[0]


def add_subsystem(p: argparse.ArgumentParser, model: Model) -> None:
    """``--subsystem NAME`` (one of the model's; default :func:`default_subsystem`)."""
    p.add_argument("--subsystem", choices=model.subsystem_names, default=default_subsystem(model))


def _prismatic(model: Model, joint: str) -> bool:
    return model.metadata.joint(joint).type == "prismatic"


def joint_value(model: Model, joint: str, option: str, value: object) -> float:
    """A joint's option in SI: degrees to radians; a prismatic joint's metres as they are."""
    if _prismatic(model, joint):
        return check_scalar(value, option, "m")
    return math.radians(check_angle(option, value, "deg"))


def add_joints(p: argparse.ArgumentParser, model: Model, repeat: str | None = None) -> None:
    """``--<joint> DEG`` for every joint (``repeat``: that one is repeatable); a prismatic
    joint's option is in metres (``--<joint> M``)."""
    for j in model.joints:
        prismatic = _prismatic(model, j)
        p.add_argument(
            f"--{j}",
            type=float,
            metavar="M" if prismatic else "DEG",
            action="append" if j == repeat else "store",
            dest=f"joint_{j}",
            help=(f"joint position {j} [m]" if prismatic else f"joint angle {j} [deg]")
            + (" (repeatable)" if j == repeat else ""),
        )


def add_plane(p: argparse.ArgumentParser) -> None:
    """``--vary A,B`` and ``--fix JOINT=DEG`` (repeatable): a 2-D slice (:func:`plane`)."""
    p.add_argument(
        "--vary",
        metavar="A,B",
        help="the two joint angles of the 2-D slice (default: the model's configuration "
        "when it has at most two angles)",
    )
    p.add_argument(
        "--fix",
        action="append",
        metavar="JOINT=DEG",
        help="a fixed joint angle of the slice [deg] (repeatable)",
    )


# ---------------------------------------------------------------------------
# Reading the shared options
# ---------------------------------------------------------------------------


def params(args: argparse.Namespace, model: Model) -> Parameters:
    """The model's parameters with the ``--set`` overrides."""
    return model.Params().with_values(parse_assignments(args.set or [], model.Params))


def plane(args: argparse.Namespace, model: Model) -> Plane:
    """The plane of ``--vary`` and ``--fix`` (the model's own when it has at most two angles)."""
    fix: dict[str, float] = {}
    for item in getattr(args, "fix", None) or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise ConfigurationError(f"--fix expects JOINT=DEG, got {item!r}")
        name = name.strip()
        if name not in model.configuration:  # it would change nothing: refused, not ignored
            raise ConfigurationError(
                f"--fix {name}: the configuration of model {model.name} is "
                f"{', '.join(model.configuration) or 'empty'}; {name} is not one of its angles"
            )
        fix[name] = joint_value(model, name, f"--fix {name}", text)
    vary = getattr(args, "vary", None)
    if vary is None:
        if len(model.configuration) > 2:
            raise ConfigurationError(
                f"model {model.name} depends on {len(model.configuration)} joint angles "
                f"({', '.join(model.configuration)}): choose a 2-D slice with --vary A,B "
                "and --fix C=DEG"
            )
        return model.plane(None, fix)
    names = tuple(v.strip() for v in vary.split(",") if v.strip())
    return model.plane(names, fix)


def config(args: argparse.Namespace, model: Model, sub: Subsystem) -> dict[str, float]:
    """The joint angles given as options [rad]; the subsystem's configuration required."""
    out: dict[str, float] = {}
    for j in model.joints:
        v = getattr(args, f"joint_{j}", None)
        if isinstance(v, list):
            v = v[0] if len(v) == 1 else None
        if v is not None:
            out[j] = joint_value(model, j, f"--{j}", v)
    missing = [j for j in sub.configuration if j not in out]
    if missing:
        raise ConfigurationError(
            f"the {sub.name} subsystem of model {model.name} needs "
            + ", ".join(f"--{j} [{'m' if _prismatic(model, j) else 'deg'}]" for j in missing)
        )
    return out


def degrees(rad: float) -> float:
    """The angle ``rad`` [rad] in degrees as the user wrote it: the shortest decimal that converts to it.

    ``math.degrees(math.radians(30))`` is 29.999999999999996; the option said 30,
    and 30 is the shortest decimal whose ``math.radians`` is ``rad``, so 30 is
    what the JSON echoes (an angle computed, not given, keeps its digits: the
    17-digit fallback is ``math.degrees`` itself).

    Parameters
    ----------
    rad : float
        An angle [rad], from an option's degrees through ``math.radians``.

    Returns
    -------
    float
        The angle [deg].
    """
    deg = math.degrees(rad)
    for digits in range(1, 17):
        short = float(f"{deg:.{digits}g}")
        if math.radians(short) == rad:
            return short
    return deg


def angles_json(model: Model, config: dict[str, float]) -> dict[str, float]:
    """``<joint>_deg`` for the model's configuration variables and any joint given.

    The angles are those the options gave (:func:`degrees`: 30, not 29.999999999999996).
    """
    keys = [j for j in model.joints if j in model.configuration or j in config]
    return {
        f"{j}_m" if _prismatic(model, j) else f"{j}_deg": (
            float(config.get(j, 0.0)) if _prismatic(model, j) else degrees(config.get(j, 0.0))
        )
        for j in keys
    }


def where(model: Model, config: dict[str, float]) -> str:
    """``at theta2 = -10 deg, theta3 = 41 deg`` (the angles of :func:`angles_json`)."""
    parts = [
        f"{k[:-2]} = {v:g} m" if k.endswith("_m") else f"{k[:-4]} = {v:g} deg"
        for k, v in angles_json(model, config).items()
    ]
    return "at " + ", ".join(parts) if parts else "(depends on no joint angle)"


# ---------------------------------------------------------------------------
# Values of options
# ---------------------------------------------------------------------------


def pair(text: str, what: str, names: tuple[str, ...]) -> tuple[float, float]:
    """``A,B`` [deg] of the plane's two angles ``names``, for the option ``what``."""
    parts = text.split(",")
    spec = ",".join(n.upper() for n in names)
    if len(parts) != 2:
        raise ConfigurationError(f"{what} expects {spec} in degrees, got {text!r}")
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise ConfigurationError(f"{what} expects {spec} in degrees, got {text!r}") from None
    return (
        check_angle(f"{what} {names[0]}", vals[0], "deg"),
        check_angle(f"{what} {names[1]}", vals[1], "deg"),
    )


def floats(text: str, what: str, unit: str) -> list[float]:
    """At least one number [``unit``] separated by commas, for the option ``what``.

    The values are checked by the function they are given to.
    """
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigurationError(
            f"{what} expects numbers [{unit}] separated by commas, got {text!r}"
        ) from None
    if not vals:
        raise ConfigurationError(f"{what} expects at least one number [{unit}]")
    return vals


def assignments(items: Sequence[str] | None, what: str) -> dict[str, float]:
    """``NAME=VALUE`` items (repeatable option ``what``) as a mapping of numbers."""
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep:
            raise ConfigurationError(f"{what} expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(text)
        except ValueError:
            raise ConfigurationError(
                f"{what} {name.strip()} must be a number, got {text!r}"
            ) from None
    return out


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------


def emit(args: argparse.Namespace, payload: Any, text: Callable[[], Iterable[str]]) -> int:
    """Print the result: one JSON object with ``--json``, else the lines of ``text()``.

    ``payload`` goes through :func:`~flexmodel.core.util.jsonable` (arrays as
    lists, NaN and infinities as null).  ``text`` is called only for text
    output (it may compute, or write a plot, between its lines).  Returns 0.
    """
    if args.json:
        print(json.dumps(jsonable(payload)))
    else:
        for line in text():
            print(line)
    return 0


def given(**options: Any) -> dict[str, Any]:
    """The keyword arguments that are not None: what leaves the library's defaults in place."""
    return {k: v for k, v in options.items() if v is not None}


def library_default(function: Callable[..., Any], parameter: str) -> Any:
    """The default value of ``parameter`` of the library's ``function`` (an option's default)."""
    return inspect.signature(function).parameters[parameter].default


class LibraryChoices(Sequence[str]):
    """An option's choices read from the library when first needed (parsing or help).

    For a module the CLI imports only in the command that uses it (Matplotlib's
    figures): ``load`` returns the choices.  Give the option a ``metavar``:
    argparse lists the choices of an option without one when it is added.
    """

    def __init__(self, load: Callable[[], Sequence[str]]) -> None:
        self._load = load
        self._values: tuple[str, ...] | None = None

    def _get(self) -> tuple[str, ...]:
        if self._values is None:
            self._values = tuple(self._load())
        return self._values

    @overload
    def __getitem__(self, index: int) -> str: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[str]: ...

    def __getitem__(self, index: int | slice) -> str | Sequence[str]:
        return self._get()[index]

    def __len__(self) -> int:
        return len(self._get())


def check_out(path: str | Path, option: str = "--out") -> Path:
    """Check that ``path`` can be a new or existing output folder, creating nothing.

    ``option`` is the option the folder was given with (for the message).
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigurationError(f"{option} {str(path)!r} exists and is not a folder")
    probe = out.absolute()
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigurationError(
            f"{option} {str(path)!r} cannot be created: {str(probe)!r} is a file"
        )
    try:  # a real probe: permissions, read-only file systems, quotas
        fd, tmp = tempfile.mkstemp(prefix=".flexmodel-probe-", dir=probe)
        os.close(fd)
        os.remove(tmp)
    except OSError as exc:
        raise ConfigurationError(
            f"{option} {str(path)!r} is not writable: {exc.strerror}"
        ) from None
    return out


def writable_dir(path: str | Path, option: str = "--out") -> Path:
    """The output folder, checked before any work is done, then created."""
    out = check_out(path, option)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigurationError(
            f"{option} {str(path)!r} cannot be created: {exc.strerror}"
        ) from None
    return out


def plot_file(path: str | None) -> Path | None:
    """The file of ``--plot FILE``, checked before any work is done (None: no plot).

    Its suffix must name a format Matplotlib writes, and its folder must be
    writable (it is created only by :func:`save_plot`).
    """
    if path is None:
        return None
    target = Path(path)
    from matplotlib.figure import Figure

    formats = Figure().canvas.get_supported_filetypes()
    suffix = target.suffix.lower().lstrip(".")
    if suffix not in formats:
        raise ConfigurationError(
            f"--plot {path!r}: "
            + (f"unknown figure format {suffix!r}" if suffix else "no figure format (suffix)")
            + f"; Matplotlib writes {', '.join(sorted(formats))}"
        )
    if target.exists() and target.is_dir():
        raise ConfigurationError(f"--plot {path!r} is a folder")
    check_out(target.parent if str(target.parent) else ".", f"--plot {path!r}: folder")
    return target


def save_plot(fig: Any, path: Path) -> Path:
    """Write the figure to ``path`` (checked by :func:`plot_file`), creating its folder."""
    from flexmodel.face.figures import save_as

    writable_dir(path.parent if str(path.parent) else ".", f"--plot {str(path)!r}: folder")
    save_as(fig, path)
    return path


# ---------------------------------------------------------------------------
# The raw argument list
# ---------------------------------------------------------------------------

#: Options whose value may start with "-" (negative angles such as -inf,
#: pairs such as -10,41), which argparse would otherwise take for an option.
VALUE_OPTIONS = (
    "--from",
    "--to",
    "--set",
    "--fix",
    "--at",
    "--keep-clear",
    "--vary",
    "--initial",
    "--zeta",
    "--omega",
)


def join_values(argv: Sequence[str], joints: Sequence[str]) -> list[str]:
    """Rewrite ``--theta2 -inf`` as ``--theta2=-inf`` (and likewise, :data:`VALUE_OPTIONS`)."""
    options = set(VALUE_OPTIONS) | {f"--{j}" for j in joints}
    if joints:
        options.add(f"--{joints[0]}-step")
    out: list[str] = []
    it = iter(argv)
    for tok in it:
        if tok in options:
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


def model_argument(argv: Sequence[str], option: str = "--model") -> str | None:
    """The value of ``--model`` (or another ``option``) in ``argv`` (None if absent)."""
    for k, tok in enumerate(argv):
        if tok == option and k + 1 < len(argv):
            return argv[k + 1]
        if tok.startswith(f"{option}="):
            return tok.split("=", 1)[1]
    return None


def add_flexible(p: argparse.ArgumentParser) -> None:
    """``--flexible FILE``: the annotation file of a ``--model`` URDF (docs/howto/urdf.md)."""
    p.add_argument(
        "--flexible",
        metavar="FILE",
        help="with a URDF --model: the annotation file of its flexible links and elastic joints",
    )
