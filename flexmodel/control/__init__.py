"""Feedback: the design plant, its laws and the closed loop.

The design plant (:mod:`~flexmodel.control.plant`), Bryson's-rule weights with scales
from the model (:mod:`~flexmodel.control.weights`), LQR and the
stabilisability test (:mod:`~flexmodel.control.lq`), the structured law of Eq. (14)
(:mod:`~flexmodel.control.structured_law`), pole-to-mode assignment
(:mod:`~flexmodel.control.assignment`), the closed loop and its step response
(:mod:`~flexmodel.control.loop`), closed-loop pole maps (:mod:`~flexmodel.control.pole_maps`)
and their sensitivities (:mod:`~flexmodel.control.sensitivity`), the stability of a
sampled law (:mod:`~flexmodel.control.sampled`), and the Kalman filter and LQG
(:mod:`~flexmodel.control.estimation`), sampled and scheduled
(:mod:`~flexmodel.control.filter_schedule`).

May import: `flexmodel.analysis`, `flexmodel.numerics`, `flexmodel.core`.
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.control.assignment import ModePole, assign_modes, closed_loop_modes, mode_scores
    from flexmodel.control.estimation import (
        STATE_PSD,
        TORQUE_PSD,
        KalmanResult,
        LQGResult,
        NotDetectableError,
        error_covariance,
        kalman,
        lqg,
        lqg_closed_loop,
        measurement_psd,
        modal_observability,
        mode_error_variance,
        process_noise,
    )
    from flexmodel.control.filter_schedule import ScheduledFilter, discrete_filter, scheduled_filter
    from flexmodel.control.loop import (
        ClosedLoop,
        StepResponse,
        closed_loop,
        identify_damping,
        step_response,
    )
    from flexmodel.control.lq import (
        AXIS_TOL,
        KRONECKER_MAX,
        STABILIZABILITY_TOL,
        LQResult,
        NotStabilizableError,
        check_stabilizable,
        joint_pi_gain,
        lqr,
        lyapunov,
        lyapunov_function,
        riccati_residual,
        stabilizability_measure,
        uncontrollable_eigenvalues,
    )
    from flexmodel.control.plant import (
        design_plant,
        design_state_names,
        design_statespace,
        plant_function,
    )
    from flexmodel.control.pole_maps import (
        closed_loop_modes_grid,
        closed_loop_real_parts,
        low_damping_bands,
        pole_kernel_available,
    )
    from flexmodel.control.sampled import (
        SampledLoop,
        check_sampled_law,
        sampled_loop,
        zero_order_hold,
    )
    from flexmodel.control.sensitivity import closed_loop_sensitivities
    from flexmodel.control.structured_law import StructuredResult, structured
    from flexmodel.control.weights import (
        BRYSON_MAX,
        BRYSON_UNITS,
        DEFLECTION_FRACTION,
        SMALL_DEFLECTION_FRACTION,
        LargeDeflectionWarning,
        Weights,
        bryson_scales,
        default_weights,
        deflection_report,
        link_lengths,
        warn_large_deflection,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "SampledLoop",
    "check_sampled_law",
    "sampled_loop",
    "zero_order_hold",
    # plant
    "plant_function",
    "design_plant",
    "design_statespace",
    "design_state_names",
    # lqr
    "KRONECKER_MAX",
    "STABILIZABILITY_TOL",
    "AXIS_TOL",
    "BRYSON_MAX",
    "NotStabilizableError",
    "Weights",
    "default_weights",
    "BRYSON_UNITS",
    "DEFLECTION_FRACTION",
    "SMALL_DEFLECTION_FRACTION",
    "LargeDeflectionWarning",
    "bryson_scales",
    "deflection_report",
    "link_lengths",
    "warn_large_deflection",
    "lyapunov_function",
    "lyapunov",
    "stabilizability_measure",
    "check_stabilizable",
    "uncontrollable_eigenvalues",
    "joint_pi_gain",
    "LQResult",
    "lqr",
    "riccati_residual",
    # structured
    "StructuredResult",
    "structured",
    # assignment
    "ModePole",
    "mode_scores",
    "assign_modes",
    "closed_loop_modes",
    # loop
    "ClosedLoop",
    "closed_loop",
    "StepResponse",
    "step_response",
    "identify_damping",
    # pole_maps
    "closed_loop_real_parts",
    "closed_loop_modes_grid",
    "low_damping_bands",
    "pole_kernel_available",
    # sensitivity
    "closed_loop_sensitivities",
    # estimation
    "TORQUE_PSD",
    "STATE_PSD",
    "NotDetectableError",
    "KalmanResult",
    "LQGResult",
    "ScheduledFilter",
    "measurement_psd",
    "process_noise",
    "kalman",
    "error_covariance",
    "lqg",
    "lqg_closed_loop",
    "modal_observability",
    "mode_error_variance",
    "discrete_filter",
    "scheduled_filter",
]
