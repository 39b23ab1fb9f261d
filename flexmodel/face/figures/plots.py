"""Figures of the paper, reproduced for any model (matplotlib, no pyplot state).

(Over 500 lines: one function per figure of the paper, Figs. 3-7 and the
shaping and motion figures, sharing their panel helpers.)

* Fig. 3: minimum singular value of Gc over (0, pi)^2 of a plane;
* Fig. 4: the complete map of singular lines on the torus;
* Fig. 5: real parts of the closed-loop poles of the vibration modes;
* Fig. 6: controllable subspaces in the workspace;
* Fig. 7: simulated steps at named configurations.

Each ``figN`` function takes a subsystem (and optionally a
:class:`~flexmodel.core.model.Plane`) and returns a ``matplotlib.figure.Figure``;
:func:`save` writes it as PNG and SVG.  Named configurations (the paper's
points A and B) are passed in, as ``{name: (a_deg, b_deg)}``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure, SubFigure

from flexmodel.analysis import maps
from flexmodel.analysis.lines import Line
from flexmodel.analysis.singular import singular_lines
from flexmodel.analysis.workspace import branches, cartesian_lines, subspace_map, tip_position
from flexmodel.control import pole_maps
from flexmodel.control.loop import identify_damping, step_response
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model, Plane, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "step_figure",
    "simulation_figure",
    "shaper_curves",
    "shaping_points",
    "motion_figure",
    "figure_for",
    "save",
    "save_as",
    "FORMATS",
]

#: A figure function draws into a whole Figure or into a SubFigure of the
#: user's (``fig.subfigures(...)``), to compose panels.
FigureLike = Figure | SubFigure

#: The file formats :func:`save` writes.
FORMATS = ("png", "svg", "pdf")


def figure_for(fig: FigureLike | None, size: tuple[float, float]) -> FigureLike:
    """``fig`` itself to draw into (cleared), or a new constrained-layout Figure of ``size`` [in].

    Parameters
    ----------
    fig : Figure, SubFigure or None
        A figure to draw into, or None.
    size : (float, float)
        The new figure's size [in].

    Returns
    -------
    Figure or SubFigure
        The figure to draw into.

    Raises
    ------
    TypeError
        If ``fig`` is neither a Figure nor a SubFigure.
    """
    if fig is None:
        return Figure(figsize=size, layout="constrained")
    if not isinstance(fig, (Figure, SubFigure)):
        raise TypeError(f"fig must be a matplotlib Figure or SubFigure, got {type(fig).__name__}")
    fig.clear()
    return fig


LINESTYLES = {1: "--", 2: "-.", 3: ":"}
COLORS = {1: "tab:blue", 2: "tab:red", 3: "tab:green"}

Points = dict[str, tuple[float, float]]


def _param_note(model: Model, params: Parameters | None) -> str:
    note = f"{model.name}, default parameters"
    if params is None:
        return note
    base = model.Params()
    changed = [f"{k}={v:g}" for k, v in params.to_dict().items() if v != getattr(base, k)]
    return note + (" with " + ", ".join(changed) if changed else "")


def _tex(name: str) -> str:
    """``theta2`` -> ``$\\theta_2$``; other names as they are."""
    if name.startswith("theta") and name[5:].isdigit():
        return rf"$\theta_{{{name[5:]}}}$"
    return name


def _plane_labels(ax, plane: Plane) -> None:  # type: ignore[no-untyped-def]
    ax.set_xlabel(f"{_tex(plane.vary[0])} [deg]")
    ax.set_ylabel(f"{_tex(plane.vary[1])} [deg]")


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
        _plane_labels(ax, plane)
        ax.set_title(title)
        ax.set_aspect("equal")
    fig.suptitle(
        "Fig. 3  Minimum singular value of the vibration controllability matrix "
        f"({sub.name} subsystem; {_param_note(sub.model, params)})",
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
    _plane_labels(ax, plane)
    if ax.get_legend_handles_labels()[0]:  # (another robot's map has no paper marks)
        ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_title(
        f"Fig. 4  Complete map of singular lines\n({sub.name} subsystem; "
        f"{plane.label()}; {_param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


def save(
    fig: FigureLike, out: Path | str, stem: str, formats: tuple[str, ...] = ("png", "svg")
) -> list[Path]:
    """Write ``stem.<format>`` into ``out`` for each of ``formats`` (see :data:`FORMATS`).

    PNG at 150 dpi; SVG and PDF are vector.  Returns the paths.

    Parameters
    ----------
    fig : Figure or SubFigure
        The figure.
    out : Path or str
        The folder.
    stem : str
        The files' name without suffix.
    formats : tuple of str, optional
        Of :data:`FORMATS`.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ConfigurationError
        If a format is unknown.
    """
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ConfigurationError(
            f"figure formats must be among {', '.join(FORMATS)}, got {', '.join(formats) or 'none'}"
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for f in dict.fromkeys(formats):
        path = out / f"{stem}.{f}"
        save_as(fig, path)
        paths.append(path)
    return paths


def save_as(fig: FigureLike, path: Path | str) -> None:
    """Write the figure (the whole Figure a SubFigure belongs to) to ``path``, format by suffix.

    PNG at 150 dpi.

    Parameters
    ----------
    fig : Figure or SubFigure
        The figure.
    path : Path or str
        The file; its suffix gives the format.
    """
    target = fig
    while isinstance(target, SubFigure):
        target = target.figure
    assert isinstance(target, Figure)
    if str(path).lower().endswith(".png"):
        target.savefig(path, dpi=150)
    else:
        target.savefig(path)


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
        _plane_labels(ax, plane)
        ax.set_title(f"({'abcdefgh'[i]}) mode {i + 1}; its singular lines in white")
    fig.suptitle(
        "Fig. 5  Negative real parts of the closed-loop poles of the vibration modes "
        f"(LQR on the design plant; {_param_note(sub.model, params)})",
        fontsize=10,
    )
    return fig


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
        ax.set_ylabel(f"{_tex(joint)} [deg]")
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
        f"{_param_note(sub.model, params)})",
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
    ax1.set_ylabel(f"{_tex(joint)} [deg]")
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
        f"Fig. 6  Controllable subspaces in the workspace ({_param_note(model, params)})",
        fontsize=10,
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


def shaper_curves(
    zeta: float = 0.05, vtol: float = 0.05, fig: FigureLike | None = None
) -> FigureLike:
    """Residual vibration V against omega / omega_m for ZV, ZVD, EI, 2-hump and 3-hump EI.

    Left: undamped shapers on an undamped mode; right: shapers designed for
    ``zeta`` on a mode with that damping.  The dotted line is ``vtol``.

    Parameters
    ----------
    zeta : float, optional
        The damping ratio of the right panel [-].
    vtol : float, optional
        Tolerable vibration [-].
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    from flexmodel import shaping

    r = np.linspace(0.2, 1.8, 1601)
    fig = figure_for(fig, (11, 4.4))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, z in zip(axes, (0.0, zeta)):
        for kind in ("zv", "zvd", "ei", "ei2", "ei3"):
            s = shaping.design_shaper(kind, 1.0, zeta=z, vtol=vtol)
            ins = shaping.shaper_report(s, vtol)["insensitivity"]
            ax.plot(r, 100 * s.vibration(r, z), label=f"{kind} (I = {ins['width']:.3f})")
        ax.axhline(100 * vtol, color="0.5", ls=":", lw=0.8)
        ax.set_xlabel(r"$\omega / \omega_m$")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
        ax.set_title(f"zeta = {z:g}", fontsize=10)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("residual vibration V [%]")
    fig.suptitle(
        f"Sensitivity curves of the shapers (Vtol = {100 * vtol:g} %; I: insensitivity at Vtol)",
        fontsize=10,
    )
    return fig


