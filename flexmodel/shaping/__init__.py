"""Input shapers: ZV, ZVD, ZVDD, extra-insensitive (EI, multi-hump EI) and specified-insensitivity.

A shaper is a sequence of impulses ``A_i delta(t - t_i)`` (first at ``t = 0``,
ascending, ``sum A_i = 1``) that is convolved with a command.  For a
second-order mode ``x'' + 2 zeta omega x' + omega^2 x = omega^2 u`` its
*residual vibration* -- the amplitude of the vibration after the last impulse,
relative to that of the unshaped step -- is (Singer and Seering 1990)::

    V(w, z) = exp(-z w t_N) sqrt[(sum A_i exp(z w t_i) cos(w_d t_i))^2
                                 + (sum A_i exp(z w t_i) sin(w_d t_i))^2],
    w_d = w sqrt(1 - z^2).

It is evaluated here in the overflow-free form with ``exp(-z w (t_N - t_i))``
inside the sums (:func:`residual_vibration`).

Shapers
-------
* ``zv``, ``zvd``, ``zvdd`` -- closed forms for any damping (Singer and Seering
  1990; Singhose et al. 1997): ``K = exp(-zeta pi / sqrt(1 - zeta^2))``,
  amplitudes ``binom(m, k) K^k / (1 + K)^m`` (``m = 1, 2, 3``), impulses every
  half damped period ``pi / omega_d``.
* ``ei``, ``ei2``, ``ei3`` -- extra-insensitive shapers with one, two and three
  humps of height ``Vtol`` (Singhose, Seering and Singer 1994; Singhose, Porter,
  Tuttle and Singer 1997).  Undamped: the published closed forms
  (:func:`ei_closed_form`).  They are the Dolph-Chebyshev impulse arrays
  ``V(r) = Vtol |T_(n-1)(cos(pi r / 2) / x0)|`` (``r = w / omega``, impulses every
  half period, ``T_k`` the Chebyshev polynomial), which gives the
  ``h``-hump EI shaper for every ``h`` (:func:`chebyshev_ei`); the closed forms
  are checked against it.  Damped: solved numerically (:func:`ei_numerical`)
  from the defining conditions with ``casadi.rootfinder`` (Newton), by
  continuation in ``zeta`` from the undamped closed form.
* ``si`` -- specified insensitivity: the shortest shaper with ``V <= Vtol`` on
  a band ``[w_lo, w_hi]`` (Singhose, Seering and Singer 1996), by
  ``casadi.nlpsol`` (IPOPT) with the constraint on a grid, verified on a
  ten-times denser grid (:func:`si`).  Several modes: one band per mode,
  designed simultaneously (:func:`si_multimode`).

Conditions defining the ``h``-hump EI shaper (``n = h + 2`` impulses)
----------------------------------------------------------------------
Unknowns: amplitudes ``A_1..A_n``, times ``t_2..t_n`` (``t_1 = 0``), and the
frequencies of the humps and zeros except the one at the design frequency
``omega``.  Equations (``4 h + 3`` of them, as many as unknowns)::

    sum A_i = 1
    V(w_hump)^2 = Vtol^2,  d(V^2)/dw (w_hump) = 0      h humps
    C(w_zero) = S(w_zero) = 0                           h + 1 zeros

(``C``, ``S`` the two sums above, so ``V = 0`` is two smooth equations).  The
humps and zeros alternate, ``zero < hump < zero < ... < zero``; for odd ``h``
the middle hump is at ``omega`` (``V(omega) = Vtol``), for even ``h`` the middle
zero is (``V(omega) = 0``).  For ``h = 1`` this is the damped EI shaper of
Singhose et al. (1994): hump at ``omega`` with zero slope, zeros either side.

Insensitivity
-------------
The width of the contiguous band around the design frequency on which
``V <= Vtol``, divided by the design frequency (:func:`insensitivity`).  Its
edges are roots of ``V - Vtol`` (``scipy.optimize.brentq``), bracketed from a
scan.  Humps that touch ``Vtol`` (EI shapers, SI optima) count as inside the
band up to the relative tolerance :data:`HUMP_RTOL`.

Undamped insensitivities at ``Vtol = 5 %`` (computed here and solved
analytically in the tests; the EI value is the 0.40 stated by Singhose et al.
1994): ZV 0.0637, ZVD 0.2871, ZVDD 0.4804, EI 0.3995, two-hump EI 0.7245,
three-hump EI 0.9639.  With ``zeta = 0.1`` (designed and evaluated at 0.1): ZV
0.0751, ZVD 0.3402, ZVDD 0.5744, EI 0.4720, two-hump EI 0.8597, three-hump EI
1.1514.

Units: times [s], frequencies [rad/s], ``zeta``, ``Vtol`` and amplitudes [-].

May import: `flexmodel.core` -- the layer imports nothing else of flexmodel.
"""

from typing import TYPE_CHECKING

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.shaping.closed_form import (
        chebyshev_ei,
        chebyshev_parts,
        ei_closed_form,
        ei_type,
        zv,
        zvd,
        zvdd,
    )
    from flexmodel.shaping.designs import (
        DEFAULT_SI_WIDTH,
        SHAPER_TYPES,
        check_shaper_type,
        design_shaper,
        shaper_report,
    )
    from flexmodel.shaping.extra_insensitive import (
        ei,
        ei_frequencies,
        ei_numerical,
    )
    from flexmodel.shaping.frequency_sampling import (
        si_final_check,
        si_optimise,
    )
    from flexmodel.shaping.multimode import (
        MultiModeSI,
        si_multimode,
    )
    from flexmodel.shaping.quantities import (
        DEFAULT_VTOL,
        MAX_HUMPS,
        check_band,
        check_humps,
        check_omega,
        check_ts,
        check_vtol,
        check_zeta,
    )
    from flexmodel.shaping.residual import (
        HUMP_RTOL,
        impulse_vibration,
        insensitivity,
        insensitivity_band,
        residual_vibration,
        residual_vibration_slope,
    )
    from flexmodel.shaping.shaper import (
        MAX_CONVOLVED_IMPULSES,
        Shaper,
        convolve,
        discrete_vibration,
        discretize,
        make_shaper,
    )
    from flexmodel.shaping.specified_insensitivity import (
        si,
        si_tradeoff,
    )
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "check_shaper_type",
    "SHAPER_TYPES",
    "HUMP_RTOL",
    "DEFAULT_VTOL",
    "DEFAULT_SI_WIDTH",
    "MAX_HUMPS",
    "Shaper",
    "MultiModeSI",
    "residual_vibration",
    "residual_vibration_slope",
    "zv",
    "zvd",
    "zvdd",
    "ei_closed_form",
    "chebyshev_ei",
    "ei_numerical",
    "ei_frequencies",
    "ei",
    "si",
    "si_multimode",
    "si_tradeoff",
    "convolve",
    "insensitivity_band",
    "insensitivity",
    "discretize",
    "discrete_vibration",
    "shaper_report",
    "design_shaper",
    "check_omega",
    "check_zeta",
    "check_vtol",
    "check_ts",
    "check_band",
    "check_humps",
    "MAX_CONVOLVED_IMPULSES",
    "make_shaper",
    "impulse_vibration",
    "ei_type",
    "chebyshev_parts",
    "si_optimise",
    "si_final_check",
]
