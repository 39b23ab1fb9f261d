"""Estimation: the Kalman filter against SciPy, LQG's separation, the error covariance by
Monte Carlo, the blind mode near an observability line, LQG in the nonlinear model, and the
observer-fed single-link VSMFC."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from conftest import MODEL

from flexmodel import control as ctl
from flexmodel.core.sensors import output_matrices

DEG = math.pi / 180
H = MODEL.subsystem("horizontal")
NQ = len(H.coordinates)
N = 2 * NQ + H.n_joints
POINTS = {"A": (-10.0, 41.0), "B": (13.0, 20.0)}
SENSORS = ["coord:theta1", "rate:theta1", "strain:link2:y"]


def _config(a: float, b: float) -> np.ndarray:
    return MODEL.theta({"theta2": a * DEG, "theta3": b * DEG})


def _C(cfg: np.ndarray, sensors=SENSORS) -> np.ndarray:
    Cq, Cv, _ = output_matrices(H, sensors, cfg)
    return np.hstack([Cq, Cv, np.zeros((len(sensors), H.n_joints))])


def _encoder_C() -> np.ndarray:
    """Hub encoder and tachometer, built by hand on x = [q; q'; u]."""
    C = np.zeros((2, N))
    C[0, 0] = 1.0
    C[1, NQ] = 1.0
    return C


@pytest.mark.parametrize("point", ["A", "B"])
def test_kalman_gain_matches_scipy_filter_riccati(point):
    cfg = _config(*POINTS[point])
    A, _ = ctl.design_plant(H, cfg)
    C = _C(cfg)
    W = ctl.process_noise(H, cfg)
    V = ctl.measurement_psd([1e-4, 1e-3, 1e-2], 1e-3)
    kf = ctl.kalman(A, C, W, V)
    # the filter Riccati A S + S A^T - S C^T V^-1 C S + W = 0, by SciPy (the dual CARE)
    S = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)
    L = S @ C.T @ np.linalg.inv(V)
    assert np.abs(kf.L - L).max() <= 1e-8 * np.abs(L).max()
    assert np.abs(kf.S - S).max() <= 1e-8 * np.abs(S).max()
    resid = A @ kf.S + kf.S @ A.T - kf.S @ C.T @ np.linalg.solve(V, C @ kf.S) + W
    assert np.abs(resid).max() <= 1e-9 * np.abs(W).max() * 1e3
    assert np.all(kf.poles.real < 0)


def test_kalman_gain_matches_scipy_on_random_systems(rng):
    for _ in range(5):
        n, ny = 5, 2
        A = rng.normal(size=(n, n))
        C = rng.normal(size=(ny, n))
        G = rng.normal(size=(n, 2))
        W = G @ G.T + 1e-3 * np.eye(n)
        V = np.diag(rng.uniform(0.1, 2.0, ny))
        S = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)
        kf = ctl.kalman(A, C, W, V)
        assert np.allclose(kf.L, S @ C.T @ np.linalg.inv(V), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("point", ["A", "B"])
def test_lqg_poles_are_the_union_of_regulator_and_filter_poles(point):
    cfg = _config(*POINTS[point])
    A, B = ctl.design_plant(H, cfg)
    C = _C(cfg)
    D = np.zeros((C.shape[0], 1))
    w = ctl.default_weights(H)
    W = ctl.process_noise(H, cfg)
    V = ctl.measurement_psd([1e-4, 1e-3, 1e-2], 1e-3)
    res = ctl.lqg(A, B, C, D, w.Q, w.R, W, V)
    # the 2n loop assembled here on (x, x_hat): x' = A x - B K x_hat,
    # x_hat' = A x_hat - B K x_hat + L (C x - C x_hat)
    K = scipy.linalg.solve(w.R, B.T @ scipy.linalg.solve_continuous_are(A, B, w.Q, w.R))
    S = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)
    L = S @ C.T @ np.linalg.inv(V)
    top = np.hstack([A, -B @ K])
    bottom = np.hstack([L @ C, A - B @ K - L @ C])
    loop = np.linalg.eigvals(np.vstack([top, bottom]))
    union = np.concatenate([np.linalg.eigvals(A - B @ K), np.linalg.eigvals(A - L @ C)])
    for poles in (loop, res.poles):
        d = np.abs(np.sort_complex(poles)[:, None] - np.sort_complex(union)[None, :]).min(axis=1)
        assert np.all(d <= 1e-7 * np.maximum(1.0, np.abs(np.sort_complex(poles))))
    assert len(res.poles) == 2 * N