def shaping_points(
    studies: dict[str, dict[str, dict[str, list[float]]]],
    lost: dict[str, int],
    fig: FigureLike | None = None,
) -> FigureLike:
    """Residual vibration of the lost mode after the shaped step, against the frequency error.

    ``studies[point][kind]`` from :func:`flexmodel.shaped.mismatch_study`;
    ``lost[point]`` the mode the point's nearby line makes uncontrollable.

    Parameters
    ----------
    studies : dict
        ``studies[point][kind]`` of :func:`flexmodel.dynamics.mismatch_study`.
    lost : dict of str to int
        The lost mode of each point.
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    fig = figure_for(fig, (5.5 * len(studies), 4.4))
    axes = np.atleast_1d(fig.subplots(1, len(studies), sharey=True))
    for ax, (point, st) in zip(axes, studies.items()):
        mode = f"mode {lost[point]}"
        for kind, rows in st.items():
            ax.semilogy(100 * np.array(rows["error"]), np.maximum(rows[mode], 1e-6), "o-",
                        label=f"{kind} ({rows['duration_s'][len(rows['error']) // 2]:.3f} s)")  # fmt: skip
        ax.set_xlabel("frequency error of the shaper [%]")
        ax.grid(alpha=0.3, which="both")
        ax.set_title(f"point {point}: {mode} (the lost mode)", fontsize=10)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("residual vibration, shaped / unshaped [-]")
    fig.suptitle("Shaped 10 deg step of the first joint (structured law, Eq. 14)", fontsize=10)
    return fig


def motion_figure(
    runs: Mapping[str, Any],
    sub: Subsystem,
    plane: Plane | None = None,
    fig: FigureLike | None = None,
) -> FigureLike:
    """Mode amplitudes along simulated moves (MotionRun objects), and their paths on the lines.

    Parameters
    ----------
    runs : mapping of str to MotionRun
        The runs, by label.
    sub : Subsystem
        The subsystem (FLEBOT II's horizontal one for the paper's figures).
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
    fig = figure_for(fig, (12, 5))
    ax_l, ax_r = fig.subplots(1, 2)
    for ln in singular_lines(sub, plane=plane):
        for a, b in ln.pieces():
            ax_l.plot(np.degrees(a), np.degrees(b), LINESTYLES.get(ln.mode, ":"),
                      color=COLORS.get(ln.mode, "k"), lw=1.0)  # fmt: skip
    ia, ib = plane.index
    # runs along the same path (the same move under different laws) share one drawn path;
    # every run keeps its own colour, in the left legend and on the right
    drawn: list[np.ndarray] = []
    n_modes = 0
    for k, (label, run) in enumerate(runs.items()):
        res = run.result  # type: ignore[attr-defined]
        color = f"C{k}"
        path = np.degrees(np.column_stack([res.q[:, ia], res.q[:, ib]]))
        same = any(p.shape == path.shape and np.allclose(p, path, atol=0.05) for p in drawn)
        if same:  # a legend entry only: the path is already drawn
            ax_l.plot([], [], lw=2, color=color, label=f"{label} (the same path)")
        else:
            ax_l.plot(path[:, 0], path[:, 1], lw=2, color=color, label=label)
            drawn.append(path)
        for i in range(run.amplitudes.shape[1]):  # type: ignore[attr-defined]
            ax_r.semilogy(run.t, np.maximum(run.amplitudes[:, i], 1e-12),  # type: ignore[attr-defined]
                          color=color, ls=["-", "--", ":"][i % 3])  # fmt: skip
        n_modes = max(n_modes, run.amplitudes.shape[1])  # type: ignore[attr-defined]
    ax_l.set_xlim(-40, 45)
    ax_l.set_ylim(0, 80)
    _plane_labels(ax_l, plane)
    ax_l.grid(alpha=0.3)
    ax_l.legend(fontsize=7, loc="upper left")
    ax_l.set_title("paths and singular lines (mode 1 dashed, mode 2 dash-dot)", fontsize=9)
    ax_r.set_xlabel("time [s]")
    ax_r.set_ylabel("clamped-mode amplitude [sqrt(kg) m]")
    ax_r.grid(alpha=0.3, which="both")
    # colours are the runs of the left-hand legend; line styles the modes
    for i in range(n_modes):
        ax_r.plot([], [], color="0.3", ls=["-", "--", ":"][i % 3], label=f"mode {i + 1}")
    ax_r.legend(fontsize=7, loc="upper right", title="colour: the run (left)", title_fontsize=7)
    ax_r.set_title("vibration of each mode along the move (nonlinear model)", fontsize=9)
    fig.suptitle(
        "Moves across controllable subspaces: first-joint step of 10 deg while the arm moves",
        fontsize=10,
    )
    return fig
