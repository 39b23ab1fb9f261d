"""Singular points and lines: Newton, continuation, verification, the paper's points."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import MODEL, random_params

from flexmodel.analysis import singular as sg
from flexmodel.analysis.lines import Line, distance_to_lines
from flexmodel.numerics.continuation import CurveSystem, trace_curve, wrap

DEG = np.pi / 180
H = MODEL.subsystem("horizontal")
V = MODEL.subsystem("vertical")


@pytest.fixture(scope="module")
def lines():
    return sg.singular_lines(H)


def test_point_a_near_a_mode_1_line_and_b_near_a_mode_2_line(lines):
    dA = distance_to_lines(lines, -10 * DEG, 41 * DEG, mode=1)
    dB = distance_to_lines(lines, 13 * DEG, 20 * DEG, mode=2)
    assert dA < 1 * DEG
    assert dB < 3 * DEG
    # and not near a line of the other mode
    assert distance_to_lines(lines, -10 * DEG, 41 * DEG, mode=2) > 10 * DEG
    assert distance_to_lines(lines, 13 * DEG, 20 * DEG, mode=1) > 10 * DEG


def test_lines_are_closed_fine_and_verified(lines):
    assert {ln.mode for ln in lines} == {1, 2}
    for ln in lines:
        assert ln.closed
        steps = np.hypot(np.diff(ln.a), np.diff(ln.b))
        assert steps.max() <= 0.25 * DEG
        for j in range(0, len(ln.a), 97):  # every point is verified independently
            sg.verify_point(H, ln.mode, (ln.a[j], ln.b[j]))


def test_flebot2_lines_are_graphs_over_theta3(lines):
    """Each line is theta2 = g(theta3) mod pi: it spans theta3 once, theta2 returns."""
    for ln in lines:
        span3 = ln.b.max() - ln.b.min()
        assert span3 == pytest.approx(2 * np.pi, abs=1e-9)
        assert np.all(np.diff(ln.b) > 0) or np.all(np.diff(ln.b) < 0)
    # on any cut theta3 = c, each mode has exactly two roots, pi apart in theta2
    p = MODEL.Params().vector()
    for c in np.linspace(-3, 3, 13):
        roots = sg.roots_on_cut(H, MODEL.plane(), 0, float(c), p, 721)
        for mode in (1, 2):
            r = sorted(x[0] for md, x in roots if md == mode)
            assert len(r) == 2, (c, roots)
            assert abs(abs(wrap(r[1] - r[0])) - np.pi) < 1e-9


def test_line_symmetries(lines):
    """(theta2, theta3) -> (-theta2, -theta3) and theta2 -> theta2 + pi map lines to lines."""
    for ln in lines:
        for j in range(0, len(ln.a), 211):
            a, b = ln.a[j], ln.b[j]
            # the images are singular points of the same mode (checked exactly) ...
            sg.verify_point(H, ln.mode, (-a, -b))
            sg.verify_point(H, ln.mode, (a + np.pi, b))
            # ... and lie on traced lines (to the chord error of the polyline)
            assert distance_to_lines(lines, -a, -b, ln.mode) < 1e-5
            assert distance_to_lines(lines, a + np.pi, b, ln.mode) < 1e-5


def test_pieces_are_wrapped_and_end_on_the_seams(lines):
    for ln in lines:
        pieces = ln.pieces()
        assert len(pieces) >= 2
        for a, b in pieces:
            assert np.all(a >= -np.pi - 1e-12) and np.all(a <= np.pi + 1e-12)
            assert np.all(b >= -np.pi - 1e-12) and np.all(b <= np.pi + 1e-12)
            assert np.hypot(np.diff(a), np.diff(b)).max() <= 0.25 * DEG
        ends = [(a[-1], b[-1]) for a, b in pieces[:-1]]
        for a, b in ends:
            assert min(abs(abs(a) - np.pi), abs(abs(b) - np.pi)) < 1e-12


def test_vertical_axis_configurations_lose_both_modes():
    for t2 in (0.0, np.pi):
        pts = sg.singular_points(H, t2)
        for t3 in (0.0, np.pi):
            modes = {p.mode for p in pts if abs(wrap(p.angle("theta3") - t3)) < 1e-9}
            assert modes == {1, 2}, (t2, t3, pts)
            assert all(p.on_vertical_axis for p in pts if abs(wrap(p.angle("theta3") - t3)) < 1e-9)


def test_roots_at_pi_are_reported_as_plus_pi():
    pts = sg.singular_points(H, 0.0)
    t3 = [p.angle("theta3") for p in pts]
    assert np.pi in t3 and -np.pi not in t3


def test_every_singular_point_is_verified_and_labelled(rng):
    par = random_params(rng)
    sub = H
    for t2 in rng.uniform(-np.pi, np.pi, 5):
        for pt in sg.singular_points(sub, t2, par):
            assert pt.ratio < sg.RATIO_TOL or pt.on_vertical_axis
            modes = sub.modes((pt.angle("theta2"), pt.angle("theta3")), par)
            w = modes.clamped_rad_s[pt.mode - 1]
            assert np.min(np.abs(modes.free_rad_s - w)) <= 1e-8 * w


def test_det_c2_changes_sign_at_every_root(rng):
    from flexmodel.analysis.controllability import sigma

    for t2 in rng.uniform(-np.pi, np.pi, 5):
        for pt in sg.singular_points(H, t2):
            if pt.on_vertical_axis:
                continue
            lo = sigma(H, (t2, pt.angle("theta3") - 1e-4))["det_C2"]
            hi = sigma(H, (t2, pt.angle("theta3") + 1e-4))["det_C2"]
            assert lo * hi < 0


def test_verify_point_rejects_a_regular_configuration():
    with pytest.raises(ValueError, match="sigma_min/sigma_max"):
        sg.verify_point(H, 1, (50 * DEG, -70 * DEG))


def test_vertical_subsystem_has_no_singular_set():
    assert sg.singular_points(V, 0.3) == []
    assert sg.singular_lines(V) == []
    ratio, _, _ = sg.min_ratio(V, n=361)
    assert ratio > 1e-2  # controllable everywhere (Section 4)


def test_lines_for_other_parameters_are_verified():
    par = MODEL.Params(GJ2=20.0, m3=0.5)
    lines = sg.singular_lines(H, par)
    assert {ln.mode for ln in lines} == {1, 2} and all(ln.closed for ln in lines)
    for ln in lines:
        for j in range(0, len(ln.a), 301):
            sg.verify_point(H, ln.mode, (ln.a[j], ln.b[j]), par)


# -- the tracer on synthetic curves -------------------------------------------


def _curve(F_of):
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 1)
    return CurveSystem(x, p, F_of(x, p))


def test_tracer_follows_a_closed_curve_with_turning_points_in_both_angles():
    r = 0.7
    # a circle in (theta2, theta3), plus a trivially coupled third unknown
    sys = _curve(lambda x, p: ca.vertcat(x[0] ** 2 + x[1] ** 2 - p[0] ** 2, x[2] - x[0] * x[1]))
    x0 = np.array([r, 0.0, 0.0])
    arr, closed = trace_curve(sys, x0, np.array([r]), np.radians(0.2), 100_000)
    assert closed
    np.testing.assert_allclose(np.hypot(arr[:, 0], arr[:, 1]), r, rtol=1e-10)
    np.testing.assert_allclose(arr[:, 2], arr[:, 0] * arr[:, 1], atol=1e-10)
    assert arr[:, 0].max() == pytest.approx(r, abs=1e-5)
    assert arr[:, 1].min() == pytest.approx(-r, abs=1e-5)
    length = np.hypot(np.diff(arr[:, 0]), np.diff(arr[:, 1])).sum()
    assert length == pytest.approx(2 * np.pi * r, rel=1e-4)


def test_tracer_closes_a_curve_that_winds_around_the_torus():
    # theta2 = 0.5 sin(theta3) + 2.9: crosses the theta2 seam at pi twice
    sys = _curve(lambda x, p: ca.vertcat(x[0] - 0.5 * ca.sin(x[1]) - p[0], x[2]))
    arr, closed = trace_curve(sys, np.array([2.9, 0.0, 0.0]), np.array([2.9]), 0.01, 100_000)
    assert closed
    assert abs(arr[-1, 1] - arr[0, 1]) == pytest.approx(2 * np.pi, abs=1e-9)
    line = Line(1, arr[:, 0], arr[:, 1], closed, ("theta2", "theta3"))
    pieces = line.pieces()
    assert len(pieces) >= 3  # split at the theta2 seam twice and at the theta3 seam


def test_root_sensitivity_matches_finite_differences():
    par = MODEL.Params()
    t2 = -10 * DEG
    pt = [p for p in sg.singular_points(H, t2) if p.mode == 1][0]
    sens = sg.root_sensitivity(H, 1, (t2, pt.angle("theta3")))
    assert sens["GJ3"] == 0 and sens["R1"] == 0  # no effect on the linear model
    for name in ("GJ2", "m3", "EI2", "l3", "Ia1"):
        h = 1e-6 * getattr(par, name)
        roots = []
        for sgn in (1, -1):
            q = par.with_values({name: getattr(par, name) + sgn * h})
            cand = [p.angle("theta3") for p in sg.singular_points(H, t2, q) if p.mode == 1]
            roots.append(min(cand, key=lambda x: abs(x - pt.angle("theta3"))))
        fd = (roots[0] - roots[1]) / (2 * h)
        assert sens[name] == pytest.approx(fd, rel=1e-5, abs=1e-9)


@pytest.mark.slow
def test_lines_traced_in_worker_processes_are_those_of_one_process():
    """``workers=2`` traces each mode in its own process (the model loaded anew there).

    The lines must be those of the serial trace point for point: the same seeds,
    the same compiled residuals, the same continuation (at non-default parameters,
    so that no cached result of the default set can stand in for either run).
    """
    from flexmodel.core.errors import ConfigurationError

    par = MODEL.Params().with_values({"m3": 0.31, "GJ2": 31.0})
    serial = sg.singular_lines(H, par, modes=(1, 2))
    sg.clear_cache()
    parallel = sg.singular_lines(H, par, modes=(1, 2), workers=2)
    assert [(ln.mode, ln.closed, ln.failure) for ln in parallel] == [
        (ln.mode, ln.closed, ln.failure) for ln in serial
    ]
    for a, b in zip(parallel, serial):
        np.testing.assert_array_equal(a.unknowns, b.unknowns)
    with pytest.raises(ConfigurationError, match="workers"):
        sg.singular_lines(H, par, modes=(1, 2), workers=0)
