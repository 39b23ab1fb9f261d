"""The face: what a user runs.

The command-line interface (a package, a module per command group), the figures, the
paper's reproduction, export to other languages, the benchmarks, and `paper` (the only
module that knows FLEBOT II's points and statements).

May import every layer; nothing imports it.
"""

from flexmodel.face.figures.common import (
    FORMATS,
    figure_for,
    param_note,
    plane_labels,
    save,
    save_as,
    tex_label,
)
from flexmodel.face.figures.estimation import fig_lqg, fig_observer_vsmfc
from flexmodel.face.figures.observability import observability_lines_figure
from flexmodel.face.figures.plane_maps import fig3, fig4, fig5, fig6
from flexmodel.face.figures.responses import fig7, simulation_figure, step_figure
from flexmodel.face.figures.shaping_motion import motion_figure, shaper_curves, shaping_points
from flexmodel.face.figures.sweeps import sweep_distance
from flexmodel.face.figures.vsmfc import (
    fig_chattering,
    fig_disturbance,
    fig_robustness,
    fig_run,
    fig_step,
)

__all__ = [
    "observability_lines_figure",
    "fig_lqg",
    "fig_observer_vsmfc",
    "sweep_distance",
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
    "param_note",
    "tex_label",
    "plane_labels",
    "fig_step",
    "fig_disturbance",
    "fig_robustness",
    "fig_chattering",
    "fig_run",
]
