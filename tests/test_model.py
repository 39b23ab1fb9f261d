"""The generated model against independent implementations.

* ``independent.mechanics_model``: M derived with sympy.physics.mechanics
  (LagrangesMethod), written without reading derive/ or generated/;
* ``independent.holzer``: a Holzer transfer-matrix frequency scan of the
  chain of massless beams and point masses (clamped and free joints);
* closed forms of cantilevers, and CasADi AD for the Christoffel vector.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import MODEL, random_configurations, random_params
from flexmodel.generated import flebot2 as gen
from independent import holzer, mechanics_model

from flexmodel import ConfigurationError

H = MODEL.subsystem("horizontal")
V = MODEL.subsystem("vertical")
SUBS = (H, V)
N_RANDOM = 25


def _cases(rng, n=N_RANDOM):
    configs = random_configurations(rng, n)
    return [(t2, t3, random_params(rng)) for t2, t3 in configs]


@pytest.mark.parametrize("sub", SUBS, ids=lambda s: s.name)
def test_mass_matrix_matches_mechanics_derivation(sub, rng):
    for t2, t3, par in _cases(rng):
        M = sub.matrices((t2, t3), par)["M"]
        ref = mechanics_model.mass_matrix(sub.name, t2, t3, par.to_dict())
        np.testing.assert_allclose(M, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_full_mass_matrix_and_gravity_match_mechanics_derivation(rng):
    M_full, g_full = gen.M_full(), gen.g_full()
    for t2, t3, par in _cases(rng):
        q = np.array([rng.uniform(-3, 3), t2, t3, 0, 0, 0, 0])
        M = np.array(M_full(q, par.vector()))
        ref = mechanics_model.full_mass_matrix(t2, t3, par.to_dict())
        np.testing.assert_allclose(M, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        g = np.array(g_full(q, par.vector())).ravel()
        gref = mechanics_model.gravity_generalized_forces(t2, t3, par.to_dict(), g=par.g)
        np.testing.assert_allclose(g, gref, rtol=1e-12, atol=1e-12 * np.abs(gref).max())


@pytest.mark.parametrize("sub", SUBS, ids=lambda s: s.name)
def test_frequencies_match_holzer_transfer_matrix_scan(sub, rng):
    for t2, t3, par in _cases(rng):
        modes = sub.modes((t2, t3), par)
        clamped = holzer.clamped_frequencies(sub.name, t2, t3, par.to_dict())
        free = holzer.free_frequencies(sub.name, t2, t3, par.to_dict())
        np.testing.assert_allclose(modes.clamped_rad_s, clamped, rtol=1e-8)
        np.testing.assert_allclose(modes.free_rad_s, free, rtol=1e-8)


def test_frequencies_at_table_1_defaults_match_holzer():
    # the paper's points A and B with the parameters of Table 1
    par = MODEL.Params()
    for t2, t3 in ((-10, 41), (13, 20)):
        for sub in SUBS:
            modes = sub.modes((np.radians(t2), np.radians(t3)))
            args = (sub.name, np.radians(t2), np.radians(t3), par.to_dict())
            np.testing.assert_allclose(
                modes.clamped_rad_s, holzer.clamped_frequencies(*args), rtol=1e-10
            )
            np.testing.assert_allclose(modes.free_rad_s, holzer.free_frequencies(*args), rtol=1e-10)


def test_cantilever_closed_forms():
    # straight arm: link 2 and 3 in line; single-mass limits of the compliance
    C = gen.compliance()
    par = MODEL.Params()
    l2, l3, EI2, EI3 = par.l2, par.l3, par.EI2, par.EI3
    Ce = np.array(C([0, 0.3, 0.0], par.vector()))  # order v2, w2, v3, w3
    # unit load at m2: deflection of a cantilever l2^3 / (3 EI2), both planes
    assert Ce[0, 0] == pytest.approx(l2**3 / (3 * EI2), rel=1e-14)
    assert Ce[1, 1] == pytest.approx(l2**3 / (3 * EI2), rel=1e-14)
    # unit load at m3 of a straight stepped cantilever
    w3 = l3**3 / (3 * EI3) + l2**3 / (3 * EI2) + l2**2 * l3 / EI2 + l2 * l3**2 / EI2
    assert Ce[3, 3] == pytest.approx(w3, rel=1e-14)
    # theta3 = 90 deg: an out-of-plane load at m3 twists link 2 (torsion l3^2 l2 / GJ2)
    Ce = np.array(C([0, 0.3, np.pi / 2], par.vector()))
    w3 = l3**3 / (3 * EI3) + l2**3 / (3 * EI2) + l3**2 * l2 / par.GJ2
    assert Ce[3, 3] == pytest.approx(w3, rel=1e-14)


def test_stiffness_is_inverse_compliance_and_ignores_gj3(rng):
    C, K = gen.compliance(), gen.K_full()
    for t2, t3, par in _cases(rng, 5):
        th = [0, t2, t3]
        K22 = np.array(K(th, par.vector()))[3:, 3:]
        np.testing.assert_allclose(K22 @ np.array(C(th, par.vector())), np.eye(4), atol=1e-11)
        other = par.with_values({"GJ3": par.GJ3 * 7, "R1": 3.0, "R3": 5.0})
        np.testing.assert_array_equal(
            np.array(K(th, other.vector())), np.array(K(th, par.vector()))
        )
        assert np.all(np.linalg.eigvalsh(K22) > 0)


def test_subsystems_decouple_at_rest(rng):
    """Eq. (5) splits into Eq. (15)-(16): coupling blocks vanish at e = 0."""
    M, K = gen.M_lin_full(), gen.K_full()
    hi, vi = (
        list(gen.METADATA["subsystems"]["horizontal"]["indices"]),
        list(gen.METADATA["subsystems"]["vertical"]["indices"]),
    )
    for t2, t3, par in _cases(rng, 10):
        th = [rng.uniform(-3, 3), t2, t3]
        for F in (M, K):
            mat = np.array(F(th, par.vector()))
            assert np.all(mat[np.ix_(hi, vi)] == 0)
        # the full M(q) couples them only through e
        q = np.array([th[0], t2, t3, 0.01, -0.02, 0.03, 0.01])
        Mq = np.array(gen.M_full()(q, par.vector()))
        assert np.abs(Mq[np.ix_(hi, vi)]).max() > 0
        q[3:] = 0
        Mq = np.array(gen.M_full()(q, par.vector()))
        assert np.all(Mq[np.ix_(hi, vi)] == 0)


def test_christoffel_vector_matches_automatic_differentiation(rng):
    """h = dM/dt qdot - 1/2 d(qdot^T M qdot)/dq, by CasADi AD of M_full."""
    q, qd, p = ca.SX.sym("q", 7), ca.SX.sym("qd", 7), ca.SX.sym("p", 18)
    M = gen.M_full()(q, p)
    Mqd = M @ qd
    h_ad = ca.jacobian(Mqd, q) @ qd - 0.5 * ca.gradient(ca.dot(qd, Mqd), q)
    f_ad = ca.Function("h_ad", [q, qd, p], [h_ad])
    h_gen = gen.h_full()
    for _ in range(10):
        par = random_params(rng)
        qv, qdv = rng.normal(size=7), rng.normal(size=7)
        qv[3:] *= 0.05
        a = np.array(h_gen(qv, qdv, par.vector())).ravel()
        b = np.array(f_ad(qv, qdv, par.vector())).ravel()
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-11 * np.abs(b).max())


def test_elastic_force_is_gradient_of_strain_energy(rng):
    q, p = ca.SX.sym("q", 7), ca.SX.sym("p", 18)
    K22 = gen.compliance()(q[:3], p)
    e = q[3:]
    U = 0.5 * ca.dot(e, ca.solve(K22, e))
    grad = ca.Function("g", [q, p], [ca.gradient(U, q)])
    f = gen.elastic_force_full()
    for _ in range(5):
        par = random_params(rng)
        qv = rng.normal(size=7)
        np.testing.assert_allclose(
            np.array(f(qv, par.vector())), np.array(grad(qv, par.vector())), rtol=1e-10, atol=1e-9
        )


@pytest.mark.parametrize("sub", SUBS, ids=lambda s: s.name)
def test_mirror_symmetry(sub, rng):
    for t2, t3, par in _cases(rng, 10):
        a, b = sub.modes((t2, t3), par), sub.modes((-t2, -t3), par)
        np.testing.assert_allclose(a.free_rad_s, b.free_rad_s, rtol=1e-13)
        np.testing.assert_allclose(a.clamped_rad_s, b.clamped_rad_s, rtol=1e-13)


def test_interlacing_of_horizontal_frequencies(rng):
    # one joint: c1 <= f1 <= c2 <= f2 (Cauchy interlacing of a rank-one update)
    for t2, t3, par in _cases(rng):
        m = H.modes((t2, t3), par)
        c, f = m.clamped_rad_s, m.free_rad_s
        tol = 1e-12 * f[-1]
        assert c[0] <= f[0] + tol and f[0] <= c[1] + tol and c[1] <= f[1] + tol


def test_state_space_is_eq_9(rng):
    for sub in SUBS:
        t2, t3, par = _cases(rng, 1)[0]
        mats = sub.matrices((t2, t3), par)
        Minv = np.linalg.inv(mats["M"])
        nj, m = sub.n_joints, sub.n_elastic
        S, P = Minv[nj:, nj:], Minv[nj:, :nj]
        A = np.block([[np.zeros((m, m)), -S @ mats["K22"]], [np.eye(m), np.zeros((m, m))]])
        np.testing.assert_allclose(mats["A"], A, rtol=1e-12, atol=1e-12 * np.abs(A).max())
        np.testing.assert_allclose(
            mats["B"], np.vstack([P, np.zeros((m, nj))]), rtol=1e-12, atol=1e-14
        )
        # free frequencies are the eigenvalues of A
        w = np.sort(np.abs(np.linalg.eigvals(mats["A"]).imag))[::2]
        np.testing.assert_allclose(w, sub.modes((t2, t3), par).free_rad_s, rtol=1e-10)


def test_modal_damping_ratio_of_clamped_modes(rng):
    zeta = 0.03
    for name in ("horizontal", "vertical"):
        sub = MODEL.subsystem(name, damping_ratio=zeta)
        t2, t3, par = _cases(rng, 1)[0]
        mats = sub.matrices((t2, t3), par)
        m = sub.n_elastic
        modes = sub.modes((t2, t3), par)
        phi = modes.clamped_shapes
        D22 = -np.linalg.solve(mats["S"], mats["A"][:m, :m])
        np.testing.assert_allclose(
            phi.T @ D22 @ phi, np.diag(2 * zeta * modes.clamped_rad_s), atol=1e-10
        )


def test_gravity_deflection_solves_eq_3(rng):
    for t2, t3, par in _cases(rng, 5):
        mats = V.matrices((t2, t3), par)
        g = mechanics_model.gravity_generalized_forces(t2, t3, par.to_dict(), g=par.g)
        g2 = g[[3, 5]]  # v2, v3
        np.testing.assert_allclose(mats["K22"] @ mats["e0"] + g2, 0, atol=1e-12 * np.abs(g2).max())
        np.testing.assert_array_equal(H.matrices((t2, t3), par)["e0"], 0)


def test_root_moments_of_a_tip_load(rng):
    """A static force F at m3 gives root moments l3 F (elbow) and its lever arm (shoulder)."""
    C = gen.compliance()
    for t2, t3, par in _cases(rng, 5):
        Ce = np.array(C([0, t2, t3], par.vector()))
        F = 2.0
        # out-of-plane load: generalised force on w3 only
        e = Ce[np.ix_([1, 3], [1, 3])] @ np.array([0.0, F])
        y = H.matrices((t2, t3), par)["Y"] @ e
        assert y[1] == pytest.approx(par.l3 * F, rel=1e-10)
        # lever of m3 about the bending axis of link 2 at the shoulder
        arm = par.l2 + par.l3 * np.cos(t3)
        assert y[0] == pytest.approx(arm * F, rel=1e-9, abs=1e-12)
        # in-plane force F n3 at m3: generalised forces (F n3.n2, F) on (v2, v3)
        e = Ce[np.ix_([0, 2], [0, 2])] @ np.array([F * np.cos(t3), F])
        y = V.matrices((t2, t3), par)["Y"] @ e
        assert y[1] == pytest.approx(par.l3 * F, rel=1e-10)
        assert y[0] == pytest.approx((par.l2 * np.cos(t3) + par.l3) * F, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, "x"])
def test_non_finite_angles_rejected(bad):
    with pytest.raises(ConfigurationError, match="theta2"):
        H.modes((bad, 0.1))
    with pytest.raises(ConfigurationError, match="theta3"):
        V.matrices((0.1, bad))


def test_unknown_subsystem_and_bad_damping():
    with pytest.raises(ConfigurationError, match="unknown subsystem"):
        MODEL.subsystem("lateral")
    with pytest.raises(ConfigurationError, match="damping_ratio"):
        MODEL.subsystem("horizontal", damping_ratio=-0.1)


def test_control_statespace_export():
    control = pytest.importorskip("control")
    sys = H.to_statespace((0.2, 0.7), output="moments")
    assert isinstance(sys, control.StateSpace)
    assert sys.nstates == 4 and sys.ninputs == 1 and sys.noutputs == 2
    torque = H.to_statespace((0.2, 0.7))
    assert torque.state_labels == ["dw2", "dw3", "w2", "w3"]
    assert torque.input_labels == ["tau_theta1"]


def test_design_plant_statespace_names_its_states():
    control = pytest.importorskip("control")
    from flexmodel.control.plant import design_plant, design_statespace

    sys = design_statespace(H, (0.2, 0.7))
    assert isinstance(sys, control.StateSpace)
    assert sys.state_labels == ["theta1", "w2", "w3", "dtheta1", "dw2", "dw3", "u_theta1"]
    assert sys.input_labels == ["v_theta1"] and sys.output_labels == sys.state_labels
    A, B = design_plant(H, (0.2, 0.7))
    assert np.array_equal(sys.A, A) and np.array_equal(sys.B, B)
    # the physics of the labels: theta1' is the state dtheta1; v drives the command u only
    assert sys.A[0, 3] == 1.0 and np.all(sys.B[:6] == 0) and sys.B[6, 0] == 1.0


def test_configuration_forms_agree(rng):
    """(theta2, theta3), {"theta2": .., "theta3": ..} and [theta1, theta2, theta3] agree."""
    for t2, t3, par in _cases(rng, 3):
        for sub in SUBS:
            ref = sub.matrices((t2, t3), par)
            for config in ({"theta2": t2, "theta3": t3}, [rng.uniform(-3, 3), t2, t3]):
                got = sub.matrices(config, par)
                for key in ("M", "K", "A", "B", "Y", "e0"):
                    np.testing.assert_array_equal(got[key], ref[key])


def test_a_subsystem_takes_the_values_of_its_own_configuration_angles():
    v = MODEL.subsystem("vertical")
    assert v.configuration == ("theta3",)
    a = v.modes((0.52,)).clamped_rad_s
    b = v.modes({"theta3": 0.52}).clamped_rad_s
    assert np.array_equal(a, b)
    # the model's own forms keep their meaning
    assert np.array_equal(v.theta((0.1, 0.52)), [0.0, 0.1, 0.52])


def test_modes_of_many_coordinates_do_not_build_the_symbolic_stiffness(monkeypatch):
    """Plumbing: for m > 2, modes, sigma and modal_coupling take K22 from the compliance.

    The K, Y and e0 Functions of a 12-segment link hold the symbolic inverse of its
    compliance; the numbers must not need them.  K22 in numbers inverts the compliance
    (K22 C22 = I to rounding times its condition number) and is the K Function's.
    """
    import importlib

    from flexmodel import Model, load_model
    from flexmodel.analysis import modal_coupling, sigma

    model = load_model("single_link")
    sub = model.subsystem("horizontal")
    K_function = np.array(sub.K(sub.theta({}), model.pvec(None)))[1:, 1:]
    fresh = Model(importlib.import_module("flexmodel.generated.single_link"), "shipped:single_link")

    def refused():
        raise AssertionError("built a Function with the symbolic inverse")

    for name in ("K_horizontal", "Y_horizontal", "e0_horizontal"):
        monkeypatch.setattr(fresh.module, name, refused)
    h = fresh.subsystem("horizontal")
    assert h.n_elastic == 12
    h.modes({})
    sigma(h, {})
    modal_coupling(h, {})
    blocks = h.linear_blocks({})
    C = np.array(h.compliance(h.theta({}), fresh.pvec(None)))
    # the residual of an inverse: rounding times the condition number (9e4 here)
    np.testing.assert_allclose(
        blocks["K22"] @ C, np.eye(12), atol=1e3 * 2.2e-16 * np.linalg.cond(C)
    )
    np.testing.assert_allclose(
        blocks["K22"], K_function, rtol=1e-9, atol=1e-9 * np.abs(K_function).max()
    )
