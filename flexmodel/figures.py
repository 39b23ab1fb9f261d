"""Figures of the paper, reproduced (matplotlib, no pyplot state).

* Fig. 3: minimum singular value of Gc over 0 < theta2, theta3 < pi;
* Fig. 4: the complete map of singular lines on the torus.

Each ``figN`` function returns a ``matplotlib.figure.Figure``; :func:`save`
writes it as PNG and SVG.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from . import maps
from .paper import POINTS
from .params import Flebot2Params
from .singular import Line, singular_lines

__all__ = ["POINTS", "fig3", "fig4", "save"]

LINESTYLES = {1: "--", 2: "-."}
COLORS = {1: "tab:blue", 2: "tab:red"}


def _param_note(params: Flebot2Params | None) -> str:
    if params is None:
        return "FLEBOT II, Table 1"
    base = Flebot2Params()
    changed = [f"{k}={v:g}" for k, v in params.to_dict().items() if v != getattr(base, k)]
    return "FLEBOT II, Table 1" + (" with " + ", ".join(changed) if changed else "")


def fig3(params: Flebot2Params | None = None, n: int = 721) -> Figure:
    """Fig. 3: sigma_min of Gc (log scale) and the scaled ratio, horizontal subsystem."""
    t = np.linspace(0, math.pi, n)[1:-1]
    T2, T3 = np.meshgrid(t, t, indexing="xy")
    smin = maps.sigma("horizontal", T2, T3, params)[..., -1]
    sc = maps.sigma("horizontal", T2, T3, params, scaled=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = sc[..., -1] / sc[..., 0]
    fig = Figure(figsize=(11, 4.6), layout="constrained")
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
        ax.set_xlabel(r"$\theta_2$ [deg]")
        ax.set_ylabel(r"$\theta_3$ [deg]")
        ax.set_title(title)
        ax.set_aspect("equal")
    fig.suptitle(
        "Fig. 3  Minimum singular value of the vibration controllability matrix "
        f"(horizontal subsystem; {_param_note(params)})",
        fontsize=10,
    )
    return fig


def fig4(params: Flebot2Params | None = None, lines: list[Line] | None = None) -> Figure:
    """Fig. 4: the complete map of singular lines (mode 1 dashed, mode 2 dash-dot)."""
    if lines is None:
        lines = singular_lines("horizontal", params)
    fig = Figure(figsize=(7, 6.4), layout="constrained")
    ax = fig.subplots()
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
    for name, (t2, t3) in POINTS.items():
        ax.plot(t2, t3, "ko", ms=5)
        ax.annotate(
            name, (t2, t3), textcoords="offset points", xytext=(6, 4), fontsize=11, weight="bold"
        )
    axis = [(c2, c3) for c2 in (0, 180) for c3 in (0, 180)]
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
                    label="arm on vertical axis (B = 0)"
                    if i == 0 and s2 == c2 and s3 == c3
                    else None,
                )
    ax.set_xlim(-180, 180)
    ax.set_ylim(-180, 180)
    ax.set_xticks(range(-180, 181, 45))
    ax.set_yticks(range(-180, 181, 45))
    ax.grid(alpha=0.3)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\theta_2$ [deg]")
    ax.set_ylabel(r"$\theta_3$ [deg]")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_title(
        f"Fig. 4  Complete map of singular lines\n(horizontal subsystem; {_param_note(params)})",
        fontsize=10,
    )
    return fig


def save(fig: Figure, out: Path, stem: str) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` into ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{stem}.png", out / f"{stem}.svg"]
    fig.savefig(paths[0], dpi=150)
    fig.savefig(paths[1])
    return paths


def fig5(params: Flebot2Params | None = None, step_deg: float = 1.0) -> Figure:
    """Fig. 5: -Re of the LQR closed-loop poles of modes 1 and 2 over (0, pi)^2."""
    from .maps import closed_loop_modes_grid

    t = np.radians(np.arange(step_deg / 2, 180, step_deg))
    T2, T3 = np.meshgrid(t, t, indexing="xy")
    g = closed_loop_modes_grid("horizontal", T2, T3, params)
    lines = singular_lines("horizontal", params)
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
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
                ax.plot(np.degrees(a), np.degrees(b), LINESTYLES[ln.mode], color="w", lw=0.9)
        ax.set_xlim(0, 180)
        ax.set_ylim(0, 180)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$\theta_2$ [deg]")
        ax.set_ylabel(r"$\theta_3$ [deg]")
        ax.set_title(f"({'ab'[i]}) mode {i + 1}; its singular lines in white")
    fig.suptitle(
        "Fig. 5  Negative real parts of the closed-loop poles of the vibration modes "
        f"(LQR on the design plant; {_param_note(params)})",
        fontsize=10,
    )
    return fig


def fig7(params: Flebot2Params | None = None, law: str = "structured") -> Figure:
    """Fig. 7: simulated 10 deg step of theta1 at points A and B."""
    from .closedloop import identify_damping, step_response

    fig = Figure(figsize=(11, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for col, (name, (t2, t3)) in enumerate(POINTS.items()):
        r = step_response(math.radians(t2), math.radians(t3), params, law=law, duration=4.0)
        ident = identify_damping(r, params)
        ax = axes[0, col]
        ax.plot(r.t, np.degrees(r.theta1), color="k")
        ax.axhline(10, color="0.6", lw=0.8, ls=":")
        ax.set_ylabel(r"$\theta_1$ [deg]")
        zs = ", ".join(
            f"mode {m.mode}: zeta = {m.zeta:.4f}"
            + (f" (identified {d['zeta']:.4f})" if np.isfinite(d["zeta"]) else "")
            for m, d in zip(r.modes, ident)
        )
        ax.set_title(
            f"({'ab'[col]}) point {name}: theta2 = {t2:g} deg, theta3 = {t3:g} deg\n{zs}",
            fontsize=9,
        )
        ax = axes[1, col]
        e = r.deflections * 1e3
        ax.plot(r.t, e[:, 0], label=r"$\delta z_2 = w_2$")
        ax.plot(r.t, e[:, 1], label=r"$\delta z_3 = w_3$")
        ax.set_ylabel("deflection [mm]")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=8)
    fig.suptitle(
        f"Fig. 7  Simulated step motion of 10 deg of theta1 ({law} law, Eq. 14; {_param_note(params)})",
        fontsize=10,
    )
    return fig


def step_figure(resp, ident=None) -> Figure:  # type: ignore[no-untyped-def]
    """theta1 and the deflections of one simulated step (a StepResponse)."""
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(resp.t, np.degrees(resp.theta1), color="k")
    ax1.set_ylabel(r"$\theta_1$ [deg]")
    e = resp.deflections * 1e3
    for i, c in enumerate(resp.coordinates[1:]):
        ax2.plot(resp.t, e[:, i], label=c)
    ax2.set_ylabel("deflection [mm]")
    ax2.set_xlabel("time [s]")
    ax2.legend(fontsize=8)
    zs = ", ".join(f"mode {m.mode}: zeta = {m.zeta:.4f}" for m in resp.modes)
    ax1.set_title(
        f"step of {math.degrees(resp.step_rad):g} deg at theta2 = {math.degrees(resp.loop.theta2):g} deg, "
        f"theta3 = {math.degrees(resp.loop.theta3):g} deg ({resp.loop.law})\n{zs}",
        fontsize=9,
    )
    return fig


def fig6(
    params: Flebot2Params | None = None,
    pose_deg: tuple[float, float] = (35.0, -70.0),
    theta2_limits_deg: tuple[float, float] = (-180.0, 180.0),
    theta3_limits_deg: tuple[float, float] = (-180.0, 180.0),
) -> Figure:
    """Fig. 6: Cartesian singular lines and controllable subspaces, both elbow branches.

    Solid: the workspace boundary (image of the boundary of the joint-limit
    rectangle on each branch; with the default full circles, the circles
    r = l2 + l3 and r = |l2 - l3|) and a sketch of the robot in ``pose_deg``
    (mirrored to the positive branch in the right panel).  Dashed: lines of
    mode 1; dash-dot: mode 2.  Numbers: the subspace IDs.
    """
    from .workspace import BRANCHES, cartesian_lines, subspace_map, tip_position

    par = Flebot2Params() if params is None else params
    lines = singular_lines("horizontal", par)
    fig = Figure(figsize=(11, 5.6), layout="constrained")
    axes = fig.subplots(1, 2)
    lo2, hi2 = np.radians(theta2_limits_deg)
    lo3, hi3 = np.radians(theta3_limits_deg)
    for ax, branch in zip(axes, BRANCHES):
        sign = -1 if branch == "theta3_negative" else 1
        b_lo, b_hi = (
            (max(lo3, -np.pi), min(hi3, 0.0)) if sign < 0 else (max(lo3, 0.0), min(hi3, np.pi))
        )
        t2 = np.linspace(lo2, hi2, 721)
        t3 = np.linspace(b_lo, b_hi, 361)
        edges = [(t2, np.full_like(t2, b_lo)), (t2, np.full_like(t2, b_hi))]
        if hi2 - lo2 < 2 * np.pi - 1e-12:  # theta2 limited: its limits are edges too
            edges += [(np.full_like(t3, lo2), t3), (np.full_like(t3, hi2), t3)]
        for a, b in edges:
            x, y = tip_position(a, b, par)
            ax.plot(x, y, "k-", lw=1.0)
        labelled = set()
        for mode, x, y in cartesian_lines(lines, par, branch):
            lab = None if mode in labelled else f"mode {mode} uncontrollable"
            labelled.add(mode)
            ax.plot(x, y, LINESTYLES[mode], color=COLORS[mode], lw=1.4, label=lab)
        smap = subspace_map(par, branch)
        for region in range(1, smap.count + 1):
            rt2, rt3 = smap.representative(region)
            x, y = tip_position(rt2, rt3, par)
            ax.text(float(x), float(y), str(region), ha="center", va="center", fontsize=11, weight="bold",
                    bbox={"boxstyle": "circle", "fc": "w", "ec": "0.5"})  # fmt: skip
        p2, p3 = math.radians(pose_deg[0]), sign * abs(math.radians(pose_deg[1]))
        ex, ey = par.l2 * math.sin(p2), par.l2 * math.cos(p2)
        tx, ty = tip_position(p2, p3, par)
        ax.plot([0, ex, float(tx)], [0, ey, float(ty)], "-o", color="0.25", lw=2.5, ms=5)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m] (radial, in the plane of theta1)")
        ax.set_ylabel("y [m] (up)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
        ax.set_title(
            f"({'ab'[BRANCHES.index(branch)]}) theta3 {'< 0' if sign < 0 else '> 0'}: "
            f"{smap.count} controllable subspaces",
            fontsize=10,
        )
    fig.suptitle(
        f"Fig. 6  Controllable subspaces in the workspace ({_param_note(params)})", fontsize=10
    )
    return fig
