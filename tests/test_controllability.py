"""Gc of Eq. (11), its singular values in SX, and the per-mode measures."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import MODEL, random_configurations, random_params

import flexmodel
from flexmodel.analysis import controllability as ctl

NAMES = ("horizontal", "vertical")
H = MODEL.subsystem("horizontal")


def _control():
    """python-control, for the tests that compare with control.ctrb."""
    return pytest.importorskip("control")


def _torus_grid(n=37):
    t = np.linspace(-np.pi, np.pi, n)  # includes 0, +-pi: the vertical-axis points
    return [(a, b) for a in t for b in t]


@pytest.mark.parametrize("name", NAMES)
def test_gc_equals_control_ctrb(name, rng):
    control = _control()
    sub = MODEL.subsystem(name)
    Gc = ctl.controllability_matrix(sub)
    for t2, t3 in random_configurations(rng, 10):
        par = random_params(rng)
        mats = sub.matrices((t2, t3), par)
        ref = control.ctrb(mats["A"], mats["B"])
        val = np.array(Gc([0, t2, t3], par.vector()))
        np.testing.assert_allclose(val, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("name", NAMES)
def test_gc_is_a_column_permutation_of_blockdiag_c2(name, rng):
    sub = MODEL.subsystem(name)
    m, nj = sub.n_elastic, sub.n_joints
    for t2, t3 in random_configurations(rng, 5):
        p = random_params(rng).vector()
        Gc = np.array(ctl.controllability_matrix(sub)([0, t2, t3], p))
        C2 = np.array(ctl.krylov_matrix(sub)([0, t2, t3], p))
        for k in range(m):
            blk = C2[:, k * nj : (k + 1) * nj]
            np.testing.assert_array_equal(Gc[:m, 2 * k * nj : (2 * k + 1) * nj], blk)
            np.testing.assert_array_equal(Gc[m:, (2 * k + 1) * nj : (2 * k + 2) * nj], blk)
            assert not Gc[m:, 2 * k * nj : (2 * k + 1) * nj].any()
            assert not Gc[:m, (2 * k + 1) * nj : (2 * k + 2) * nj].any()


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_sigma_matches_lapack_over_the_torus(name, rng):
    """SX singular values vs LAPACK SVD of the full Gc: 1e-10 relative to sigma_max."""
    control = _control()
    sub = MODEL.subsystem(name)
    params = [MODEL.Params(), random_params(rng), random_params(rng)]
    for par in params:
        worst = 0.0
        for t2, t3 in _torus_grid():
            mats = sub.matrices((t2, t3), par)
            ref = np.linalg.svd(control.ctrb(mats["A"], mats["B"]), compute_uv=False)
            got = ctl.sigma(sub, (t2, t3), par)["sigma"]
            if ref[0] == 0:
                assert np.all(got == 0)
                continue
            worst = max(worst, np.abs(got - ref[: len(got)]).max() / ref[0])
        assert worst < 1e-10, worst


def test_sigma_min_keeps_its_digits_near_a_line():
    """Near a singular line sigma_min/sigma_max ~ 1e-9: eig(C^T C) would lose it."""
    from flexmodel.analysis.singular import singular_points

    control = _control()
    pt = [p for p in singular_points(H, np.radians(-10)) if p.mode == 1][0]
    t3 = pt.angle("theta3") + 1e-6
    mats = H.matrices((np.radians(-10), t3))
    G = control.ctrb(mats["A"], mats["B"])
    ref = np.linalg.svd(G, compute_uv=False)
    got = ctl.sigma(H, (np.radians(-10), t3))["sigma"]
    assert ref[-1] / ref[0] < 1e-8
    np.testing.assert_allclose(got[-1], ref[-1], rtol=1e-5)  # relative, on the small value


def test_sigma_grid_is_the_pointwise_function(rng):
    T2 = rng.uniform(-np.pi, np.pi, (4, 5))
    T3 = rng.uniform(-np.pi, np.pi, (4, 5))
    par = random_params(rng)
    g = ctl.sigma_grid(H, T2, T3, par)
    assert g["sigma"].shape == (4, 5, 4) and g["ratio"].shape == (4, 5)
    for idx in np.ndindex(T2.shape):
        one = ctl.sigma(H, (T2[idx], T3[idx]), par)
        np.testing.assert_allclose(g["sigma"][idx], one["sigma"], rtol=1e-14)
        assert g["ratio_scaled"][idx] == pytest.approx(one["ratio_scaled"], rel=1e-14)


def test_arm_on_vertical_axis_gives_b_zero_and_undefined_ratio():
    out = ctl.sigma(H, (0.0, 0.0))
    assert np.all(out["sigma"] == 0)
    assert np.isnan(out["ratio"]) and out["det_C2"] == 0


def test_det_c2_is_det_of_krylov_matrix_and_vertical_has_none(rng):
    for t2, t3 in random_configurations(rng, 5):
        C2 = np.array(ctl.krylov_matrix(H)([0, t2, t3], MODEL.Params().vector()))
        assert ctl.sigma(H, (t2, t3))["det_C2"] == pytest.approx(np.linalg.det(C2), rel=1e-10)
    assert np.isnan(ctl.sigma(MODEL.subsystem("vertical"), (0.3, 0.4))["det_C2"])


def test_scaled_sigma_is_time_scaling(rng):
    """sigma_scaled = sigma(Gc) of Eq. (9) in the time tau = omega_ref t, state [de/dtau; e]."""
    control = _control()
    sub = H
    for t2, t3 in random_configurations(rng, 5):
        out = ctl.sigma(sub, (t2, t3))
        w = out["omega_ref"]
        mats = sub.matrices((t2, t3))
        free = sub.modes((t2, t3)).free_rad_s
        assert w == pytest.approx(np.sqrt(np.mean(free**2)), rel=1e-12)
        m = sub.n_elastic
        A = mats["A"].copy()
        A[:m, m:] /= w**2  # d2e/dtau2 = (-SK e + P u) / w^2
        B = mats["B"] / w**2
        G = control.ctrb(A, B) * w**2  # without the common factor 1/w^2
        ref = np.linalg.svd(G, compute_uv=False)
        np.testing.assert_allclose(out["sigma_scaled"], ref, rtol=1e-9, atol=1e-12 * ref[0])


def test_sigma_function_is_differentiable():
    f = ctl.sigma_function(H)
    theta, p = ca.SX.sym("theta", 3), ca.SX.sym("p", 18)
    smin = f(theta, p)[0][3]
    J = ca.Function("J", [theta, p], [ca.jacobian(smin, theta)])
    th = np.array([0.0, 0.4, 0.9])
    pv = MODEL.Params().vector()
    h = 1e-6
    fd = (float(f(th + [0, 0, h], pv)[0][3]) - float(f(th - [0, 0, h], pv)[0][3])) / (2 * h)
    assert float(np.array(J(th, pv))[0, 2]) == pytest.approx(fd, rel=1e-6)


def test_modal_participation_is_a_fraction_and_vanishes_on_lines(rng):
    from flexmodel.analysis.singular import singular_points

    for t2, t3 in random_configurations(rng, 10):
        rho = ctl.modal_coupling(H, (t2, t3))["participation"]
        assert np.all(rho >= 0) and np.all(rho < 1)
    for pt in singular_points(H, 0.7):
        rho = ctl.modal_coupling(H, (pt.angle("theta2"), pt.angle("theta3")))["participation"]
        assert rho[pt.mode - 1] < 1e-20
        assert rho[2 - pt.mode] > 1e-6 or pt.on_vertical_axis


@pytest.mark.parametrize("shape", [(3, 3), (3, 6), (4, 8), (5, 5)])
def test_jacobi_singular_values_for_any_m(shape, rng):
    m, k = shape
    X = ca.SX.sym("X", m, k)
    f = ca.Function("sv", [X], [ctl.jacobi_singular_values(X)])
    for scale in (1.0, 1e-6):
        A = rng.normal(size=shape)
        # a matrix with a tiny singular value: small ones keep their digits
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        s[-1] *= scale
        A = (U * s) @ Vt
        got = np.array(f(A)).ravel()
        ref = np.linalg.svd(A, compute_uv=False)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * ref[0])
    np.testing.assert_array_equal(np.array(f(np.zeros(shape))).ravel(), 0)


@pytest.mark.parametrize("shape", [(3, 3), (3, 6), (4, 8), (5, 5), (12, 12), (21, 42)])
def test_numeric_jacobi_against_lapack(shape, rng):
    """The numeric one-sided Jacobi (round-robin, to convergence) against LAPACK's SVD."""
    for scale in (1.0, 1e-6):
        A = rng.normal(size=shape)
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        s[-1] *= scale
        A = (U * s) @ Vt
        got, sweeps = ctl.jacobi_sv(A)
        ref = np.linalg.svd(A, compute_uv=False)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * ref[0])
        assert sweeps < ctl.JACOBI_MAX_SWEEPS
    np.testing.assert_array_equal(ctl.jacobi_sv(np.zeros(shape))[0], 0)


