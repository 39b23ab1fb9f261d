"""The command ``explore``: serve the interactive explorer (the ``explore`` extra, Panel)."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.face.cli import common as C

__all__ = ["COMMANDS", "register"]


def _add_explore(subparsers: C.Subparsers, model: Model) -> None:
    p = subparsers.add_parser(
        "explore",
        help="serve the interactive explorer in the browser (needs the explore extra)",
        description="Serve the explorer of a model (controls, map, numbers, step) on "
        "HOST:PORT and print its address; the page's query holds the state "
        "(?model=flebot2&theta2=-10&theta3=41&GJ2=30).",
    )
    p.add_argument(
        "--model",
        default=C.DEFAULT_MODEL,
        metavar="NAME|PATH",
        help=f"the model of a page without one in its query (default {C.DEFAULT_MODEL})",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default loopback)")
    p.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.set_defaults(func=_cmd_explore)


def _cmd_explore(args: argparse.Namespace, model: Model) -> int:
    if not 0 <= args.port <= 65535:
        raise ConfigurationError(f"--port must be in [0, 65535] [-], got {args.port}")
    try:
        from flexmodel.face.explore import panel_app as explore_app
    except ImportError as exc:
        raise ConfigurationError(
            f"the explorer needs Panel, in the 'explore' extra: pip install 'flexmodel[explore]' ({exc})"
        ) from None
    explore_app.serve(model, args.host, args.port, show=not args.no_browser)
    return 0


#: The commands of this group and the functions that add them to the parser.
COMMANDS: dict[str, Callable[[C.Subparsers, Model], None]] = {"explore": _add_explore}


def register(subparsers: C.Subparsers, model: Model, *names: str) -> None:
    """Add the commands ``names`` of this group (default: all) for ``model``'s options."""
    for name in names or COMMANDS:
        COMMANDS[name](subparsers, model)
