"""Figures of the VSMFC study (matplotlib ``Figure`` objects, no pyplot state).

* :func:`fig_step` -- the 10 deg tip step: reference model, VSMFC, LQR, and
  the torques;
* :func:`fig_disturbance` -- a 0.2 N m hub torque step (matched) at 1 s: tip
  error of the VSMFC (boundary layer and sign law) and of the LQR, with the
  boundary-layer prediction (:func:`flexmodel.vsmfc.matched_bound`);
* :func:`fig_robustness` -- the step over the payload range 0.5 to 2 times
  nominal (unmatched), VSMFC and LQR;
* :func:`fig_chattering` -- the torque with and without the boundary layer,
  and the tip displacement of the truncated modes (spillover);
* :func:`fig_run` -- one run of :func:`flexmodel.vsmfc.vsmfc_run` (the plot of
  ``flexmodel vsmfc``): the tip and its reference model, the hub torque.

Each ``fig_<scenario>`` function takes the :class:`flexmodel.vsmfc.Scenario` it
draws (computed with the defaults when omitted), :func:`fig_run` the run it
draws, and an optional ``fig`` to draw into (it is cleared); each returns the
figure.  Angles are hub-equivalent tip angles ``y / L`` in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from flexmodel.face.figures.common import FigureLike, figure_for
from flexmodel.vsmfc import Scenario, scenario

__all__ = ["fig_step", "fig_disturbance", "fig_robustness", "fig_chattering", "fig_run"]

_DEG = 180.0 / math.pi


def _check(sc: Scenario, name: str) -> Scenario:
    if sc.name != name:
        from flexmodel.core.errors import ConfigurationError

        raise ConfigurationError(f"this figure draws the {name!r} scenario, got {sc.name!r}")
    return sc


def fig_step(sc: Scenario | None = None, fig: FigureLike | None = None) -> FigureLike:
    """Tip step: the reference model, the VSMFC and the LQR on the full model.

    Parameters
    ----------
    sc : Scenario, optional
        The scenario's runs (default: computed, :func:`flexmodel.vsmfc.scenario`).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    sc = _check(scenario("step") if sc is None else sc, "step")
    fig = figure_for(fig, (8.0, 6.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    vs, lq = sc.run("vsmfc"), sc.run("lqr")
    ax1.plot(vs.t, vs.reference * _DEG, "k--", lw=1.2, label="reference model")
    ax1.plot(vs.t, vs.tip * _DEG, color="tab:blue", label="VSMFC")
    ax1.plot(lq.t, lq.tip * _DEG, color="tab:red", label="LQR")
    ax1.axhline(vs.step_rad * _DEG, color="0.6", lw=0.6)
    ax1.set_ylabel("tip, hub-equivalent [deg]")
    d = sc.design
    ax1.set_title(
        f"tip step, full model ({d.reduced.modes} of 12 flexible modes designed), "
        rf"$\omega_n$ = {d.reference.wn:g} rad/s, $\zeta$ = {d.reference.zeta:g}"
    )
    ax1.legend(loc="lower right")
    ax2.plot(vs.t, vs.u, color="tab:blue", label="VSMFC")
    ax2.plot(lq.t, lq.u, color="tab:red", label="LQR")
    ax2.set_ylabel("hub torque [N m]")
    ax2.set_xlabel("time [s]")
    ax2.legend(loc="upper right")
    return fig


def fig_disturbance(sc: Scenario | None = None, fig: FigureLike | None = None) -> FigureLike:
    """Matched disturbance: tip error after a hub torque step, and the torques.

    Parameters
    ----------
    sc : Scenario, optional
        The scenario's runs (default: computed, :func:`flexmodel.vsmfc.scenario`).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    sc = _check(scenario("disturbance") if sc is None else sc, "disturbance")
    fig = figure_for(fig, (8.0, 6.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    colors = {"vsmfc": "tab:blue", "vsmfc phi=0": "tab:green", "lqr": "tab:red"}
    labels = {
        "vsmfc": rf"VSMFC, $\Phi$ = {sc.design.phi:.3g} N m s",
        "vsmfc phi=0": r"VSMFC, $\Phi$ = 0 (sign law)",
        "lqr": "LQR",
    }
    order = ("vsmfc phi=0", "lqr", "vsmfc")  # the boundary-layer law on top
    for name in order:
        sim = sc.run(name)
        style = {"ls": "--"} if name == "vsmfc" else {}
        ax1.plot(
            sim.t, (sim.tip - sim.reference) * _DEG, color=colors[name], label=labels[name], **style
        )
        alpha = 0.35 if name == "vsmfc phi=0" else 1.0
        ax2.plot(sim.t, sim.u, color=colors[name], lw=0.8, alpha=alpha, label=labels[name])
    pred = sc.note("predicted") * _DEG
    ax1.axhline(pred, color="tab:blue", ls=":", lw=1.0, label="boundary-layer prediction")
    td = sc.note("t_d")
    for ax in (ax1, ax2):
        ax.axvline(td, color="0.6", lw=0.6)
    ax1.set_ylabel("tip - reference [deg]")
    ax1.set_title(f"hub torque step of {sc.note('d'):g} N m at {td:g} s (matched)")
    ax1.legend(loc="upper left", fontsize="small")
    ax2.set_ylabel("hub torque [N m]")
    ax2.set_xlabel("time [s]")
    ax2.set_ylim(-3.0, 3.0)
    return fig


def fig_robustness(sc: Scenario | None = None, fig: FigureLike | None = None) -> FigureLike:
    """Payload from 0.5 to 2 times nominal (unmatched): tip and tracking error.

    Parameters
    ----------
    sc : Scenario, optional
        The scenario's runs (default: computed, :func:`flexmodel.vsmfc.scenario`).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    sc = _check(scenario("payload") if sc is None else sc, "payload")
    fig = figure_for(fig, (11.0, 5.0))
    ax1, ax2 = fig.subplots(1, 2)
    names = [n for n, _ in sc.runs if n.startswith("vsmfc")]
    cmap = [
        tuple(float(x) for x in c)
        for c in np.linspace([0.1, 0.3, 0.8], [0.9, 0.4, 0.1], max(len(names), 2))
    ]
    for color, name in zip(cmap, names):
        factor = name.split("x", 1)[1]
        vs, lq = sc.run(name), sc.run("lqr x" + factor)
        ax1.plot(vs.t, vs.tip * _DEG, color=color, label=f"VSMFC, m_tip x{factor}")
        ax1.plot(lq.t, lq.tip * _DEG, color=color, ls="--", lw=0.9)
        ax2.plot(vs.t, (vs.tip - vs.reference) * _DEG, color=color, label=f"x{factor}")
        ax2.plot(lq.t, (lq.tip - lq.reference) * _DEG, color=color, ls="--", lw=0.9)
    ref = sc.run(names[0])
    ax1.plot(ref.t, ref.reference * _DEG, "k:", lw=1.2, label="reference model")
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("tip, hub-equivalent [deg]")
    ax1.set_title("payload range (solid VSMFC, dashed LQR)")
    ax1.legend(loc="lower right", fontsize="small")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("tip - reference [deg]")
    ax2.set_title(f"tracking error (plant damping {100 * sc.note('damping'):g} %)")
    ax2.legend(loc="upper right", fontsize="small")
    return fig


def fig_chattering(sc: Scenario | None = None, fig: FigureLike | None = None) -> FigureLike:
    """Torque with the sign law and with the boundary layer; truncated-mode tip motion.

    Parameters
    ----------
    sc : Scenario, optional
        The scenario's runs (default: computed, :func:`flexmodel.vsmfc.scenario`).
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    sc = _check(scenario("chattering") if sc is None else sc, "chattering")
    fig = figure_for(fig, (11.0, 6.5))
    axes = fig.subplots(2, 2)
    a, b = sc.run("phi"), sc.run("phi=0")
    lab_a = rf"$\Phi$ = {sc.design.phi:.3g} N m s"
    lab_b = r"$\Phi$ = 0"
    ax = axes[0, 0]
    ax.plot(b.t, b.u, color="tab:green", lw=0.5, label=lab_b)
    ax.plot(a.t, a.u, color="tab:blue", label=lab_a)
    ax.set_ylabel("hub torque [N m]")
    ax.set_title("torque")
    ax.legend(loc="upper right", fontsize="small")
    ax = axes[0, 1]
    sel = (a.t >= 0.5) & (a.t <= 0.52)
    ax.step(b.t[sel], b.u[sel], where="post", color="tab:green", lw=0.8, label=lab_b)
    ax.step(a.t[sel], a.u[sel], where="post", color="tab:blue", label=lab_a)
    ax.set_title(f"zoom: one sample = {1e3 * a.dt:g} ms")
    ax.legend(loc="upper right", fontsize="small")
    ax = axes[1, 0]
    ax.plot(b.t, b.truncated * 1e6, color="tab:green", lw=0.5, label=lab_b)
    ax.plot(a.t, a.truncated * 1e6, color="tab:blue", lw=0.8, label=lab_a)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"truncated modes at the tip [$\mu$m]")
    ax.set_title("spillover")
    ax.legend(loc="upper right", fontsize="small")
    ax = axes[1, 1]
    tiny = 1e-12
    ax.semilogy(b.t, np.abs(b.s) + tiny, color="tab:green", lw=0.5, label=lab_b)
    ax.semilogy(a.t, np.abs(a.s) + tiny, color="tab:blue", label=lab_a)
    ax.axhline(sc.design.phi, color="tab:blue", ls=":", label=r"boundary layer $\Phi$")
    ax.axhline(2 * sc.design.k * a.dt, color="tab:green", ls=":", label="sign-law band 2 k dt")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|s| [N m s]")
    ax.set_title("sliding variable")
    ax.legend(loc="upper right", fontsize="small")
    return fig


def fig_run(run: Mapping[str, Any], fig: FigureLike | None = None) -> FigureLike:
    """One VSMFC tip step: the tip and its reference model, and the hub torque.

    Parameters
    ----------
    run : mapping
        What :func:`flexmodel.vsmfc.vsmfc_run` returns: ``t`` [s], ``reference``
        and ``tip`` [rad of hub-equivalent angle], ``u`` [N m].
    fig : Figure or SubFigure, optional
        Where to draw (cleared); default a new 8 x 6 in figure.

    Returns
    -------
    Figure or SubFigure
        The figure.
    """
    fig = figure_for(fig, (8.0, 6.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(run["t"], np.degrees(run["reference"]), "k--", label="reference model")
    ax1.plot(run["t"], np.degrees(run["tip"]), label="tip (full model)")
    ax1.set_ylabel("tip, hub-equivalent [deg]")
    ax1.legend(fontsize=8)
    ax2.plot(run["t"], run["u"])
    ax2.set_ylabel("hub torque [N m]")
    ax2.set_xlabel("time [s]")
    return fig
