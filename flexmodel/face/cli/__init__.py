"""Command-line interface: ``flexmodel COMMAND ...``.

Every analysis command takes ``--model NAME|PATH`` (a shipped model, a
generated module or a ``.toml`` description; default ``flebot2``), ``--set
NAME=VALUE`` (repeatable) to override one of the model's parameters by name,
the joint angles as options named after the model's joints (``--theta2 DEG``
for a joint named ``theta2``), and ``--json`` for machine-readable output.
A model whose configuration has more than two angles takes a 2-D slice with
``--vary A,B --fix C=DEG``.  Bad input exits with status 2 and a one-line
message on stderr; a numerical failure with status 3.

The parser is built for one model (its joints and parameters are options), so
:func:`main` loads the model before it parses; and for the one command given
(its group module is imported then, so a command loads only the library it
uses; ``flexmodel --help`` builds every command's).  One module per command
group adds its commands' options next to their handlers (``register``):

* :mod:`~flexmodel.face.cli.info` -- ``models``, ``modes``, ``derive``;
* :mod:`~flexmodel.face.cli.singular` -- ``singular``, ``lines``, ``subspace``, ``crossings``;
* :mod:`~flexmodel.face.cli.loop` -- ``poles``, ``step``, ``sensitivity``;
* :mod:`~flexmodel.face.cli.shaper`, :mod:`~flexmodel.face.cli.simulate`,
  :mod:`~flexmodel.face.cli.vsmfc` -- the command of that name;
* :mod:`~flexmodel.face.cli.studies` -- ``sweep``, ``design``;
* :mod:`~flexmodel.face.cli.identify` -- ``identify``;
* :mod:`~flexmodel.face.cli.observe` -- ``observe``;
* :mod:`~flexmodel.face.cli.outputs` -- ``reproduce``, ``figures``, ``export``, ``bench``;
* :mod:`~flexmodel.face.cli.explore` -- ``explore`` (the browser explorer);
* :mod:`~flexmodel.face.cli.messages` -- CasADi's C++ warnings, each text once per run;

and :mod:`~flexmodel.face.cli.common` holds the shared options, the parsing of
option values and the one output path (JSON or text).  The commands parse,
call the library and print; the defaults of their options are the library's.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType

from flexmodel.core.errors import ConfigurationError, FlexmodelError, NumericalError
from flexmodel.core.loading import load_model, shipped_models
from flexmodel.core.model import Model
from flexmodel.face.cli import common, messages

__all__ = ["main", "build_parser", "COMMANDS", "MODEL_FREE"]

#: The commands, in the order of ``flexmodel --help`` and of argparse's
#: "invalid choice" message.
COMMANDS = (
    "modes", "singular", "lines", "subspace", "crossings", "models", "derive", "bench",
    "reproduce", "poles", "step", "shaper", "simulate", "sensitivity", "export", "sweep",
    "design", "vsmfc", "figures",
    "observe", "identify", "explore", "import-urdf", "export-urdf",
)  # fmt: skip

#: The commands that need no model (``main`` loads none for them).
MODEL_FREE = ("models", "derive", "shaper", "import-urdf")

#: The group module (``flexmodel.face.cli.<group>``) of each command: imported only when
#: the parser of one of its commands is built, so a command loads the library it uses only.
_GROUP = {
    "models": "info", "modes": "info", "derive": "info",
    "singular": "singular", "lines": "singular", "subspace": "singular", "crossings": "singular",
    "poles": "loop", "step": "loop", "sensitivity": "loop",
    "shaper": "shaper", "simulate": "simulate", "vsmfc": "vsmfc",
    "sweep": "studies", "design": "studies",
    "reproduce": "outputs", "figures": "outputs", "export": "outputs", "bench": "outputs",
    "observe": "observe", "identify": "identify", "explore": "explore",
    "import-urdf": "urdf", "export-urdf": "urdf",
}  # fmt: skip


def _group(command: str) -> ModuleType:
    """The group module of ``command``, imported on first use."""
    return importlib.import_module(f"flexmodel.face.cli.{_GROUP[command]}")


def build_parser(model: Model | None = None, command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command (or of one), with ``model``'s joints and parameters as options.

    Parameters
    ----------
    model : Model, optional
        The model whose joints (``--theta2 DEG``), subsystems and parameter
        names the options are; default ``flebot2``.
    command : str, optional
        Only this command (one of :data:`COMMANDS`): only its group module is
        imported, and the parser knows no other command (what :func:`main`
        builds once it knows the command).  Default: every command.

    Returns
    -------
    argparse.ArgumentParser
        Its parsed arguments carry ``func(args, model) -> exit status``.

    Raises
    ------
    ConfigurationError
        If ``command`` is not a command.
    """
    if command is not None and command not in COMMANDS:
        raise ConfigurationError(f"command must be one of {', '.join(COMMANDS)}, got {command!r}")
    model = load_model(common.DEFAULT_MODEL) if model is None else model
    parser = common.Parser(
        prog="flexmodel",
        description="Symbolic-plus-numeric modelling of flexible manipulators: vibration "
        "controllability, singular lines, closed loop (models: "
        + ", ".join(shipped_models())
        + ", or your own description).",
    )
    from flexmodel import __version__

    parser.add_argument("--version", action="version", version=f"flexmodel {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=common.Parser)
    assert sorted(_GROUP) == sorted(COMMANDS), "every command is in one group"
    for name in COMMANDS if command is None else (command,):
        group = _group(name)
        assert name in group.COMMANDS, f"{name} is a command of {group.__name__}"
        group.register(sub, model, name)
        if name not in MODEL_FREE:
            sub.choices[name].epilog = (
                f"The joint and parameter options above are those of model {model.name} "
                f"(joints {', '.join(model.joints)}); for another model's, give --model "
                f"NAME|PATH with --help: flexmodel {name} --model arm3 --help."
            )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``flexmodel ARGS``.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done; 1 done, but a requirement was not met
        (``design --margin``); 2 bad input (one line on stderr); 3 a
        numerical failure.
    """
    raw = list(sys.argv[1:] if argv is None else argv)
    command = next((t for t in raw if not t.startswith("-")), None)
    if command is None and "--version" in raw:  # no model to load for that
        from flexmodel import __version__

        print(f"flexmodel {__version__}")
        return 0
    # The parser of that command only, when it is known and no top-level option comes before
    # it (``--help``, or an abbreviation of it: the list of every command); else every one.
    only = command if command in COMMANDS and raw.index(command) == 0 else None
    try:
        name = common.model_argument(raw)
        if name is None and command == "vsmfc":
            name = _group("vsmfc").default_model()
        flexible = common.model_argument(raw, "--flexible")
        model = (
            None
            if command in MODEL_FREE
            else load_model(name or common.DEFAULT_MODEL, flexible=flexible)
        )
    except FlexmodelError as exc:
        print(f"flexmodel {command or ''}: error: {exc}".replace("  ", " "), file=sys.stderr)
        return 2
    parser = build_parser(model, only)
    args = parser.parse_args(common.join_values(raw, model.joints if model else ()))
    seen: set[str] = set()

    def show(message: Warning | str, *_: object, **__: object) -> None:
        """A warning as one line in the CLI's words, each text once per run."""
        if str(message) not in seen:
            seen.add(str(message))
            print(f"flexmodel {args.command}: warning: {message}", file=sys.stderr)

    try:
        # CasADi's C++ warnings reach sys.stderr (messages.CasadiWarnings): once each too
        stderr = messages.CasadiWarnings(sys.stderr, lambda text: show(f"CasADi: {text}"))
        with warnings.catch_warnings(), contextlib.redirect_stderr(stderr):
            warnings.showwarning = show
            try:
                return int(args.func(args, model))
            finally:
                stderr.flush()
    except FlexmodelError as exc:
        print(f"flexmodel {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except NumericalError as exc:
        print(f"flexmodel {args.command}: numerical failure: {exc}", file=sys.stderr)
        return 3
    except BrokenPipeError:  # output piped into a reader that stopped (e.g. head)
        sys.stderr.close()
        return 0