def test_error_covariance_against_lyapunov_and_monte_carlo():
    """A lightly damped oscillator and a rigid mode, position measured: S by Monte Carlo."""
    A = np.array([[0, 1, 0, 0], [-4.0, -0.2, 0, 0], [0, 0, 0, 1], [0, 0, 0, -0.5]])
    C = np.array([[1.0, 0, 1.0, 0], [0, 0, 1.0, 0]])
    G = np.array([[0, 0], [1.0, 0], [0, 0], [0, 1.0]])
    W = G @ np.diag([0.5, 0.2]) @ G.T
    V = np.diag([0.01, 0.02])
    kf = ctl.kalman(A, C, W, V)
    # the stationary error covariance of the observer, by SciPy's Lyapunov solver
    Ao = A - kf.L @ C
    S_lyap = scipy.linalg.solve_continuous_lyapunov(Ao, -(W + kf.L @ V @ kf.L.T))
    assert np.abs(kf.S - S_lyap).max() <= 1e-9 * np.abs(S_lyap).max()
    # Monte Carlo: 4000 runs of the sampled plant and filter (T = 2 ms), 8 s each
    T, runs, steps = 2e-3, 4000, 4000
    n = 4
    # the plant's exact discretisation with the noise covariance of Van Loan
    M = np.block([[-A, W], [np.zeros((n, n)), A.T]]) * T
    E = scipy.linalg.expm(M)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    Lq = np.linalg.cholesky((Qd + Qd.T) / 2 + 1e-18 * np.eye(n))
    F, _, Hh = ctl.discrete_filter(A, np.zeros((n, 1)), C, np.zeros((2, 1)), kf.L, T)
    rng = np.random.default_rng(7)
    x = np.zeros((runs, n))
    xh = np.zeros((runs, n))
    acc = np.zeros((n, n))
    count = 0
    sdv = np.sqrt(np.diag(V) / T)
    for k in range(steps):
        y = x @ C.T + sdv * rng.standard_normal((runs, 2))
        x = x @ Phi.T + rng.standard_normal((runs, n)) @ Lq.T
        xh = xh @ F.T + y @ Hh.T
        if k >= steps // 2 and k % 50 == 0:
            e = x - xh
            acc += e.T @ e / runs
            count += 1
    S_mc = acc / count
    # 4000 runs x 40 nearly independent samples: a few per cent of statistical error, and
    # the sampled filter (y held over T) differs from the continuous one by O(T |A - L C|)
    for i in range(n):
        assert S_mc[i, i] == pytest.approx(kf.S[i, i], rel=0.05)


def test_undetectable_sensors_are_refused():
    cfg = _config(*POINTS["A"])
    A, _ = ctl.design_plant(H, cfg)
    C = _C(cfg, ["coord:w2"])  # no joint angle: the rigid mode is not seen
    with pytest.raises(ctl.NotDetectableError, match="unobservable"):
        ctl.kalman(A, C, ctl.process_noise(H, cfg), np.eye(1) * 1e-8)