def test_numeric_jacobi_batch_is_the_matrices_one_by_one(rng):
    A = rng.normal(size=(2, 3, 5, 7))
    got, _ = ctl.jacobi_sv(A)
    assert got.shape == (2, 3, 5)
    for i in range(2):
        for j in range(3):
            np.testing.assert_allclose(
                got[i, j], np.linalg.svd(A[i, j], compute_uv=False), rtol=1e-12
            )


def test_numeric_sigma_is_the_symbolic_function_arm3(rng):
    """Plumbing test: for m > 2 sigma() forms C2 in numbers; the SX Function gives the same."""
    m = flexmodel.load_model("arm3")
    h = m.subsystem("horizontal")
    f = ctl.sigma_function(h)
    keys = ["sigma", "ratio", "sigma_scaled", "ratio_scaled", "omega_ref", "det_C2"]
    for _ in range(5):
        theta = rng.uniform(-np.pi, np.pi, len(m.joints))
        got = ctl.sigma(h, theta)
        ref = f(theta, m.pvec(None))
        # entries of C2 known to rounding: each singular value to eps * sigma_max, det C2
        # to cond(C2) * eps (C2 of arm3: cond up to ~1e7)
        for k, r in zip(keys, ref):
            r = np.array(r).ravel().squeeze()
            if k.startswith("sigma"):
                np.testing.assert_allclose(got[k], r, rtol=1e-12, atol=1e-13 * r[0])
            elif k.startswith("ratio"):
                np.testing.assert_allclose(got[k], r, rtol=1e-12, atol=1e-13)
            else:
                np.testing.assert_allclose(got[k], r, rtol=1e-12 if k == "omega_ref" else 1e-8)
    T = rng.uniform(-np.pi, np.pi, (3, 2))
    g = ctl.sigma_grid(h, T[:, 0], T[:, 1], plane=m.plane(("theta2", "theta3"), {"theta4": 0.3}))
    for i in range(3):
        one = ctl.sigma(h, {"theta2": T[i, 0], "theta3": T[i, 1], "theta4": 0.3})
        np.testing.assert_allclose(g["sigma_scaled"][i], one["sigma_scaled"], rtol=1e-12)


