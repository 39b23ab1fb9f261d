"""The paper's maps over a plane: Figs. 3-6.

* Fig. 3: minimum singular value of Gc over (0, pi)^2 of a plane;
* Fig. 4: the complete map of singular lines on the torus;
* Fig. 5: real parts of the closed-loop poles of the vibration modes;
* Fig. 6: controllable subspaces in the workspace.

Each takes a subsystem (and optionally a :class:`~flexmodel.core.Plane`) and
returns a ``matplotlib.figure.Figure``; named configurations (the paper's
points A and B) are passed in, as ``{name: (a_deg, b_deg)}``.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm

from flexmodel.analysis import maps
from flexmodel.analysis.lines import Line
from flexmodel.analysis.singular import singular_lines
from flexmodel.analysis.workspace import branches, cartesian_lines, subspace_map, tip_position
from flexmodel.control import pole_maps
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.face.figures.common import (
    COLORS,
    LINESTYLES,
    FigureLike,
    Points,
    figure_for,
    param_note,
    plane_labels,
)

__all__ = [
    "fig3",
    "fig4",
    "fig5",
    "fig6",
]


def fig3(
    sub: Subsystem,
    params: Parameters | None = None,
    n: int = 721,
    plane: Plane | None = None,
    fig: FigureLike | None = None,
) -> FigureLike:
    """Fig. 3: sigma_min of Gc (log scale) and the scaled ratio over (0, pi)^2.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    n : int, optional
        Grid points per angle.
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
    t = np.linspace(0, math.pi, n)[1:-1]
    T2, T3 = np.meshgrid(t, t, indexing="xy")
    smin = maps.sigma(sub, T2, T3, params, plane=plane)[..., -1]
    sc = maps.sigma(sub, T2, T3, params, scaled=True, plane=plane)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = sc[..., -1] / sc[..., 0]
    fig = figure_for(fig, (11, 4.6))
    axes = fig.subplots(1, 2)
    d2, d3 = np.degrees(T2), np.degrees(T3)
    panels = (
        (smin, r"$\sigma_{\min}(G_c)$ (raw, mixed units)", "(a) minimum singular value"),
        (
            ratio,
            r"$\sigma_{\min}/\sigma_{\max}$, time scaled by $\omega_{ref}$",
            "(b) scaled ratio",
        ),
    )
    for ax, (val, label, title) in zip(axes, panels):
        pos = val[val > 0]
        norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-8), vmax=pos.max())
        mesh = ax.pcolormesh(
            d2,
            d3,
            np.clip(val, norm.vmin, None),
            norm=norm,
            shading="auto",
            cmap="viridis",
            rasterized=True,
        )
        fig.colorbar(mesh, ax=ax, label=label)
        plane_labels(ax, plane)
        ax.set_title(title)
        ax.set_aspect("equal")
    fig.suptitle(
        "Fig. 3  Minimum singular value of the vibration controllability matrix "
        f"({sub.name} subsystem; {param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


def fig4(
    sub: Subsystem,
    params: Parameters | None = None,
    lines: list[Line] | None = None,
    points: Points | None = None,
    plane: Plane | None = None,
    fig: FigureLike | None = None,
    ax: Axes | None = None,
    axis_points: bool = False,
) -> FigureLike:
    """Fig. 4: the complete map of singular lines (mode 1 dashed, mode 2 dash-dot).

    ``points``: named configurations to mark, ``{name: (a_deg, b_deg)}`` (for
    FLEBOT II the paper's points, ``flexmodel.face.paper.POINTS``).

    Parameters
    ----------
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    lines : list of Line, optional
        The lines (traced if not given).
    points : mapping, optional
        Named configurations to mark [deg].
    plane : Plane, optional
        The plane (default: the model's default plane).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.
    ax : Axes, optional
        Draw into these axes instead.
    axis_points : bool
        Squares at the configurations with both angles in {0, 180} deg, where
        FLEBOT II's arm lies on the vertical axis (B = 0) -- the paper's
        figure; meaningless for another robot.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    plane = sub.model.plane() if plane is None else plane
    if lines is None:
        lines = singular_lines(sub, params, plane=plane)
    if ax is None:
        fig = figure_for(fig, (7, 6.4))
        ax = fig.subplots()
    else:
        fig = ax.figure
    labelled = set()
    for ln in lines:
        for a, b in ln.pieces():
            lab = None if ln.mode in labelled else f"mode {ln.mode} uncontrollable"
            labelled.add(ln.mode)
            ax.plot(
                np.degrees(a),
                np.degrees(b),
                LINESTYLES.get(ln.mode, ":"),
                color=COLORS.get(ln.mode, "k"),
                lw=1.4,
                label=lab,
            )
    for name, (t2, t3) in (points or {}).items():
        ax.plot(t2, t3, "ko", ms=5)
        ax.annotate(
            name, (t2, t3), textcoords="offset points", xytext=(6, 4), fontsize=11, weight="bold"
        )
    axis = [(c2, c3) for c2 in (0, 180) for c3 in (0, 180)] if axis_points else []
    for i, (c2, c3) in enumerate(axis):
        for s2 in (c2, -c2) if c2 else (c2,):
            for s3 in (c3, -c3) if c3 else (c3,):
                ax.plot(
                    s2,
                    s3,
                    "s",
                    mfc="none",
                    mec="0.3",
                    ms=7,
                    label="both angles 0 or 180 deg" if i == 0 and s2 == c2 and s3 == c3 else None,
                )
    ax.set_xlim(-180, 180)
    ax.set_ylim(-180, 180)
    ax.set_xticks(range(-180, 181, 45))
    ax.set_yticks(range(-180, 181, 45))
    ax.grid(alpha=0.3)
    ax.set_aspect("equal")
    plane_labels(ax, plane)
    if ax.get_legend_handles_labels()[0]:  # (another robot's map has no paper marks)
        ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_title(
        f"Fig. 4  Complete map of singular lines\n({sub.name} subsystem; "
        f"{plane.label()}; {param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


def fig5(
    sub: Subsystem,
    params: Parameters | None = None,
    step_deg: float = 1.0,
    plane: Plane | None = None,
    fig: FigureLike | None = None,
) -> FigureLike:
    """Fig. 5: -Re of the LQR closed-loop poles of every mode over (0, pi)^2.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    step_deg : float, optional
        Grid spacing [deg].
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
    t = np.radians(np.arange(step_deg / 2, 180, step_deg))
    T2, T3 = np.meshgrid(t, t, indexing="xy")
    g = pole_maps.closed_loop_modes_grid(sub, T2, T3, params, plane=plane)
    lines = singular_lines(sub, params, plane=plane)
    m = sub.n_elastic
    fig = figure_for(fig, (5.5 * m, 4.6))
    axes = np.atleast_1d(fig.subplots(1, m))
    for i, ax in enumerate(axes):
        val = -g["real"][..., i]
        pos = val[np.isfinite(val) & (val > 0)]
        norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-6), vmax=pos.max())
        mesh = ax.pcolormesh(
            np.degrees(T2), np.degrees(T3), np.clip(val, norm.vmin, None), norm=norm,
            shading="auto", cmap="magma", rasterized=True,
        )  # fmt: skip
        fig.colorbar(mesh, ax=ax, label=r"$-\mathrm{Re}\,s$ [1/s]")
        for ln in lines:
            if ln.mode != i + 1:
                continue
            for a, b in ln.pieces():
                ax.plot(
                    np.degrees(a), np.degrees(b), LINESTYLES.get(ln.mode, ":"), color="w", lw=0.9
                )
        ax.set_xlim(0, 180)
        ax.set_ylim(0, 180)
        ax.set_aspect("equal")
        plane_labels(ax, plane)
        ax.set_title(f"({'abcdefgh'[i]}) mode {i + 1}; its singular lines in white")
    fig.suptitle(
        "Fig. 5  Negative real parts of the closed-loop poles of the vibration modes "
        f"(LQR on the design plant; {param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


def fig6(
    sub: Subsystem,
    params: Parameters | None = None,
    pose_deg: tuple[float, float] = (35.0, -70.0),
    theta2_limits_deg: tuple[float, float] = (-180.0, 180.0),
    theta3_limits_deg: tuple[float, float] = (-180.0, 180.0),
    plane: Plane | None = None,
    fig: FigureLike | None = None,
) -> FigureLike:
    """Fig. 6: Cartesian singular lines and controllable subspaces, both elbow branches.

    Solid: the workspace boundary (image of the boundary of the joint-limit
    rectangle on each branch; for FLEBOT II with full circles, the circles
    r = l2 + l3 and r = ``|l2 - l3|``) and a sketch of the robot (its nodes) in
    ``pose_deg`` (mirrored to the positive branch in the right panel).
    Dashed: lines of mode 1; dash-dot: mode 2.  Numbers: the subspace IDs.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
    params : Parameters, optional
        The parameters (default: the model's defaults).
    pose_deg : (float, float), optional
        The sketched pose [deg].
    theta2_limits_deg : (float, float), optional
        Joint limits of the first angle [deg].
    theta3_limits_deg : (float, float), optional
        Joint limits of the second angle [deg].
    plane : Plane, optional
        The plane (default: the model's default plane).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    model = sub.model
    plane = model.plane() if plane is None else plane
    par = model.Params() if params is None else params
    lines = singular_lines(sub, par, plane=plane)
    names = branches(plane)
    fig = figure_for(fig, (11, 5.6))
    axes = fig.subplots(1, 2)
    lo2, hi2 = np.radians(theta2_limits_deg)
    lo3, hi3 = np.radians(theta3_limits_deg)
    nodes = model.function("points")
    for ax, branch in zip(axes, names):
        sign = -1 if branch == names[0] else 1
        b_lo, b_hi = (
            (max(lo3, -np.pi), min(hi3, 0.0)) if sign < 0 else (max(lo3, 0.0), min(hi3, np.pi))
        )
        t2 = np.linspace(lo2, hi2, 721)
        t3 = np.linspace(b_lo, b_hi, 361)
        edges = [(t2, np.full_like(t2, b_lo)), (t2, np.full_like(t2, b_hi))]
        if hi2 - lo2 < 2 * np.pi - 1e-12:  # first angle limited: its limits are edges too
            edges += [(np.full_like(t3, lo2), t3), (np.full_like(t3, hi2), t3)]
        for a, b in edges:
            x, y = tip_position(model, a, b, par, plane)
            ax.plot(x, y, "k-", lw=1.0)
        labelled = set()
        for mode, x, y in cartesian_lines(model, lines, par, branch, plane):
            lab = None if mode in labelled else f"mode {mode} uncontrollable"
            labelled.add(mode)
            ax.plot(x, y, LINESTYLES.get(mode, ":"), color=COLORS.get(mode, "k"), lw=1.4, label=lab)
        smap = subspace_map(sub, par, branch, plane)
        for region in range(1, smap.count + 1):
            rt2, rt3 = smap.representative(region)
            x, y = tip_position(model, rt2, rt3, par, plane)
            ax.text(float(x), float(y), str(region), ha="center", va="center", fontsize=11, weight="bold",
                    bbox={"boxstyle": "circle", "fc": "w", "ec": "0.5"})  # fmt: skip
        p2, p3 = math.radians(pose_deg[0]), sign * abs(math.radians(pose_deg[1]))
        r = np.array(nodes(plane.theta(p2, p3), par.vector()))
        ax.plot(np.r_[0, r[0]], np.r_[0, r[2]], "-o", color="0.25", lw=2.5, ms=5)
        ax.set_aspect("equal")
        ax.set_xlabel(f"x [m] (radial, in the plane of {model.joints[0]})")
        ax.set_ylabel("y [m] (up)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
        ax.set_title(
            f"({'ab'[names.index(branch)]}) {plane.vary[1]} {'< 0' if sign < 0 else '> 0'}: "
            f"{smap.count} controllable subspaces",
            fontsize=10,
        )
    fig.suptitle(
        f"Fig. 6  Controllable subspaces in the workspace ({param_note(model, params)})",
        fontsize=10,
    )
    return fig
