"""An interactive explorer of a model, in the browser and in notebooks (the ``explore`` extra).

* :mod:`~flexmodel.face.explore.state` -- the state (model, subsystem, angles,
  parameters, law, shaper) and its page address;
* :mod:`~flexmodel.face.explore.compute` -- the numbers and views computed on
  the library's public API (no Panel);
* :mod:`~flexmodel.face.explore.panel_app` -- the Panel app (controls, views, URL
  synchronisation) and :func:`serve`.

``app`` and ``serve`` import Panel when called, so this package imports without it.
"""

from __future__ import annotations

from typing import Any

from flexmodel.face.explore.state import DEFAULT_LAW, DEFAULT_SHAPER, ExploreState, parameter_range

__all__ = ["ExploreState", "DEFAULT_LAW", "DEFAULT_SHAPER", "parameter_range", "app", "serve"]


def app(model: Any = None, **state: Any) -> Any:
    """The explorer of ``model`` as a Panel layout (shown inline in a notebook).

    Parameters
    ----------
    model : Model or str, optional
        The model or its name (default ``flebot2``).
    **state : Any
        Initial query values (``subsystem``, joint angles [deg], parameters, ``law``, ``shaper``).

    Returns
    -------
    panel.viewable.Viewable
        The app.

    Raises
    ------
    ConfigurationError
        If Panel is not installed or the state is invalid.
    """
    from flexmodel.face.explore import panel_app as _app

    return _app.app(model, **state)


def serve(model: Any = None, host: str = "127.0.0.1", port: int = 0, show: bool = True) -> Any:
    """Serve the explorer on ``host:port`` (blocks); prints the address.

    Parameters
    ----------
    model : Model or str, optional
        The model of a page without ``model`` in its query (default ``flebot2``).
    host : str, optional
        The address to listen on (default loopback).
    port : int, optional
        The port (0: a free one).
    show : bool, optional
        Open a browser.

    Returns
    -------
    Any
        The server (after it stopped).

    Raises
    ------
    ConfigurationError
        If Panel is not installed.
    """
    from flexmodel.face.explore import panel_app as _app

    return _app.serve(model, host, port, show)
