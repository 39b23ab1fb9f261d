"""Nonlinear simulation: the checks that make the integrator trustworthy.

* energy: no servo, no damping, tau = 0, gravity on: total energy constant to
  1e-8 relative over 10 s from a large deflection and joint velocity; the
  angular momentum about the vertical axis (theta1 is cyclic) conserved;
* the linear limit: small deflections at a fixed configuration, frequencies
  identified by a matrix pencil equal the linear model's free frequencies
  (joints free) and clamped ones (joints held by a stiff PD) to 1e-5;
* equilibrium: started at the gravity deflection e0 with the joints held,
  nothing moves (below 1e-9 m over 5 s);
* the linear closed loop at A and B for a 0.1 deg step: the same response to
  5e-7 of each coordinate's peak (measured 4.4e-7, w3 at A).

The linear-limit checks run with g = 0: the linear model of Eq. (4) is
about e = 0 (the paper's second assumption), while with gravity the
equilibrium deflection e0 (a few mm for FLEBOT II) shifts the frequencies
by O(|e0| / l).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import MODEL, ROOT
from independent.chain_reference import ChainReference

from flexmodel import ConfigurationError
from flexmodel.control import loop as closedloop
from flexmodel.dynamics import nonlinear as sm
from flexmodel.face import paper

#: Over 10 s on a 2-core machine: the lower-bound CI run leaves it out (-m 'not slow').
pytestmark = pytest.mark.slow

FREE = {j: "free" for j in MODEL.joints}
MODEL_TOML = ROOT / "robots" / "flebot2.toml"


def test_energy_and_angular_momentum_are_conserved():
    r = sm.simulate_nonlinear(
        MODEL, 10.0, 1e-3,
        initial={"theta2": 0.3, "theta3": 0.8, "v2": 0.02, "w2": -0.03, "v3": 0.01, "w3": 0.04},
        initial_rates={"theta1": 1.0, "theta2": 0.5, "theta3": -0.5},
        modes=FREE, gravity_compensation=False, rtol=1e-12, atol=1e-14,
    )  # fmt: skip
    E = r.total_energy
    assert abs(r.energy[0, 2]) > 0.1 * abs(E[0])  # gravity matters in this run
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-8
    assert np.ptp(r.q[:, 1]) > 0.5  # a large motion, not a small oscillation
    Mf = MODEL.function("M_full")
    p = MODEL.Params().vector()
    Lz = np.array([(np.array(Mf(q, p)) @ qd)[0] for q, qd in zip(r.q[::50], r.qd[::50])])
    assert np.max(np.abs(Lz - Lz[0])) / abs(Lz[0]) < 1e-8


@pytest.mark.parametrize("config_deg", [(-10.0, 41.0), (63.0, -118.0)])
def test_linear_limit_free_frequencies(config_deg):
    par = MODEL.params(g=0.0)
    th = {"theta2": math.radians(config_deg[0]), "theta3": math.radians(config_deg[1])}
    small = {"w2": 1e-6, "w3": -2e-6, "v2": 1e-6, "v3": -1e-6}
    r = sm.simulate_nonlinear(
        MODEL, 2.0, 1e-3, params=par, initial={**th, **small}, modes=FREE,
        rtol=1e-12, atol=1e-18,
    )  # fmt: skip
    ref = ChainReference(MODEL_TOML, params={"g": 0.0})
    for block, coord in (("horizontal", "w3"), ("vertical", "v3")):
        w, _ = sm.matrix_pencil(r.coordinate(coord), 1e-3, 2)
        expected = ref.free_frequencies(th, block)  # independent of flexmodel
        assert np.max(np.abs(w - expected) / expected) < 1e-5, (block, w, expected)


def test_linear_limit_clamped_frequencies():
    par = MODEL.params(g=0.0)
    th = {"theta2": math.radians(-10), "theta3": math.radians(41)}
    kp = 3e7  # joint frequency sqrt(kp / I) ~ 1e4 rad/s: clamped to a few 1e-6
    M0 = np.array(MODEL.function("M_lin_full")(MODEL.theta(th), par.vector()))
    hold = {j: (kp, 2 * math.sqrt(kp * M0[i, i])) for i, j in enumerate(MODEL.joints)}
    r = sm.simulate_nonlinear(
        MODEL, 2.0, 1e-3, params=par,
        initial={**th, "w2": 1e-6, "w3": -2e-6, "v2": 1e-6, "v3": 1e-6},
        modes={j: "hold" for j in MODEL.joints}, hold=hold, rtol=1e-10, atol=1e-14,
        method="bdf",
    )  # fmt: skip
    ref = ChainReference(MODEL_TOML, params={"g": 0.0})
    for block, coord in (("horizontal", "w3"), ("vertical", "v3")):
        w, _ = sm.matrix_pencil(r.coordinate(coord), 1e-3, 2)
        expected = ref.clamped_frequencies(th, block)
        assert np.max(np.abs(w - expected) / expected) < 1e-5, (block, w, expected)


def test_equilibrium_at_the_gravity_deflection():
    th = {"theta2": math.radians(35), "theta3": math.radians(-70)}
    hold = {j: (1e4, 300.0) for j in MODEL.joints}
    r = sm.simulate_nonlinear(
        MODEL, 5.0, 1e-2, initial=th, gravity_deflection=True,
        modes={j: "hold" for j in MODEL.joints}, hold=hold, rtol=1e-12, atol=1e-15,
    )  # fmt: skip
    e = r.q[0, 3:]
    assert np.max(np.abs(e)) > 1e-4  # a real static deflection (v2, v3)
    assert np.max(np.abs(r.q - r.q[0])) < 1e-9


@pytest.mark.parametrize("point", ["A", "B"])
def test_nonlinear_matches_the_linear_closed_loop(point):
    par = MODEL.params(g=0.0)
    a, b = paper.POINTS[point]
    th = {"theta2": math.radians(a), "theta3": math.radians(b)}
    h = MODEL.subsystem("horizontal")
    lin = closedloop.step_response(h, th, par, law="lqr", step_deg=0.1, duration=3.0, dt=1e-3)
    gains = sm.fixed_gains(h, th, par, "lqr")
    r = sm.simulate_nonlinear(
        MODEL, 3.0, 1e-3, params=par, initial=th, law_subsystem="horizontal", gains=gains,
        reference={"theta1": math.radians(0.1)}, control_period=0, rtol=1e-12, atol=1e-15,
    )  # fmt: skip
    # measured (max |nonlinear - linear| / max |linear|): A 1.3e-8, 2.9e-7, 4.4e-7 and
    # B 3.6e-8, 1.8e-7, 1.9e-7 for theta1, w2, w3; README.md rounds the largest to 4e-7
    for c in ("theta1", "w2", "w3"):
        y_lin = lin.x[:, h.coordinates.index(c)]
        assert np.max(np.abs(r.coordinate(c) - y_lin)) < 5e-7 * np.max(np.abs(y_lin)), c


def test_matrix_pencil_on_a_known_signal():
    t = 1e-3 * np.arange(3000)
    y = 0.7 * np.exp(-0.3 * t) * np.cos(12.0 * t + 0.4) + 0.2 * np.exp(-1.0 * t) * np.sin(47.0 * t)
    w, z = sm.matrix_pencil(y, 1e-3, 2)
    wn = np.array([math.hypot(0.3, 12.0), math.hypot(1.0, 47.0)])
    assert np.allclose(w, wn, rtol=1e-9)
    assert np.allclose(z, [0.3 / wn[0], 1.0 / wn[1]], rtol=1e-7)


def test_minimum_jerk():
    mv = sm.MinimumJerk((0.0, 1.0), (2.0, -1.0), t0=0.5, T=2.0)
    th = mv(np.array([0.0, 0.5, 1.5, 2.5, 3.0]))
    assert np.allclose(th[:2], [[0.0, 1.0]] * 2) and np.allclose(th[-2:], [[2.0, -1.0]] * 2)
    assert np.allclose(th[2], [1.0, 0.0])  # the midpoint at the middle of the move


def test_bad_input():
    with pytest.raises(ConfigurationError, match="duration"):
        sm.simulate_nonlinear(MODEL, -1.0, 1e-3)
    with pytest.raises(ConfigurationError, match="not a coordinate"):
        sm.simulate_nonlinear(MODEL, 0.1, 1e-3, initial={"w9": 0.1})
    with pytest.raises(ConfigurationError, match="joint mode"):
        sm.simulate_nonlinear(MODEL, 0.1, 1e-3, modes={"theta1": "fly"})
    with pytest.raises(ConfigurationError, match="need gains"):
        sm.simulate_nonlinear(MODEL, 0.1, 1e-3, modes={"theta1": "law"})
