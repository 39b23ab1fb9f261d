"""Figures of the paper, reproduced for any model (matplotlib, no pyplot state).

* Fig. 3: minimum singular value of Gc over (0, pi)^2 of a plane;
* Fig. 4: the complete map of singular lines on the torus;
* Fig. 5: real parts of the closed-loop poles of the vibration modes;
* Fig. 6: controllable subspaces in the workspace;
* Fig. 7: simulated steps at named configurations.

Each ``figN`` function takes a subsystem (and optionally a
:class:`~flexmodel.core.model.Plane`) and returns a ``matplotlib.figure.Figure``;
:func:`save` writes it as PNG and SVG.  Named configurations (the paper's
points A and B) are passed in, as ``{name: (a_deg, b_deg)}``.

The figures live in :mod:`~flexmodel.face.figures.plane_maps` (Figs. 3-6),
:mod:`~flexmodel.face.figures.responses` (Fig. 7, steps, runs) and
:mod:`~flexmodel.face.figures.shaping_motion`, on the shared pieces of
:mod:`~flexmodel.face.figures.common`; this module gathers their names.
"""

from __future__ import annotations

from flexmodel.face.figures.common import FORMATS, figure_for, save, save_as
from flexmodel.face.figures.plane_maps import fig3, fig4, fig5, fig6
from flexmodel.face.figures.responses import fig7, simulation_figure, step_figure
from flexmodel.face.figures.shaping_motion import motion_figure, shaper_curves, shaping_points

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
