"""The fast paths of the maps against the general ones.

* the plane kernel's run variants (a joint constant over a run of
  configurations, as on the rows of a grid) give the per-call code's numbers
  bit for bit, whatever the layout of the angles;
* the compiled pole kernel (the Hamiltonian's stable eigenpairs by Rayleigh
  quotient iteration warm-started along the batch, QR where a warm start is
  refused, scores in C) gives the numpy path's poles to round-off, the same
  NaN pattern and the same mode labels, for every model size; its warm starts
  give the cold (QR) numbers, are refused where the poles change their
  structure, and the numbers do not depend on the number of threads;
* the vectorised mode assignment (:func:`flexmodel.control.assign_modes`) equals a plain loop.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import MODEL, random_params

from flexmodel import load_model
from flexmodel.analysis import maps
from flexmodel.analysis.controllability import sigma_values_function
from flexmodel.control import pole_maps
from flexmodel.control.assignment import assign_modes
from flexmodel.control.weights import default_weights
from flexmodel.core.errors import FlexmodelPerformanceWarning
from flexmodel.numerics import batch as compiled
from flexmodel.numerics import build
from flexmodel.numerics import pole_kernel as polekernel

H = MODEL.subsystem("horizontal")
PLANE = MODEL.plane()


def _bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x).view(np.uint64)


def _reference(sub, a, b, p, scaled=False):  # type: ignore[no-untyped-def]
    th = PLANE.theta(np.ravel(a), np.ravel(b))
    return compiled.batched(sigma_values_function(sub, scaled))(th, p)


def _layouts(rng):  # type: ignore[no-untyped-def]
    """Angle layouts: grids both ways, short and long runs, signed zeros in runs."""
    t = rng.uniform(-np.pi, np.pi, 23)
    s = rng.uniform(-np.pi, np.pi, 41)
    T2, T3 = np.meshgrid(t, s, indexing="xy")
    yield T2.ravel(), T3.ravel()
    T2, T3 = np.meshgrid(t, s, indexing="ij")
    yield T2.ravel(), T3.ravel()
    # runs of every length around the threshold, mixed with random angles
    lens = rng.integers(1, 40, 120)
    a = np.concatenate([np.full(k, v) for k, v in zip(lens, rng.uniform(-7, 7, lens.size))])
    b = rng.uniform(-7, 7, a.size)
    yield a, b
    yield b, a
    # +0.0 and -0.0 are different angles for the tables and the runs
    z = np.where(rng.random(3000) < 0.5, 0.0, -0.0)
    yield z, np.full(z.size, 0.7)
    yield np.full(z.size, -1.1), z
    # longer than one block of the kernel, both joints constant
    yield np.full(5000, 0.3), np.full(5000, -2.0)


@pytest.mark.parametrize("name", ["horizontal", "vertical"])
@pytest.mark.parametrize("scaled", [False, True])
def test_plane_kernel_runs_bit_for_bit(name, scaled, rng):
    sub = MODEL.subsystem(name)
    kern = compiled.plane_kernel(sigma_values_function(sub, scaled), PLANE.index)
    for a, b in _layouts(rng):
        p = random_params(rng).vector()
        ref = _reference(sub, a, b, p, scaled)
        for threads in (0, 1):
            got = kern([a, b], PLANE.base, p, threads=threads)
            np.testing.assert_array_equal(_bits(got), _bits(ref))


def test_sigma_on_broadcast_axes_equals_full_grid(rng):
    t = np.linspace(0.01, 3.1, 301)
    s = rng.uniform(-np.pi, np.pi, 57)
    par = random_params(rng)
    T2, T3 = np.meshgrid(t, s)
    full = maps.sigma(H, T2, T3, par)
    axes = maps.sigma(H, t[None, :], s[:, None], par)
    np.testing.assert_array_equal(_bits(axes), _bits(full))
    ref = _reference(H, T2, T3, H.model.pvec(par)).reshape(full.shape)
    np.testing.assert_array_equal(_bits(full), _bits(ref))


def test_plumbing_plane_kernel_without_compiler_is_the_generic_path(rng):
    """Plumbing: ``compile=False`` runs the generic batched path, bit for bit.

    The numbers of that path are checked independently elsewhere (against
    LAPACK's SVD of Gc over the torus, tests/test_controllability.py).
    """
    f = sigma_values_function(H)
    slow = compiled.plane_kernel(f, PLANE.index, compile=False)
    assert not slow.compiled
    a, b = rng.uniform(-np.pi, np.pi, (2, 300))
    p = random_params(rng).vector()
    np.testing.assert_array_equal(slow([a, b], PLANE.base, p), _reference(H, a, b, p))


def _close_poles(g1, g2, tol=1e-9):  # type: ignore[no-untyped-def]
    np.testing.assert_array_equal(g1["stabilizable"], g2["stabilizable"])
    for k in ("real", "imag", "zeta"):
        np.testing.assert_array_equal(np.isnan(g1[k]), np.isnan(g2[k]))
    ok = np.isfinite(g1["real"])
    z1 = g1["real"][ok] + 1j * g1["imag"][ok]
    z2 = g2["real"][ok] + 1j * g2["imag"][ok]
    # each mode's pole (so its label too) to round-off of its size
    assert np.max(np.abs(z1 - z2) / np.abs(z2)) < tol
    assert np.max(np.abs(g1["zeta"][ok] - g2["zeta"][ok])) < tol


def _grid_both(th, par):  # type: ignore[no-untyped-def]
    p, w = MODEL.pvec(par), default_weights(H)
    fast = pole_maps._modes_grid(H, th, p, w, compiled=True)
    slow = pole_maps._modes_grid(H, th, p, w, compiled=False)
    return fast, slow


@pytest.fixture
def pole_kernel():  # type: ignore[no-untyped-def]
    kern = pole_maps._modes_kernel(H)
    if kern is None:
        pytest.skip("no working C compiler")
    return kern


def _accepted(sub, th, p, w):  # type: ignore[no-untyped-def]
    """The fraction of configurations the compiled kernel answers itself (status 0)."""
    rows = pole_maps._plant_batch(sub).rows(th, p)
    status = pole_maps._modes_kernel(sub)(rows, w.Q, w.R)[3]
    return float(np.mean(status == 0))


@pytest.mark.usefixtures("pole_kernel")
def test_pole_kernel_equals_numpy_path_at_random_configurations(rng):
    for _ in range(3):
        par = random_params(rng)
        th = PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 400)))
        assert _accepted(H, th, MODEL.pvec(par), default_weights(H)) > 0.9
        fast, slow = _grid_both(th, par)
        _close_poles(fast, slow)


@pytest.mark.usefixtures("pole_kernel")
def test_pole_kernel_equals_numpy_path_on_a_grid_with_lines(rng):
    t = np.radians(np.arange(2.0, 180, 4.0))
    T2, T3 = np.meshgrid(t, t)
    th = PLANE.theta(T2.ravel(), T3.ravel())
    fast, slow = _grid_both(th, MODEL.Params().with_values({"GJ2": 30.0, "m3": 0.2}))
    _close_poles(fast, slow)
    # the lines, where the plant is not stabilisable, are NaN in both
    pts = [(-10 * np.pi / 180, 41 * np.pi / 180)]
    fast, slow = _grid_both(PLANE.theta(*np.array(pts).T), None)
    _close_poles(fast, slow)


def test_pole_kernel_raw_outputs(pole_kernel, rng):
    par = random_params(rng)
    th = PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 200)))
    w = default_weights(H)
    rows = pole_maps._plant_batch(H).rows(th, MODEL.pvec(par))
    poles, score, rho, status = pole_kernel(rows, w.Q, w.R)
    ok = status == 0
    assert ok.mean() > 0.9
    p2, s2, r2 = pole_maps._poles_scores(H, rows, w)
    np.testing.assert_allclose(np.sort_complex(poles[ok]), np.sort_complex(p2[ok]), rtol=1e-9)
    np.testing.assert_allclose(rho[ok], r2[ok], rtol=1e-8, atol=1e-14)
    assert np.all(poles[ok].real < 0)
    # scores: the same poles are -inf (the lower conjugates); the rest to round-off
    # (matched by the pole, the two orders of equal real parts may differ)
    for k in np.flatnonzero(ok)[:50]:
        for j in range(poles.shape[1]):
            i = np.argmin(np.abs(p2[k] - poles[k, j]))
            assert np.isfinite(score[k, :, j]).all() == np.isfinite(s2[k, :, i]).all()
            if np.isfinite(s2[k, :, i]).all():
                np.testing.assert_allclose(score[k, :, j], s2[k, :, i], rtol=1e-6, atol=1e-9)


def _same_poles(p1, p2, rtol):  # type: ignore[no-untyped-def]
    """Every pole of p1 (N, n) has one of p2 within rtol of its size, and back."""
    d = np.abs(p1[:, :, None] - p2[:, None, :])
    assert np.max(d.min(axis=2) / np.abs(p1)) < rtol
    assert np.max(d.min(axis=1) / np.abs(p2)) < rtol


def _kernel_rows(th, par=None):  # type: ignore[no-untyped-def]
    w = default_weights(H)
    return pole_maps._plant_batch(H).rows(th, MODEL.pvec(par)), w.Q, w.R


def test_pole_kernel_warm_starts_on_a_grid_give_the_cold_numbers(pole_kernel):
    # a 0.5-deg grid across singular lines: consecutive configurations are neighbours
    t2, t3 = np.radians(np.arange(-40, 20, 0.5)), np.radians(np.arange(10, 70, 0.5))
    T2, T3 = np.meshgrid(t2, t3, indexing="ij")
    rows, Q, R = _kernel_rows(PLANE.theta(T2.ravel(), T3.ravel()))
    N = len(rows)
    cw, cc = np.zeros(3, np.int64), np.zeros(3, np.int64)
    pw, sw, rw, stw = pole_kernel(rows, Q, R, warm=True, counts=cw)
    pc, sc, rc, stc = pole_kernel(rows, Q, R, warm=False, counts=cc)
    assert cw.sum() == (stw == 0).sum() and cc[1] == (stc == 0).sum()  # QR may fail at a few
    assert cw[0] > 0.9 * N  # the warm path is the one tested
    ok = (stw == 0) & (stc == 0)
    assert ok.mean() > 0.99
    _same_poles(pw[ok], pc[ok], 1e-10)
    np.testing.assert_array_equal(rw, rc)  # no eigenvalue problem in rho
    # the scores of each pole, matched by the pole
    for k in np.flatnonzero(ok)[::50]:
        for j in range(pw.shape[1]):
            i = np.argmin(np.abs(pc[k] - pw[k, j]))
            assert np.isfinite(sw[k, :, j]).all() == np.isfinite(sc[k, :, i]).all()
            if np.isfinite(sc[k, :, i]).all():
                np.testing.assert_allclose(sw[k, :, j], sc[k, :, i], rtol=1e-8, atol=1e-12)


def test_pole_kernel_numbers_do_not_depend_on_threads(pole_kernel, rng):
    th = PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 1500)))
    th[700:] = PLANE.theta(np.full(800, 0.4), np.linspace(-np.pi, np.pi, 800))
    rows, Q, R = _kernel_rows(th, random_params(rng))
    one = pole_kernel(rows, Q, R, threads=1)
    two = pole_kernel(rows, Q, R, threads=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)


def test_pole_kernel_refuses_warm_starts_across_a_change_of_pole_structure(pole_kernel, rng):
    # configurations with one real stable pole and with three, alternating: the
    # poles of one cannot be refined into the other's (a complex pair would
    # have to become two real poles), so every warm start must be refused
    th = PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 3000)))
    rows, Q, R = _kernel_rows(th)
    p, _, _, st = pole_kernel(rows, Q, R, warm=False)
    nreal = (p.imag == 0).sum(axis=1)
    one, three = np.flatnonzero((nreal == 1) & (st == 0)), np.flatnonzero((nreal == 3) & (st == 0))
    assert len(one) and len(three)
    alt = np.empty(600, dtype=int)
    alt[0::2], alt[1::2] = one[np.arange(300) % len(one)], three[np.arange(300) % len(three)]
    c = np.zeros(3, np.int64)
    pw, sw, rw, stw = pole_kernel(rows[alt], Q, R, warm=True, counts=c)
    assert c[0] == 0 and c[2] > 0
    np.testing.assert_array_equal(stw, 0)
    _same_poles(pw, p[alt], 1e-12)


@pytest.mark.parametrize(
    "robot, sub, vary, fix",
    [
        ("flebot2", "vertical", None, None),
        ("arm3", "horizontal", ("theta2", "theta3"), {"theta4": 0.4}),
        ("arm3", "vertical", ("theta3", "theta4"), {"theta2": -0.3}),
    ],
)
def test_pole_kernel_equals_numpy_path_for_other_sizes(robot, sub, vary, fix):  # type: ignore[no-untyped-def]
    model = load_model(robot)
    s = model.subsystem(sub)
    if pole_maps._modes_kernel(s) is None:
        pytest.skip("no working C compiler")
    plane = model.plane(vary, fix)
    t = np.radians(np.arange(-180, 180, 6.0))
    T2, T3 = np.meshgrid(t, t, indexing="ij")
    th = plane.theta(T2.ravel(), T3.ravel())
    p, w = model.pvec(None), default_weights(s)
    # the kernel's own answer, not the numpy path it hands refused points to
    assert _accepted(s, th, p, w) > 0.9
    _close_poles(
        pole_maps._modes_grid(s, th, p, w), pole_maps._modes_grid(s, th, p, w, compiled=False)
    )


def test_points_the_kernel_refuses_take_the_numpy_path(pole_kernel, monkeypatch, rng):
    class Refusing:
        def __call__(self, rows, Q, R, **kw):  # type: ignore[no-untyped-def]
            poles, score, rho, status = pole_kernel(rows, Q, R)
            status[::3] = 7
            poles[::3], score[::3], rho[::3] = np.nan, np.nan, np.nan
            return poles, score, rho, status

    th = PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 60)))
    par = random_params(rng)
    ref = pole_maps._modes_grid(H, th, MODEL.pvec(par), default_weights(H), compiled=False)
    monkeypatch.setattr(pole_maps, "_modes_kernel", lambda sub: Refusing())
    got = pole_maps._modes_grid(H, th, MODEL.pvec(par), default_weights(H), compiled=True)
    _close_poles(got, ref)
    for k in ("real", "imag", "zeta"):
        np.testing.assert_array_equal(got[k][::3], ref[k][::3])  # the numpy numbers


def test_pole_kernel_refuses_rows_or_weights_of_the_wrong_shape(pole_kernel, rng):
    rows, Q, R = _kernel_rows(PLANE.theta(*rng.uniform(-np.pi, np.pi, (2, 4))))
    with pytest.raises(ValueError, match="rows must be"):
        pole_kernel(rows[:, :20], Q, R)
    with pytest.raises(ValueError, match="Q must be"):
        pole_kernel(rows, Q[:3, :3], R)


def test_no_compiler_no_pole_kernel(monkeypatch):
    monkeypatch.setattr(polekernel, "compiler_available", lambda: None)
    monkeypatch.setattr(build, "_WARNED", set())  # the warning is given once per process
    with pytest.warns(FlexmodelPerformanceWarning, match=r"pole kernel could not .* numpy path"):
        assert polekernel.modes_kernel(7, 3, 1, 2) is None


def test_no_compiler_warns_once_per_kernel_and_gives_the_same_numbers(monkeypatch, rng):
    f = sigma_values_function(H)
    a, b = rng.uniform(-np.pi, np.pi, (2, 300))
    p = random_params(rng).vector()
    ref = _reference(H, a, b, p)
    monkeypatch.setenv("FLEXMODEL_NO_COMPILER", "1")
    monkeypatch.setattr(build, "_WARNED", set())
    with pytest.warns(FlexmodelPerformanceWarning) as rec:
        plane = compiled.plane_kernel(f, PLANE.index)
        rows = compiled.batched(f)
        compiled.batched(f)  # the same kind again: no second warning
    msgs = [str(w.message) for w in rec if w.category is FlexmodelPerformanceWarning]
    assert len(msgs) == 2
    assert "plane kernel could not be compiled (FLEXMODEL_NO_COMPILER is set)" in msgs[0]
    assert "batched evaluator could not be compiled" in msgs[1] and "CasADi's map" in msgs[1]
    assert not plane.compiled and not rows.compiled
    np.testing.assert_array_equal(_bits(plane([a, b], PLANE.base, p)), _bits(ref))
    np.testing.assert_array_equal(_bits(rows(PLANE.theta(a, b), p)), _bits(ref))


def _assign_modes_loop(poles, score):
    """The mode assignment written plainly, point by point (the reference).

    Vibration poles: the m with the largest total score; modes to poles by
    the permutation of largest summed score fractions; an overdamped mode
    takes the slower real pole among those scoring at least half as much for
    it and not taken by another mode.
    """
    N, m, n = score.shape
    real, imag = np.empty((N, m)), np.empty((N, m))
    for k in range(N):
        s = np.where(np.isfinite(score[k]), score[k], 0.0)
        total = np.where(np.isfinite(score[k, 0]), s.sum(axis=0), -np.inf)
        top = list(np.argsort(-total)[:m])
        frac = s / np.maximum(s.sum(axis=0, keepdims=True), 1e-300)
        best, pick = -np.inf, None
        for perm in itertools.permutations(range(m)):
            tot = sum(frac[i, top[perm[i]]] for i in range(m))
            if tot > best:
                best, pick = tot, [top[perm[i]] for i in range(m)]
        for i in range(m):
            z = poles[k, pick[i]]
            if abs(z.imag) <= 1e-9 * abs(z):
                cand = [
                    j for j in range(n)
                    if j not in set(pick) - {pick[i]}
                    and abs(poles[k, j].imag) <= 1e-9 * abs(poles[k, j])
                    and s[i, j] >= 0.5 * s[i, pick[i]]
                ]  # fmt: skip
                real[k, i], imag[k, i] = max(poles[k, j].real for j in cand), 0.0
            else:
                real[k, i], imag[k, i] = z.real, abs(z.imag)
    return {"real": real, "imag": imag}


def test_vectorised_assignment_equals_a_plain_loop(rng):
    t = np.radians(np.arange(1.0, 180, 3.0))
    T2, T3 = np.meshgrid(t, t)
    th = PLANE.theta(T2.ravel(), T3.ravel())
    rows = pole_maps._plant_batch(H).rows(th, MODEL.pvec(random_params(rng)))
    poles, score, _ = pole_maps._poles_scores(H, rows, default_weights(H))
    ref, got = _assign_modes_loop(poles, score), assign_modes(poles, score)
    assert np.any(ref["imag"] == 0)  # overdamped modes are exercised
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k])
    # synthetic: real poles, ties and -inf scores, 3 modes
    N, m, n = 400, 3, 8
    pr = -rng.uniform(0.1, 10, (N, n))
    pi = np.where(rng.random((N, n)) < 0.5, 0.0, rng.uniform(0, 20, (N, n)))
    P = pr + 1j * pi
    S = rng.choice([0.0, 0.1, 0.2, 0.5], (N, m, n))
    S[rng.random((N, m, n)) < 0.1] = -np.inf
    ref, got = _assign_modes_loop(P, S), assign_modes(P, S)
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k])


@pytest.mark.slow
def test_bench_runs_without_python_control(monkeypatch):
    """`flexmodel bench` needs no python-control: its naive baselines are numpy and scipy."""
    import sys
    import time

    from flexmodel.face import bench

    monkeypatch.setitem(sys.modules, "control", None)  # import control -> ImportError
    t0 = time.perf_counter()
    res = bench.run(repeats=1, quick=True)
    elapsed = time.perf_counter() - t0
    for key in ("sigma_horizontal", "sigma_vertical", "poles_lqr"):
        r = res[key]
        # configurations per second of timed runs inside this call: each run's time
        # (count / rate) lies within the call's wall time, and the ratio is theirs
        assert 0 < r["configurations"] / r["library_configs_per_s"] <= elapsed
        assert 0 < r["naive_subset"] / r["naive_configs_per_s"] <= elapsed
        assert r["ratio"] == pytest.approx(r["library_configs_per_s"] / r["naive_configs_per_s"])
    # the naive and the library results agree (the benchmark compares the same numbers)
    assert res["sigma_horizontal"]["max_diff_rel_sigma_max"] < 1e-12
    assert res["poles_lqr"]["max_diff_rel"] < 1e-8
