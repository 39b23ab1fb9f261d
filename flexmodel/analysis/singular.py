"""Singular sets: configurations where a vibration mode is uncontrollable.

Mode ``i`` (the ``i``-th clamped mode ``phi_i``, ascending) is lost exactly
when it produces no reaction on the actuated joints, ``M12(theta) phi_i = 0``
(docs/model.md).  For a single-input subsystem this is one equation in the
``d`` configuration variables, so the singular set of each mode is

* ``d = 0``: empty or everything -- one controllability number instead
  (:func:`controllability_number`);
* ``d = 1``: points (:func:`singular_points` along the one angle);
* ``d = 2``: curves on the torus (:func:`singular_lines`), the paper's lines;
* ``d > 2``: a hypersurface; its lines on a 2-D slice (a
  :class:`~flexmodel.core.model.Plane` that varies two angles and fixes the others).

Roots on a straight path come from :mod:`flexmodel.refine` (scan of the
signed reaction, refined by ``casadi.rootfinder`` on the square labelled
system); lines are traced by pseudo-arclength continuation
(:mod:`flexmodel.continuation`) of the same system with both plane angles
unknown.  Every reported point is verified independently of the Newton
system: ``sigma_min/sigma_max`` of Gc below :data:`RATIO_TOL` (or, where the
subsystem's input matrix vanishes -- for FLEBOT II the whole arm on the
vertical axis -- ``B = 0``: every mode is lost), and its clamped frequency
equal to one of the free frequencies within :data:`FREQ_TOL`.

A subsystem with several joints loses a mode only where ``M12 phi_i = 0``
holds for every joint at once (``nj`` equations): generically nowhere on a
plane; :func:`min_ratio` reports the smallest ``sigma_min/sigma_max`` instead.

Which modes: every function takes ``modes`` (1-based); the commands look at
the first :data:`DEFAULT_MODES` unless told (:func:`select_modes`).

The pieces: the labelled system (:mod:`~flexmodel.analysis.singular_system`),
the checked points and the roots on cuts (:mod:`~flexmodel.analysis.singular_cuts`),
the traced lines (:mod:`~flexmodel.analysis.singular_trace`) and the summaries
(:mod:`~flexmodel.analysis.singular_summaries`); this module gathers their
names, where the package and its users import them.
"""

from __future__ import annotations

from flexmodel.analysis.singular_cuts import (
    AXIS_REL_TOL,
    FREQ_TOL,
    RATIO_TOL,
    SingularPoint,
    VerificationError,
    roots_on_cut,
    singular_points,
    verify_point,
)
from flexmodel.analysis.singular_summaries import (
    controllability_number,
    min_ratio,
    min_ratio_bounds,
    root_sensitivity,
)
from flexmodel.analysis.singular_system import (
    DEFAULT_MODES,
    LabelledSystem,
    eigen_residual,
    labelled_system,
    select_modes,
    singular_plane,
)
from flexmodel.analysis.singular_trace import (
    clear_cache,
    singular_lines,
    trace_line,
)

__all__ = [
    "RATIO_TOL",
    "FREQ_TOL",
    "AXIS_REL_TOL",
    "VerificationError",
    "SingularPoint",
    "LabelledSystem",
    "labelled_system",
    "verify_point",
    "roots_on_cut",
    "singular_points",
    "singular_lines",
    "trace_line",
    "controllability_number",
    "min_ratio",
    "min_ratio_bounds",
    "root_sensitivity",
    "clear_cache",
    "DEFAULT_MODES",
    "select_modes",
    "eigen_residual",
    "singular_plane",
]