def test_blind_mode_error_variance_grows_as_its_observability_vanishes():
    C = _encoder_C()
    V = ctl.measurement_psd([1e-4, 1e-3], 1e-3)

    def mode1(th3):
        cfg = MODEL.theta({"theta2": -10 * DEG, "theta3": th3})
        A, _ = ctl.design_plant(H, cfg)
        lam, mu = ctl.modal_observability(A, C)
        lam1 = np.linalg.eigvals(A)
        # mode 1: the slower flexible pair
        i = np.argmin(np.abs(lam - lam1[np.argsort(np.abs(lam1))][2]))
        return cfg, A, float(mu[i])

    line = scipy.optimize.minimize_scalar(
        lambda t: mode1(t)[2], bounds=(39 * DEG, 43 * DEG), method="bounded",
        options={"xatol": 1e-10},
    ).x  # fmt: skip
    mus, var1, var2 = [], [], []
    for d in (1e-1, 1e-2, 1e-3, 1e-4):
        cfg, A, mu = mode1(line + d)
        kf = ctl.kalman(A, C, ctl.process_noise(H, cfg), V)
        v = ctl.mode_error_variance(kf.S, H, cfg)
        mus.append(mu)
        var1.append(v[0])
        var2.append(v[1])
    mus, var1 = np.array(mus), np.array(var1)
    assert np.all(np.diff(mus) < 0) and mus[-1] < 1e-5 * 100
    assert np.all(np.diff(var1) > 0)
    # the weakly observed oscillator: S ~ sqrt(q r) / |c|, so var * measure is constant
    slope = np.polyfit(np.log(mus), np.log(var1), 1)[0]
    assert slope == pytest.approx(-1.0, abs=0.02)
    # the other mode is seen: its variance does not move
    assert max(var2) / min(var2) < 1.02


def test_scheduled_filter_reproduces_the_gain_at_grid_nodes():
    """Plumbing: at a grid node the interpolated gain is the gain designed there."""
    a0, b0 = 13 * DEG, 20 * DEG
    V = ctl.measurement_psd([1e-4, 1e-3], 1e-3)

    def outputs(theta, A, B):
        return _encoder_C(), np.zeros((2, 1))

    box = ((a0, a0 + 1 * DEG), (b0, b0 + 1 * DEG))
    sched = ctl.scheduled_filter(H, box, outputs, V, step_deg=1.0)
    cfg = MODEL.plane().theta(a0, b0)
    A, _ = ctl.design_plant(H, cfg)
    L = ctl.kalman(A, _encoder_C(), ctl.process_noise(H, cfg), V).L
    assert np.allclose(sched.gain(cfg), L, rtol=1e-9, atol=1e-12 * np.abs(L).max())


def test_lqg_in_the_nonlinear_model_is_seeded_and_tracks():
    from flexmodel.dynamics.output_feedback import sensor_outputs, simulate_lqg

    outputs, sens = sensor_outputs(H, SENSORS)
    start = _config(*POINTS["B"])
    kw = dict(step=5 * DEG, seed=3)
    a = simulate_lqg(MODEL, 0.3, 2e-3, start, outputs, [s.noise_sd for s in sens], **kw)
    b = simulate_lqg(MODEL, 0.3, 2e-3, start, outputs, [s.noise_sd for s in sens], **kw)
    c = simulate_lqg(MODEL, 0.3, 2e-3, start, outputs, [s.noise_sd for s in sens], step=5 * DEG,
                     seed=4)  # fmt: skip
    assert np.array_equal(a.result.q, b.result.q)
    assert not np.array_equal(a.result.q, c.result.q)
    # the measured encoder is the true angle plus noise of the stated level
    noise = a.measured[:, 0] - a.state[:, 0]
    assert np.std(noise) == pytest.approx(sens[0].noise_sd, rel=0.15)
    # the estimate of the joint angle follows the truth to a few noise levels
    assert a.estimation_error_rms[0] < 10 * sens[0].noise_sd


def test_root_moment_of_the_single_link_against_euler_bernoulli():
    """The gauge row on the hub-locked first mode: EI w''(0) / w(L) = EI beta1^2 (beta1 L =
    1.8751), for a light payload; the 12-segment model to 1 %."""
    from flexmodel.vsmfc import link_plant
    from flexmodel.vsmfc.observer import sensor_matrix

    pl = link_plant("single_link", {"m_tip": 1e-7})
    # a clamped mode as a free-mode combination: q = [0; psi], eta = Phi^T M q
    psi = pl.clamped_shapes[:, 0]
    q = np.r_[0.0, psi]
    eta = pl.shapes.T @ pl.M @ q
    moment = float(sensor_matrix(pl)[1] @ eta)
    hub = float(sensor_matrix(pl)[0] @ eta)
    EI, L = pl.params.to_dict()["EI"], pl.length
    ratio = moment / psi[pl.tip_index - 1]
    assert hub == pytest.approx(0.0, abs=1e-12)
    assert ratio == pytest.approx(EI * 1.8751041**2 / L**2, rel=0.01)


