"""What the model can do: controllability and where it is lost.

The vibration controllability matrix and its singular values, singular sets and lines,
workspace and controllable subspaces, sigma maps (and the grid and file helpers every
batched map shares), exact sensitivities of lines and frequencies.

May import: `flexmodel.numerics`, `flexmodel.core`.
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.analysis.controllability import (
        JACOBI_MAX_SWEEPS,
        controllability_matrix,
        jacobi_sv,
        krylov_matrix,
        modal_coupling,
        relative_sv,
        resolved,
        sigma,
        sigma_configurations,
        sigma_function,
        sigma_grid,
    )
    from flexmodel.analysis.lines import (
        Line,
        distance_to_lines,
        exact_nearest,
        foot_point,
        lines_json,
        nearest_point,
        nearest_segment,
    )
    from flexmodel.analysis.maps import plane_configurations, save_map
    from flexmodel.analysis.observability import (
        OBSERVABLE_TOL,
        ModalObservability,
        ObservabilitySystem,
        UnobservablePoint,
        modal_observability,
        observability_matrix,
        observe,
        servo_plant,
        unobservable_lines,
        unobservable_points,
        unobservable_set_points,
    )
    from flexmodel.analysis.sensitivity import frequency_sensitivities, line_sensitivity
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
        RatioMinimum,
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
    from flexmodel.analysis.workspace import (
        Crossing,
        SubspaceMap,
        branches,
        cartesian_lines,
        crossings,
        inverse_kinematics,
        path_crossings,
        subspace_map,
        tip_position,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "OBSERVABLE_TOL",
    "ModalObservability",
    "ObservabilitySystem",
    "UnobservablePoint",
    "modal_observability",
    "observability_matrix",
    "observe",
    "servo_plant",
    "unobservable_lines",
    "unobservable_points",
    "unobservable_set_points",
    "controllability_matrix",
    "krylov_matrix",
    "sigma_function",
    "sigma",
    "sigma_grid",
    "sigma_configurations",
    "modal_coupling",
    "jacobi_sv",
    "relative_sv",
    "resolved",
    "JACOBI_MAX_SWEEPS",
    "Line",
    "distance_to_lines",
    "nearest_point",
    "nearest_segment",
    "foot_point",
    "exact_nearest",
    "lines_json",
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
    "RatioMinimum",
    "root_sensitivity",
    "clear_cache",
    "DEFAULT_MODES",
    "select_modes",
    "eigen_residual",
    "singular_plane",
    "tip_position",
    "inverse_kinematics",
    "cartesian_lines",
    "Crossing",
    "crossings",
    "path_crossings",
    "SubspaceMap",
    "subspace_map",
    "branches",
    "plane_configurations",
    "save_map",
    "frequency_sensitivities",
    "line_sensitivity",
]
