"""The singular values of the Krylov matrix C2 against a 450-digit SVD, and their error bounds.

C2 = [P, -SKP, (SK)^2 P, ...] is graded by columns (block k grows like
omega^(2k)): for a dozen modes its sigma_min/sigma_max is 1e-78 and for twenty
it is beyond double precision.  ``relative_sv(C, errors=True)`` claims a bound
on each value's relative error; the reference here is mpmath's SVD of the
same double-precision matrix at 450 digits (no LAPACK), so the test checks
the claim for the matrix as given: every value within its bound, and the
bound informative where the grading alone is the difficulty.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import mpmath
import numpy as np
import pytest

import flexmodel
from flexmodel.analysis import controllability as ct
from flexmodel.analysis import min_ratio, min_ratio_bounds
from flexmodel.core.errors import NumericalError
from flexmodel.face.cli import main

EPS = np.finfo(float).eps
ROOT = Path(__file__).resolve().parents[1]


def reference_sv(C: np.ndarray) -> np.ndarray:
    """Singular values of the double matrix C at 450 digits, descending."""
    with mpmath.workdps(450):
        s = mpmath.svd_r(mpmath.matrix(C.tolist()), compute_uv=False)
        return np.array(sorted((float(v) for v in s), reverse=True))


def graded_krylov(m: int, nj: int, spread: float, seed: int) -> np.ndarray:
    """C2 of a random undamped system (n = nj + m): free frequencies over ``spread`` decades.

    Built here from its definition: P = (M^-1)_21, S = (M^-1)_22, blocks (-S K)^k P.
    """
    rng = np.random.default_rng(seed)
    n = nj + m
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    M = Q @ np.diag(rng.uniform(0.5, 2.0, n)) @ Q.T
    W, _ = np.linalg.qr(rng.standard_normal((m, m)))
    K22 = W @ np.diag(np.logspace(0, spread, m)) @ W.T
    Minv = np.linalg.inv(M)
    P, S = Minv[nj:, :nj], Minv[nj:, nj:]
    blocks, cur = [], P
    for _ in range(m):
        blocks.append(cur)
        cur = -S @ K22 @ cur
    return np.hstack(blocks)


def check(C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sv, err = ct.relative_sv(C, errors=True)
    ref = reference_sv(C)
    actual = np.abs(sv / ref - 1)
    assert np.all(actual <= err), (actual, err)
    return sv, err, ref


@pytest.mark.parametrize(
    "name, configs",
    [
        ("flebot2", [{"theta2": 0.3, "theta3": 0.9}, {"theta2": -1.2, "theta3": 2.0}]),
        ("arm3", [{"theta2": 0.4, "theta3": -0.7, "theta4": 1.1}]),
        ("single_link", [{}]),
    ],
)
def test_model_matrices_within_their_bounds(name, configs):
    model = flexmodel.load_model(name)
    p = model.pvec(None)
    for sub_name in model.subsystem_names:
        sub = model.subsystem(sub_name)
        if sub.n_elastic == 0:
            continue
        C2 = ct.krylov_matrix(sub)
        for cfg in configs:
            theta = sub.theta({k: v for k, v in cfg.items() if k in model.joints})
            check(np.array(C2(theta, p)))


def test_single_link_ratio_of_twelve_modes_is_resolved():
    """1e-78 with a bound of 1e-2: the column grading does not spoil it (the kappa(B) bound)."""
    sub = flexmodel.load_model("single_link").subsystem("horizontal")
    C = np.array(ct.krylov_matrix(sub)(sub.theta({}), sub.model.pvec(None)))
    sv, err, ref = check(C)
    assert sub.n_elastic == 12
    assert ref[-1] / ref[0] < 1e-60
    assert err[-1] < 0.05 < EPS * ref[0] / ref[-1]  # the absolute bound alone says nothing


@pytest.mark.parametrize(
    "m, nj, spread", [(4, 1, 3), (8, 1, 4), (12, 1, 5), (20, 1, 6), (6, 2, 3), (10, 2, 4)]
)
def test_graded_krylov_within_its_bound(m, nj, spread):
    for seed in range(2):
        C = graded_krylov(m, nj, spread, seed)
        sv, err, ref = check(C)
        if (m, nj) == (4, 1):
            assert err.max() < 1e-9  # every value to 9 digits or more
        if (m, nj) == (8, 1):
            # a ratio of 1e-26 or less: digits where the absolute bound gives none
            assert err[-1] < 1 < EPS * ref[0] / ref[-1]
        if m == 20:
            # twenty modes over six decades: the smallest value has no digit, and says so
            assert err[-1] > 1


def test_unresolved_ratio_is_refused_not_printed(tmp_path):
    """A link of 24 segments: its Krylov ratio has no correct digit; min_ratio refuses it."""
    src = (ROOT / "robots" / "single_link.toml").read_text()
    assert src.count("segments = 12") == 1
    desc = tmp_path / "link24.toml"
    desc.write_text(src.replace("segments = 12", "segments = 24"))
    model = flexmodel.load_model(desc)
    sub = model.subsystem(model.subsystem_names[0])
    assert sub.n_elastic == 24
    r = min_ratio_bounds(sub)
    assert not r.resolved and r.lower == 0.0
    with pytest.raises(NumericalError, match="not resolved"):
        min_ratio(sub)
    # the CLI gives null and the error bound; the largest value is exact to rounding
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["modes", "--model", str(desc), "--json"]) == 0
    res = json.loads(buf.getvalue())
    assert res["sigma_ratio"] is None and res["sigma_ratio_error"] > 1
    assert math.isfinite(res["sigma_error"][0]) and res["sigma_error"][0] < 1e-10


def test_flebot2_ratio_is_printed_with_its_bound():
    """The grid minimum's bounds hold the 450-digit ratio of C2 at the minimiser."""
    sub = flexmodel.load_model("flebot2").subsystem("horizontal")
    r = min_ratio_bounds(sub, n=37)
    assert r.resolved and r.points == r.grid == 37 * 37
    theta = sub.model.plane().theta(np.array(r.a), np.array(r.b))
    ref = reference_sv(np.array(ct.krylov_matrix(sub)(theta, sub.model.pvec(None))))
    assert abs(ref[-1] / ref[0] - r.ratio) <= r.upper - r.ratio
    assert r.lower <= r.ratio <= r.upper


def test_map_of_many_modes_is_the_numbers_with_the_unresolved_left_out():
    """Beyond SX_SVD_MODES a sigma map is relative_sv's values, NaN where they have no digit.

    A plumbing test (the map against sigma_grid); the values' accuracy is the tests above.
    """
    from flexmodel.analysis import maps, sigma_grid

    model = flexmodel.load_model(ROOT / "tests" / "data" / "boom9.toml")
    sub = max((model.subsystem(n) for n in model.subsystem_names), key=lambda s: s.n_elastic)
    assert sub.n_elastic > maps.SX_SVD_MODES and len(sub.configuration) == 1
    t = np.linspace(0.2, 1.2, 5)
    for scaled in (False, True):
        key = "sigma_scaled" if scaled else "sigma"
        got = maps.sigma(sub, t, scaled=scaled)
        g = sigma_grid(sub, t)
        keep = g[key + "_error"] < 1 / 3
        assert np.array_equal(np.isnan(got), ~keep)
        assert np.array_equal(got[keep], g[key][keep])
        assert keep[:, 0].all()  # the largest value always has its digits
