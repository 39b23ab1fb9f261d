"""The shaping and motion figures: shaper curves, shaped points, a motion across the lines."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from flexmodel.analysis.singular import singular_lines
from flexmodel.core.model import Plane, Subsystem
from flexmodel.face.figures.common import (
    COLORS,
    LINESTYLES,
    FigureLike,
    figure_for,
    plane_labels,
)

__all__ = [
    "shaper_curves",
    "shaping_points",
    "motion_figure",
]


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
    plane_labels(ax_l, plane)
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
