"""Responses in time: Fig. 7 (simulated steps at named configurations), a step, a run."""

from __future__ import annotations

import math

import numpy as np

from flexmodel.control.loop import identify_damping, step_response
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.face.figures.common import (
    FigureLike,
    Points,
    figure_for,
    param_note,
    tex_label,
)

__all__ = [
    "fig7",
    "step_figure",
    "simulation_figure",
]


def fig7(
    sub: Subsystem,
    points: Points,
    params: Parameters | None = None,
    law: str = "structured",
    plane: Plane | None = None,
    fig: FigureLike | None = None,
) -> FigureLike:
    """Fig. 7: simulated 10 deg step of the subsystem's first joint at named configurations.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
    points : mapping
        Named configurations ``{name: (a_deg, b_deg)}`` [deg].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"structured", "lqr"}, optional
        The law.
    plane : Plane, optional
        The plane (default: the model's default plane).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    plane = sub.model.plane() if plane is None else plane
    joint = sub.joints[0]
    fig = figure_for(fig, (5.5 * len(points), 6.5))
    axes = fig.subplots(2, len(points), sharex=True, squeeze=False)
    for col, (name, (t2, t3)) in enumerate(points.items()):
        th = plane.theta(math.radians(t2), math.radians(t3))
        r = step_response(sub, th, params, law=law, duration=4.0)
        ident = identify_damping(r, params)
        ax = axes[0, col]
        ax.plot(r.t, np.degrees(r.stepped), color="k")
        ax.axhline(10, color="0.6", lw=0.8, ls=":")
        ax.set_ylabel(f"{tex_label(joint)} [deg]")
        zs = ", ".join(
            f"mode {m.mode}: zeta = {m.zeta:.4f}"
            + (f" (identified {d['zeta']:.4f})" if np.isfinite(d["zeta"]) else "")
            for m, d in zip(r.modes, ident)
        )
        a_name, b_name = plane.vary
        ax.set_title(
            f"({'abcdefgh'[col]}) point {name}: {a_name} = {t2:g} deg, {b_name} = {t3:g} deg\n{zs}",
            fontsize=9,
        )
        ax = axes[1, col]
        e = r.deflections * 1e3
        for k, c in enumerate(sub.coordinates[sub.n_joints :]):
            ax.plot(r.t, e[:, k], label=c)
        ax.set_ylabel("deflection [mm]")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=8)
    fig.suptitle(
        f"Fig. 7  Simulated step motion of 10 deg of {joint} ({law} law, Eq. 14; "
        f"{param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


def step_figure(resp, ident=None, fig: FigureLike | None = None) -> FigureLike:  # type: ignore[no-untyped-def]
    """The stepped joint and the deflections of one simulated step (a StepResponse).

    Parameters
    ----------
    resp : StepResponse
        A simulated step.
    ident : list of dict, optional
        The identified damping (:func:`flexmodel.control.identify_damping`).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    sub = resp.loop.sub
    joint = sub.joints[resp.joint]
    fig = figure_for(fig, (7, 5.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(resp.t, np.degrees(resp.stepped), color="k")
    ax1.set_ylabel(f"{tex_label(joint)} [deg]")
    e = resp.deflections * 1e3
    for i, c in enumerate(resp.coordinates[sub.n_joints :]):
        ax2.plot(resp.t, e[:, i], label=c)
    ax2.set_ylabel("deflection [mm]")
    ax2.set_xlabel("time [s]")
    ax2.legend(fontsize=8)
    zs = ", ".join(f"mode {m.mode}: zeta = {m.zeta:.4f}" for m in resp.modes)
    where = ", ".join(
        f"{j} = {math.degrees(v):g} deg"
        for j, v in zip(sub.model.joints, resp.loop.theta)
        if j in sub.configuration
    )
    ax1.set_title(
        f"step of {math.degrees(resp.step_rad):g} deg of {joint} at {where or 'any configuration'} "
        f"({resp.loop.law})\n{zs}",
        fontsize=9,
    )
    return fig


def simulation_figure(  # type: ignore[no-untyped-def]
    res, subsystem: str | None = None, fig: FigureLike | None = None
) -> FigureLike:
    """Joint angles, elastic coordinates and energy of a simulated run (SimulationResult).

    Parameters
    ----------
    res : SimulationResult
        A simulated run.
    subsystem : str, optional
        Show this subsystem's coordinates only.
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    model = res.model
    nj = len(model.joints)
    fig = figure_for(fig, (8, 7))
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    for i, j in enumerate(model.joints):
        ax1.plot(res.t, np.degrees(res.q[:, i]), label=j)
    ax1.set_ylabel("joint angle [deg]")
    ax1.legend(fontsize=8, ncol=min(nj, 4))
    coords = model.coordinates[nj:]
    if subsystem is not None:
        coords = model.subsystem(subsystem).coordinates[model.subsystem(subsystem).n_joints :]
    for c in coords:
        ax2.plot(res.t, 1e3 * res.coordinate(c), label=c)
    ax2.set_ylabel("elastic coordinate [mm]")
    ax2.legend(fontsize=8, ncol=4)
    E = res.total_energy
    ax3.plot(res.t, E - E[0], color="k")
    ax3.set_ylabel("energy - E(0) [J]")
    ax3.set_xlabel("time [s]")
    fig.suptitle(f"{model.name}: simulated run", fontsize=10)
    return fig
