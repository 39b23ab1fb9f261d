"""Motion in time: the nonlinear model, scenarios and shaped steps.

Nonlinear simulation (CVODES) with servo, laws, scheduled gains and shaped steps; the
scenarios of ``flexmodel simulate`` set up on it; motion scenarios across subspaces;
shaped steps of the closed loop; output feedback (LQG on measured outputs).

May import: `flexmodel.control`, `flexmodel.shaping`, `flexmodel.analysis`,
`flexmodel.numerics`, `flexmodel.core`.
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.dynamics.full_plant import (
        JOINT_MODES,
        design_state,
        joint_modes,
        law_reference,
        plant_ode,
        servo_ode,
    )
    from flexmodel.dynamics.law_gains import (
        Gains,
        fixed_gains,
        scheduled_gains,
    )
    from flexmodel.dynamics.minimum_jerk import (
        MinimumJerk,
    )
    from flexmodel.dynamics.motion import (
        MotionRun,
        modal_history,
        path_run,
    )
    from flexmodel.dynamics.nonlinear import (
        SimulationResult,
        simulate_nonlinear,
    )
    from flexmodel.dynamics.output_feedback import (
        LQGRun,
        compare_lqg,
        sensor_outputs,
        simulate_lqg,
    )
    from flexmodel.dynamics.residual import (
        matrix_pencil,
        residual_modal_amplitudes,
    )
    from flexmodel.dynamics.scenarios import (
        DEFAULT_SCENARIO_LAW,
        MOVE_TIME,
        SCENARIO_LAWS,
        ScenarioRun,
        law_subsystem,
        simulate_scenario,
    )
    from flexmodel.dynamics.shaped_steps import (
        LIGHT_DAMPING,
        ShapedStep,
        band_along_path,
        closed_loop_shaper,
        mismatch_study,
        modal_amplitude,
        path_shaper,
        scheduled_shaping_study,
        shaped_step,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "MinimumJerk",
    "Gains",
    "fixed_gains",
    "scheduled_gains",
    "SimulationResult",
    "simulate_nonlinear",
    "residual_modal_amplitudes",
    "matrix_pencil",
    "servo_ode",
    "JOINT_MODES",
    "joint_modes",
    "plant_ode",
    "design_state",
    "law_reference",
    "SCENARIO_LAWS",
    "DEFAULT_SCENARIO_LAW",
    "MOVE_TIME",
    "ScenarioRun",
    "law_subsystem",
    "simulate_scenario",
    "modal_history",
    "MotionRun",
    "path_run",
    "band_along_path",
    "path_shaper",
    "scheduled_shaping_study",
    "LIGHT_DAMPING",
    "closed_loop_shaper",
    "ShapedStep",
    "shaped_step",
    "modal_amplitude",
    "mismatch_study",
    "LQGRun",
    "sensor_outputs",
    "simulate_lqg",
    "compare_lqg",
]
