"""The figure of where the actuators and where the sensors lose a vibration mode."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from flexmodel.analysis.observability import unobservable_lines, unobservable_set_points
from flexmodel.analysis.singular import singular_lines
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters

__all__ = ["observability_lines_figure"]

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def observability_lines_figure(
    sub: Subsystem,
    sensors: Sequence[str],
    sets: dict[str, Sequence[str]] | None = None,
    params: Parameters | None = None,
    plane: Plane | None = None,
) -> Figure:
    """Controllability lines (grey) and each sensor's unobservable lines (coloured) together.

    Mode 1 solid, mode 2 dashed, higher modes dotted; ``sets`` (name -> specs) adds the
    isolated points where a whole set is blind (markers).

    Parameters
    ----------
    sub : Subsystem
        A single-input subsystem on a 2-D plane (FLEBOT II's horizontal one).
    sensors : sequence of str
        The sensors whose lines are drawn, one colour each.
    sets : dict of str to sequence of str, optional
        Sensor sets whose blind points are marked.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (angles in degrees).

    Raises
    ------
    ConfigurationError
        If the subsystem or plane does not fit.
    """
    fig = Figure(figsize=(7.0, 7.0))
    ax = fig.add_subplot()
    style = {1: "-", 2: "--"}
    names = plane.vary if plane is not None else sub.model.plane().vary
    first = True
    for ln in singular_lines(sub, params, plane=plane):
        for a, b in ln.pieces():
            ax.plot(
                np.degrees(a),
                np.degrees(b),
                color="0.55",
                lw=3.0,
                ls=style.get(ln.mode, ":"),
                label="controllability lines (actuators)" if first else None,
            )
            first = False
    for k, spec in enumerate(sensors):
        col = _COLOURS[k % len(_COLOURS)]
        labelled = False
        for ln in unobservable_lines(sub, spec, params, plane):
            for a, b in ln.pieces():
                ax.plot(
                    np.degrees(a),
                    np.degrees(b),
                    color=col,
                    lw=1.2,
                    ls=style.get(ln.mode, ":"),
                    label=None if labelled else f"{spec} blind",
                )
                labelled = True
    for k, (name, specs) in enumerate((sets or {}).items()):
        pts = unobservable_set_points(sub, list(specs), params, plane)
        if pts:
            ax.plot(
                [np.degrees(p.angles[0]) for p in pts],
                [np.degrees(p.angles[1]) for p in pts],
                ls="none",
                marker="so^"[k % 3],
                color="k",
                ms=7,
                mfc="none",
                label=f"{name}: blind",
            )
    ax.set_xlim(-180, 180)
    ax.set_ylim(-180, 180)
    ax.set_xlabel(f"{names[0]} [deg]")
    ax.set_ylabel(f"{names[1]} [deg]")
    ax.set_title(f"{sub.model.title}: {sub.name} subsystem (mode 1 solid, mode 2 dashed)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=8)
    return fig