def test_root_moment_of_a_static_tip_load_is_the_load_times_the_length():
    from flexmodel.vsmfc import link_plant
    from flexmodel.vsmfc.observer import sensor_matrix

    pl = link_plant("single_link")
    F = 0.7
    f = np.zeros(len(pl.coordinates) - 1)
    f[pl.tip_index - 1] = F
    w = np.linalg.solve(pl.K[1:, 1:], f)
    eta = np.linalg.solve(pl.shapes, np.r_[0.0, w])
    assert float(sensor_matrix(pl)[1] @ eta) == pytest.approx(F * pl.length, rel=1e-9)


def test_observer_fed_vsmfc_tracks_and_sees_the_truncated_modes():
    from flexmodel.vsmfc import design_vsmfc, link_plant, metrics, simulate_vsmfc
    from flexmodel.vsmfc.observer import design_observer, simulate_observed

    nom = link_plant("single_link")
    vs = design_vsmfc(nom, dt=5e-4)
    obs = design_observer(vs.reduced, nom, 5e-4)
    full = metrics(simulate_vsmfc(nom, vs, duration=1.5, dt=5e-4))
    sim, rec = simulate_observed(nom, vs, obs, seed=1, duration=1.5)
    m = metrics(sim)
    # tracking close to the full-state law's; the sensors' noise costs control activity
    assert m.max_tracking_error == pytest.approx(full.max_tracking_error, rel=0.05)
    assert m.u_total_variation > full.u_total_variation
    sp = rec.spillover()
    # the gauge sees the truncated modes (observation spillover), the encoder hardly
    assert sp["moment_ratio"] > 10 * sp["hub_ratio"] > 0
    # with every mode retained nothing is truncated: no observation spillover
    vs12 = design_vsmfc(nom, modes=12, dt=5e-5)
    obs12 = design_observer(vs12.reduced, nom, 5e-5)
    _, rec12 = simulate_observed(nom, vs12, obs12, seed=1, duration=0.01)
    assert np.abs(np.array(rec12.truncated_signal)).max() == 0.0


def _cli(capsys, *args):
    from flexmodel.face.cli import main

    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_simulate_lqg_json(capsys):
    import json

    code, out, _ = _cli(
        capsys, "simulate", "--law", "lqg", "--theta2", "13", "--theta3", "20",
        "--theta1-step", "5", "--sensor", "coord:theta1", "--sensor", "rate:theta1",
        "--sensor", "strain:link2:y", "--noise", "1e-4", "--noise", "1e-3", "--noise", "1e-2",
        "--seed", "2", "--duration", "0.2", "--dt", "5e-3", "--json",
    )  # fmt: skip
    assert code == 0
    d = json.loads(out)
    assert d["law"] == "lqg" and d["seed"] == 2 and d["noise_sd"] == [1e-4, 1e-3, 1e-2]
    assert len(d["t"]) == 41 and set(d["residual_lqg"]) == {"mode 1", "mode 2"}
    assert all(r < 0 for r in d["filter_poles"]["real"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--sensor", "coord:w2"], "do not detect"),
        (["--sensor", "coord:theta1", "--noise", "1", "--noise", "2"], "one per --sensor"),
        (["--sensor", "coord:theta1", "--noise", "-1"], "must be > 0"),
        ([], "needs at least one --sensor"),
        (["--sensor", "nonsense:x"], "nonsense"),
    ],
)
def test_cli_simulate_lqg_bad_input_exits_2(capsys, argv, message):
    code, _, err = _cli(capsys, "simulate", "--law", "lqg", "--duration", "0.1", "--dt", "5e-3",
                        "--theta2", "13", "--theta3", "20", *argv)  # fmt: skip
    assert code == 2 and err.count("\n") == 1 and message in err, err