def test_sigma_function_is_kept_on_disk(tmp_path, monkeypatch):
    """Plumbing test: the second build of a saved Function loads the file; a bad file is rebuilt."""
    from flexmodel.numerics.build import saved_function

    monkeypatch.setenv("FLEXMODEL_CACHE", str(tmp_path))
    x = ca.SX.sym("x")
    calls = []

    def build():
        calls.append(1)
        return ca.Function("twice", [x], [2 * x])

    assert float(saved_function("twice", "k1", build)(3)) == 6
    assert float(saved_function("twice", "k1", build)(4)) == 8
    assert len(calls) == 1
    (file,) = (tmp_path / "functions").glob("twice-*.casadi")
    file.write_text("garbage")
    assert float(saved_function("twice", "k1", build)(5)) == 10
    assert len(calls) == 2
    saved_function("twice", "k2", build)
    assert len(calls) == 3


def test_relative_sv_and_numeric_jacobi_agree_on_a_graded_krylov_matrix(rng):
    """Two SVDs (LAPACK dgejsv, the numpy Jacobi) on C2 of a 12-mode chain, within the bound.

    Its singular values span 78 decades, far beyond LAPACK's gesdd (which is
    accurate only to eps * sigma_max): the two Jacobi SVDs agree within the
    bound :func:`relative_sv` states (their distance from a 450-digit SVD is
    tests/test_controllability_accuracy.py's).
    """
    m = flexmodel.load_model("single_link")
    h = m.subsystem("horizontal")
    th, p = h.arguments({}, None)
    C = np.array(ctl.krylov_matrix(h)(th, p))
    a, sweeps = ctl.jacobi_sv(C)
    b, err = ctl.relative_sv(C, errors=True)
    assert a[0] / a[-1] > 1e70
    assert np.all(np.abs(a / b - 1) <= err) and err.max() < 0.05
    assert sweeps > 10  # more than the fixed count of the SX SVD
    gesdd = np.linalg.svd(C, compute_uv=False)
    assert abs(gesdd[-1] - b[-1]) > 1e-3 * b[-1]  # the plain SVD has lost the small value
