"""Figures of output feedback: LQG against full-state LQR, observer-fed VSMFC against full state.

* :func:`fig_lqg` -- the first joint's 10 deg step at FLEBOT II's points A and B in the
  nonlinear model, LQR on the Kalman estimate against LQR on the exact state;
* :func:`fig_observer_vsmfc` -- the single link's tip step, VSMFC on the observer of the hub
  encoder and root gauge against VSMFC on the exact modal state, and the torques.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from flexmodel.face.figures.common import FigureLike, figure_for

__all__ = ["fig_lqg", "fig_observer_vsmfc"]

_DEG = 180.0 / math.pi


def fig_lqg(runs: Mapping[str, Mapping[str, Any]], fig: FigureLike | None = None) -> FigureLike:
    """The first joint under LQG and under full-state LQR, one panel per point.

    Parameters
    ----------
    runs : mapping of str to dict
        Per point, the dict of :func:`flexmodel.dynamics.output_feedback.compare_lqg`.
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    fig = figure_for(fig, (4.2 * max(1, len(runs)), 3.4))
    axes = fig.subplots(1, max(1, len(runs)), squeeze=False)[0]
    for ax, (name, r) in zip(axes, runs.items()):
        model = r["lqr"].model
        first = model.joints[0]
        g, f = r["lqg"].result, r["lqr"]
        ax.plot(f.t, f.coordinate(first) * _DEG, label="LQR, full state", lw=1.4)
        ax.plot(g.t, g.coordinate(first) * _DEG, label="LQG (Kalman estimate)", lw=1.0)
        ax.set_title(f"point {name}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{first} [deg]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return fig


def fig_observer_vsmfc(result: Mapping[str, Any], fig: FigureLike | None = None) -> FigureLike:
    """VSMFC on the observer and on the exact modal state: the tip and the torque.

    Parameters
    ----------
    result : dict
        The dict of :func:`flexmodel.vsmfc.observer.observer_comparison`.
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    fig = figure_for(fig, (8.4, 3.4))
    a, b = fig.subplots(1, 2)
    full, obs = result["full"], result["observed"]
    a.plot(full.t, full.reference * _DEG, "k:", label="reference model")
    a.plot(full.t, full.tip * _DEG, label="VSMFC, modal state", lw=1.4)
    a.plot(obs.t, obs.tip * _DEG, label="VSMFC, observer", lw=1.0)
    a.set_xlabel("t [s]")
    a.set_ylabel("tip y / L [deg]")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    b.plot(obs.t, obs.u, label="observer", lw=0.6, color="C1")
    b.plot(full.t, full.u, label="modal state", lw=1.2, color="C0")
    b.set_xlabel("t [s]")
    b.set_ylabel("hub torque [N m]")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    return fig
