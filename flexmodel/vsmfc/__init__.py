"""Tip position control of a single flexible link by variable structure model following.

The plant is the linear lumped-mass model of a single flexible link on a hub
(``robots/single_link.toml``: hub angle ``theta1`` and the lateral
displacements ``beam_y1..beam_y12`` of the 12 nodes of a 1 m aluminium strip),
driven by the hub torque ``tau`` [N m]::

    M q'' + K q = [1; 0] (tau + d + tau_f) + c_q F          (1)

``d`` a hub torque disturbance, ``tau_f`` hub Coulomb friction, ``F`` a lateral
force at the tip (an unmatched disturbance); ``c_q = [L, 0, ..., 0, 1]`` is the
gradient of the tip's lateral position.  The node coordinates are measured in
the rotating frame of the hub, from where the node would be on a rigid link
(docs/robots.md, Conventions), so the tip position -- the output -- is::

    y = L theta1 + w_tip,    w_tip = beam_y12                 (2)

reported in radians of *hub-equivalent angle* ``y / L``.

Design model (modal truncation)
-------------------------------
The free (hub-free) modes of the full 13-coordinate model: the generalised
eigenproblem ``K phi = omega^2 M phi``.  The rigid mode is exact,
``phi_0 = e_1 / sqrt(M11)`` with ``omega_0 = 0``; the flexible modes come from
the deflated problem ``K22 psi = omega^2 (M22 - M21 M11^-1 M12) psi`` with the
hub component ``-M11^-1 M12 psi`` (M-orthogonal to the rigid mode), all
mass-normalised.  With ``q = Phi eta`` each mode is a second-order subsystem::

    eta_i'' + omega_i^2 eta_i = b_i tau,   b_i = phi_i[0]      (3)

and the design model keeps the rigid mode and the first ``n`` flexible ones,
``x = [eta_0, eta_0', ..., eta_n, eta_n']`` (``2 (n + 1)`` states),
``x' = A x + b tau``, ``y = sum c_i eta_i``, ``c_i = L phi_i[0] + phi_i[tip]``.
The truncated modes stay in the plant (spillover is measured).  The tip
transfer function ``y / tau`` has right-half-plane zeros (non-minimum phase):
nothing below inverts it -- the sliding surface is a surface in the *state*
error, and the zero dynamics of ``(A, b, C)`` are placed by design.

Reference model
---------------
Rigid mode: ``eta_0m'' + 2 zeta wn eta_0m' + wn^2 eta_0m = wn^2 r`` with
``r = y_ref / c_0`` (the rigid-mode coordinate of the tip set point).
Flexible modes: heavily damped second-order models driven to zero,
``eta_im'' + 2 zeta_f omega_i eta_im' + omega_i^2 eta_im = 0`` (``zeta_f = 1``).
So ``x_m' = A_m x_m + B_m r`` and the tip reference is a second-order step
response (Young 1977, 1978; the design of the VSMFC paper).

Control law (Young 1978; Utkin 1977)
------------------------------------
Model-following error ``e = x_m - x`` (the controller measures ``x`` by the
modal filter ``eta_r = Phi_r^T M q`` of the nominal model)::

    e' = A e + f(t) - b (tau + d),   f = (A_m - A) x_m + B_m r       (4)
    s  = C e,  C b = 1   [s in N m s]                                  (5)
    tau = u_eq + (C b)^-1 [k sat(s / Phi) + lambda s]                  (6)
    u_eq = (C b)^-1 C (A_m x_m + B_m r - A x)

so that ``s' = -k sat(s / Phi) - lambda s - C b d``.  ``Phi = 0`` is the sign
law.  ``C`` places the poles of the *sliding motion* -- the zeros of
``C (sI - A)^-1 b`` -- by a closed-form partial-fraction expansion
(:func:`sliding_surface`, ``method="poles"``), or minimises
``int e^T Q e dt`` on it (``method="lq"``, Utkin and Young 1978).

Perfect model following (Erzberger 1968)
----------------------------------------
``x`` can follow ``x_m`` exactly iff ``(I - b b^+) (A_m - A) = 0`` and
``(I - b b^+) B_m = 0``.  With a single input they fail (the reference
accelerates the rigid mode without bending the link; the torque that does it
excites every flexible mode): :func:`erzberger` reports the residual.  The
unmatched part ``(I - b (Cb)^-1 C) f`` of the reference's forcing drives the
sliding motion and is the model-following error that remains while the
reference moves; it vanishes once the reference settles.

Invariance (Drazenovic 1969)
----------------------------
On the sliding surface the motion is invariant to a disturbance ``E w`` iff
``rank [b, E] = rank b``.  Matched, hence rejected: a hub torque disturbance and
hub friction (they enter like ``tau``, through ``b``, in the full model as in
the design model).  Not matched: a payload change (``m_tip``), a stiffness
change (``EI``), a tip force: :func:`matching_residual` and
:func:`parameter_matching` give the unmatched fraction.  With a boundary layer
``Phi > 0`` invariance is approximate: see :func:`matched_bound`.

Simulation
----------
The *full* model (all 12 flexible modes), undamped as in the model files
(optionally with modal damping of its free modes, :func:`link_plant`), is
propagated exactly between samples in its own free modes (closed-form
solutions of (3) for a constant input; cross-checked against ``solve_ivp``
in the tests).  The controller is *sampled* at ``dt`` with a zero-order hold
(the sign law of ``Phi = 0`` is therefore the discrete-time sign law with
period ``dt``: the "fixed small step" treatment of the discontinuity).  Hub
Coulomb friction (static = kinetic, ``|tau_f| <= F_c``) is event-aware: hub
stops and breakaways are located inside a sample by Brent's method on the
closed-form solution, and while the hub sticks the link moves clamped
(eigendecomposition of the hub-locked model).

The controller measures the retained modal states through the *nominal*
modal filter.  On the nominal plant the truncated modes cannot enter it (no
observation spillover, only control spillover); on an off-nominal plant
(payload) they leak in, and with the undamped model the sampled loop then
has a slowly growing truncated mode (:func:`closed_loop_growth`,
:func:`critical_damping`).

Units: SI throughout; angles of the CLI in degrees, of the arrays in radians.

Modules
-------
* :mod:`~flexmodel.vsmfc.plant` -- the full model (1)-(2), its free modes and the
  design model (3);
* :mod:`~flexmodel.vsmfc.reference` -- the reference model;
* :mod:`~flexmodel.vsmfc.surface` -- the sliding surface (pole placement, LQ surface);
* :mod:`~flexmodel.vsmfc.sampled` -- the full model under a zero-order hold: the
  closed-form propagation of its modes and the growth rate of a sampled loop;
* :mod:`~flexmodel.vsmfc.designs` -- the VSMFC (4)-(6) with its boundary layer, and
  the LQR baseline;
* :mod:`~flexmodel.vsmfc.analysis` -- Erzberger, matching, the boundary-layer and
  reaching-time bounds, the error of ideal sliding, the sampled loop's stability;
* :mod:`~flexmodel.vsmfc.simulation` -- the sampled closed loop on the full model,
  with hub friction;
* :mod:`~flexmodel.vsmfc.observer` -- the hub encoder and root gauge, and the
  VSMFC fed by their Kalman observer instead of the modal filter;
* :mod:`~flexmodel.vsmfc.performance` -- the figures of merit of a run;
* :mod:`~flexmodel.vsmfc.study` -- the run of ``flexmodel vsmfc``, the scenarios of
  the figures, and the study of the paper.

May import: `flexmodel.control`, `flexmodel.shaping`, `flexmodel.analysis`,
`flexmodel.numerics`, `flexmodel.core`; not `flexmodel.dynamics` (a sibling).

References
----------
* Young, K.-K. D., 1977, "Asymptotic stability of model reference systems with
  variable structure control", IEEE Trans. Automatic Control 22(2), 279-281.
* Young, K.-K. D., 1978, "Design of variable structure model-following control
  systems", IEEE Trans. Automatic Control 23(6), 1079-1085.
* Drazenovic, B., 1969, "The invariance conditions in variable structure
  systems", Automatica 5(3), 287-295.
* Erzberger, H., 1968, "Analysis and design of model following control systems
  by state space techniques", Proc. Joint Automatic Control Conf., 572-581.
* Utkin, V. I., 1977, "Variable structure systems with sliding modes", IEEE
  Trans. Automatic Control 22(2), 212-222.
* Utkin, V. I., and Young, K.-K. D., 1978, "Methods for constructing
  discontinuity planes in multidimensional variable structure systems",
  Automation and Remote Control 39(10), 1466-1470.
* Slotine, J.-J. E., 1984, "Sliding controller design for non-linear systems",
  Int. J. Control 40(2), 421-434 (the boundary layer).
* Balas, M. J., 1978, "Feedback control of flexible systems", IEEE Trans.
  Automatic Control 23(4), 673-679 (control and observation spillover).
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.vsmfc.analysis import (
        ErzbergerResult,
        MatchedBound,
        closed_loop_growth,
        critical_damping,
        erzberger,
        matched_bound,
        matching_residual,
        model_following_error,
        parameter_matching,
        reaching_time_bound,
    )
    from flexmodel.vsmfc.designs import (
        BANDWIDTH_FRACTION,
        DEFAULT_SWITCHING_GAIN,
        LAMBDA_FRACTION,
        LQR_BRYSON,
        MAX_POLE_DT,
        SAMPLING_FRACTION,
        LQRDesign,
        VSMFCDesign,
        default_boundary_layer,
        design_lqr,
        design_vsmfc,
    )
    from flexmodel.vsmfc.observer import (
        HUB_SD,
        MOMENT_SD,
        OBSERVER_TORQUE_PSD,
        Observer,
        ObserverRun,
        design_observer,
        observer_comparison,
        sensor_matrix,
        simulate_observed,
    )
    from flexmodel.vsmfc.performance import (
        SETTLE_BAND,
        TV_WINDOW,
        Metrics,
        metrics,
    )
    from flexmodel.vsmfc.plant import (
        DEFAULT_MODES,
        LinkPlant,
        ReducedModel,
        link_plant,
        reduce,
    )
    from flexmodel.vsmfc.reference import (
        DEFAULT_WN,
        DEFAULT_ZETA,
        FLEX_REFERENCE_ZETA,
        ReferenceModel,
        reference_model,
        second_order_step,
    )
    from flexmodel.vsmfc.sampled import (
        DEFAULT_DT,
        Growth,
        hold_coefficients,
        sampled_growth,
    )
    from flexmodel.vsmfc.simulation import (
        CLI_DURATION,
        DEFAULT_DURATION,
        DEFAULT_STEP_DEG,
        Simulation,
        open_loop,
        simulate_vsmfc,
    )
    from flexmodel.vsmfc.study import (
        PAYLOAD_FACTORS,
        SCENARIOS,
        STIFFNESS_FACTORS,
        STUDY_DAMPINGS,
        Scenario,
        scenario,
        vsmfc_run,
        vsmfc_study,
        vsmfc_summary_text,
    )
    from flexmodel.vsmfc.surface import (
        RIGID_POLE_CAP,
        RIGID_POLE_FACTOR,
        SLIDING_ZETA,
        SlidingSurface,
        default_sliding_poles,
        sliding_poles,
        sliding_surface,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "DEFAULT_MODES",
    "LinkPlant",
    "ReducedModel",
    "link_plant",
    "reduce",
    "DEFAULT_WN",
    "DEFAULT_ZETA",
    "FLEX_REFERENCE_ZETA",
    "ReferenceModel",
    "reference_model",
    "second_order_step",
    "RIGID_POLE_FACTOR",
    "RIGID_POLE_CAP",
    "SLIDING_ZETA",
    "SlidingSurface",
    "default_sliding_poles",
    "sliding_poles",
    "sliding_surface",
    "DEFAULT_DT",
    "Growth",
    "hold_coefficients",
    "sampled_growth",
    "DEFAULT_SWITCHING_GAIN",
    "BANDWIDTH_FRACTION",
    "SAMPLING_FRACTION",
    "LAMBDA_FRACTION",
    "MAX_POLE_DT",
    "LQR_BRYSON",
    "VSMFCDesign",
    "LQRDesign",
    "default_boundary_layer",
    "design_vsmfc",
    "design_lqr",
    "ErzbergerResult",
    "MatchedBound",
    "erzberger",
    "matching_residual",
    "parameter_matching",
    "matched_bound",
    "reaching_time_bound",
    "model_following_error",
    "closed_loop_growth",
    "critical_damping",
    "DEFAULT_STEP_DEG",
    "DEFAULT_DURATION",
    "CLI_DURATION",
    "Simulation",
    "open_loop",
    "simulate_vsmfc",
    "SETTLE_BAND",
    "TV_WINDOW",
    "Metrics",
    "metrics",
    "PAYLOAD_FACTORS",
    "STIFFNESS_FACTORS",
    "STUDY_DAMPINGS",
    "SCENARIOS",
    "Scenario",
    "scenario",
    "vsmfc_run",
    "vsmfc_summary_text",
    "vsmfc_study",
    "HUB_SD",
    "MOMENT_SD",
    "OBSERVER_TORQUE_PSD",
    "sensor_matrix",
    "Observer",
    "design_observer",
    "ObserverRun",
    "simulate_observed",
    "observer_comparison",
]
