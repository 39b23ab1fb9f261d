"""The specified-insensitivity problem: frequency sampling with IPOPT, checked and refined.

Shared by the single-mode (:mod:`flexmodel.shaping.specified_insensitivity`)
and the multi-mode (:mod:`flexmodel.shaping.multimode`) SI designs:
:func:`si_optimise` minimises the duration ``t_N`` over amplitudes ``A_i >= 0``
(sum 1) and ordered times with ``V <= vtol (1 - 1e-5)`` on a grid of every band
(``casadi.nlpsol``, IPOPT), checks ``V <= vtol (1 + HUMP_RTOL)`` on a ten-times
denser grid (local maxima refined by a bounded maximisation) and, where the
check fails, exchanges grid points for the violating maxima and solves again;
:func:`si_final_check` makes the same check of a finished shaper.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from flexmodel.core.errors import NumericalError
from flexmodel.shaping.quantities import DEFAULT_VTOL
from flexmodel.shaping.residual import HUMP_RTOL, impulse_vibration
from flexmodel.shaping.shaper import Shaper, make_shaper

__all__ = ["si_optimise", "si_final_check"]

_SI_GRID = 40  # least constraint points per band of an SI design (the check uses 10x as many)
_SI_GRID_MAX = 200  # most constraint points per band
_SI_PHASE_STEP = 0.3  # largest phase step t_N dw [rad] between neighbouring constraint points
_SI_MARGIN = 1e-5  # SI constraint level on the grid: V <= vtol (1 - _SI_MARGIN)
_SI_ROUNDS = 14  # refinement rounds before the dense check is declared failed
_IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@lru_cache(maxsize=64)
def _si_solver(n: int, N: int, max_iter: int = 150, warm: bool = False) -> ca.Function:
    """IPOPT problem: min t_N s.t. sum A = 1, V(w_j, z_j)^2 <= Vtol^2 (j = 1..N), A >= 0.

    Variables ``[A_1..A_n, t_2..t_n]`` with the linear constraints ``t_(i+1) - t_i >= 0``
    (``t_1 = 0``; times rather than gaps as variables keep the Hessian sparse);
    parameters ``[Vtol, w_1..w_N, z_1..z_N]`` (frequencies normalised by a reference
    frequency, damping per point).  Constraint vector ``[sum A - 1, t_(i+1) - t_i,
    V_j^2 / Vtol^2]``.  ``warm``: options for a warm start from a primal-dual point.
    """
    A = ca.SX.sym("A", n)
    tt = ca.SX.sym("t", n - 1)
    p = ca.SX.sym("p", 1 + 2 * N)
    vt = p[0]
    w = p[1 : N + 1]
    z = p[N + 1 :]
    t = ca.vertcat(0, tt)
    wd = w * ca.sqrt(1 - z**2)
    C = ca.SX.zeros(N)
    S = ca.SX.zeros(N)
    for i in range(n):
        e = A[i] * ca.exp(-z * w * (t[n - 1] - t[i]))
        C += e * ca.cos(wd * t[i])
        S += e * ca.sin(wd * t[i])
    g = ca.vertcat(ca.sum1(A) - 1, t[1:] - t[:-1], (C**2 + S**2) / vt**2)
    nlp = {"x": ca.vertcat(A, tt), "p": p, "f": t[n - 1], "g": g}
    opts: dict[str, Any] = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.constr_viol_tol": 1e-10,
        "ipopt.acceptable_tol": 1e-8,
        "ipopt.max_iter": max_iter,
        # chosen by success rate from feasible starts (SI and multi-mode test sets)
        "ipopt.mu_init": 1e-2,
        "ipopt.alpha_for_y": "min-dual-infeas",
        "ipopt.max_soc": 0,
        "show_eval_warnings": False,
    }
    if warm:  # re-solve after a small change of the grid, from the last primal-dual point
        opts.update(
            {
                "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": 1e-7,
                "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_bound_frac": 1e-9,
                "ipopt.warm_start_slack_bound_push": 1e-9,
                "ipopt.warm_start_slack_bound_frac": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9,
            }
        )
    return ca.nlpsol(f"si{n}_{N}_{max_iter}_{int(warm)}", "ipopt", nlp, opts)


def _grid_size(lo: float, hi: float, duration: float) -> int:
    """Constraint points on ``[lo, hi]``: phase step ``duration * dw <= _SI_PHASE_STEP``.

    At least ``_SI_GRID``, at most ``_SI_GRID_MAX``, a multiple of 10 (so that few
    NLPs are built and cached).
    """
    need = (hi - lo) * duration / _SI_PHASE_STEP + 1
    return int(min(_SI_GRID_MAX, 10 * math.ceil(max(_SI_GRID, need) / 10)))


def _band_maxima(
    t: np.ndarray, a: np.ndarray, lo: float, hi: float, z: float, vt: float
) -> list[tuple[float, float]]:
    """Local maxima ``(V, w)`` of ``V`` on ``[lo, hi]`` that come near ``vt`` (continuous).

    The dense grid (ten times the constraint grid) brackets them; each is refined by a
    bounded maximisation, so a hump between two grid points is not missed.
    """
    from scipy.optimize import minimize_scalar  # ~0.3 s to import: only where it is used

    wg = np.linspace(lo, hi, 10 * (_grid_size(lo, hi, float(t[-1])) - 1) + 1)
    vg = impulse_vibration(t, a, wg, z)
    dur = max(float(t[-1]), 1e-300)
    slack = dur * dur * (wg[1] - wg[0]) ** 2 / 8.0 + 1e-12
    out: list[tuple[float, float]] = []
    left = np.r_[-np.inf, vg[:-1]]
    right = np.r_[vg[1:], -np.inf]
    for k in np.nonzero((vg >= left) & (vg >= right) & (vg > vt - slack))[0]:
        wk, vk = float(wg[k]), float(vg[k])
        if 0 < k < vg.size - 1:
            r = minimize_scalar(
                lambda w: -float(impulse_vibration(t, a, np.array([w]), z)[0]),
                bounds=(float(wg[k - 1]), float(wg[k + 1])),
                method="bounded",
                options={"xatol": 1e-12 * hi},
            )
            if -r.fun > vk:
                wk, vk = float(r.x), float(-r.fun)
        out.append((vk, wk))
    return out


def _si_check(
    t: np.ndarray, a: np.ndarray, bands: list[tuple[float, float]], zetas: list[float], vt: float
) -> tuple[float, list[tuple[int, float]]]:
    """Largest ``V / vt`` on the bands and the maxima ``(band, w)`` above ``vt``, worst first."""
    worst = 0.0
    bad: list[tuple[float, int, float]] = []
    for k, ((lo, hi), z) in enumerate(zip(bands, zetas)):
        for vk, wk in _band_maxima(t, a, lo, hi, z, vt):
            worst = max(worst, vk / vt)
            if vk > vt * (1.0 + 1e-9):
                bad.append((vk, k, wk))
        worst = max(worst, float(impulse_vibration(t, a, np.array([lo, hi]), z).max()) / vt)
    bad.sort(reverse=True)
    return worst, [(k, w) for _, k, w in bad]


def _si_tidy(
    t: np.ndarray, a: np.ndarray, bands: list[tuple[float, float]], zetas: list[float], vt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Merge impulses closer than ``1e-4 .. 1e-6`` of the duration if ``V <= vtol`` still holds.

    (The optimum often has nearly coincident impulses; merged, they keep the first
    moment, so ``V`` changes only to second order.)
    """
    for rtol in (1e-4, 1e-5, 1e-6):
        sh = make_shaper(t, a, "si", (1.0,), 0.0, DEFAULT_VTOL, merge_rtol=rtol)
        if sh.n_impulses == a.size:
            break
        tm, am = np.asarray(sh.times_s), np.asarray(sh.amplitudes)
        if _si_check(tm, am, bands, zetas, vt)[0] <= 1.0 + HUMP_RTOL:
            return tm, am
    return t, a


def _si_clean(t: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop vanishing impulses and merge coincident ones (first moment kept)."""
    sh = make_shaper(t, a, "si", (1.0,), 0.0, DEFAULT_VTOL)
    return np.asarray(sh.times_s), np.asarray(sh.amplitudes)


def si_optimise(
    bands: list[tuple[float, float]],
    zetas: list[float],
    vt: float,
    starts: list[tuple[np.ndarray, np.ndarray]],
    max_iter: int = 150,
) -> tuple[np.ndarray, np.ndarray]:
    """Minimise the duration from the starts in turn (normalised frequencies and times).

    Constraint grid: equally spaced points per band (:func:`_grid_size` for the
    longest start: at least ``_SI_GRID``), ``V <= vtol (1 - _SI_MARGIN)`` on them.  The first start whose IPOPT solution converges and meets
    the grid constraints is refined (exchange method): the check (dense grid,
    maxima refined by bounded maximisation) is made, each violating maximum
    *replaces* the nearest interior grid point -- or, if that one was placed by an
    earlier round more than a quarter grid step away, the nearest original one
    (adding points instead makes the constraints nearly dependent, which IPOPT
    handles badly) -- and the problem is
    re-solved, warm-started from the last solution and its multipliers (cold if
    that fails; the next start if that fails too), up to ``_SI_ROUNDS`` rounds.  A hump wanders a little after each
    exchange, so the excess falls roughly threefold per round.  Vanishing or coincident impulses
    are removed after every solve.  (Where several starts converge they reach the
    same duration; the starts matter because IPOPT does not converge from all.)

    Parameters
    ----------
    bands : list of (float, float)
        Bands ``(lo, hi)`` [-], frequencies divided by a reference frequency.
    zetas : list of float
        Damping ratio [-] of the mode of every band.
    vt : float
        Tolerable vibration [-].
    starts : list of (numpy.ndarray, numpy.ndarray)
        Start impulses ``(times, amplitudes)`` (times [-], multiplied by the
        reference frequency), each feasible on the bands.
    max_iter : int
        IPOPT iterations per solve.

    Returns
    -------
    times : numpy.ndarray
        Impulse times [-] (normalised like the starts).
    amplitudes : numpy.ndarray
        Impulse amplitudes [-].

    Raises
    ------
    NumericalError
        If no start leads to a shaper with ``V <= vtol (1 + HUMP_RTOL)`` on the
        dense check grid.
    """
    t_max = max(float(t0[-1]) for t0, _ in starts)
    sizes = [_grid_size(lo, hi, t_max) for lo, hi in bands]
    base = [np.linspace(lo, hi, m) for (lo, hi), m in zip(bands, sizes)]
    zg = np.concatenate([np.full(m, z) for m, z in zip(sizes, zetas)])
    N = sum(sizes)
    lo_min = min(lo for lo, _ in bands)
    worst = math.inf

    def solve(
        t0: np.ndarray,
        a0: np.ndarray,
        grids: list[np.ndarray],
        warm: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, float, bool, tuple[np.ndarray, np.ndarray] | None]:
        n = a0.size
        if n == 1:
            return t0, a0, math.inf, False, None
        gap_max = max(2.0 * math.pi / lo_min, float(np.max(np.diff(t0))) * 1.01)
        args: dict[str, Any] = {
            "x0": np.r_[a0, t0[1:]],
            "p": np.r_[vt, np.concatenate(grids), zg],
            "lbx": np.zeros(2 * n - 1),
            "ubx": np.r_[np.ones(n), np.full(n - 1, gap_max * (n - 1))],
            "lbg": np.r_[0.0, np.zeros(n - 1), np.full(N, -np.inf)],
            # V <= vtol (1 - _SI_MARGIN) on the grid leaves room for sub-grid excursions
            "ubg": np.r_[0.0, np.full(n - 1, gap_max), np.full(N, (1.0 - _SI_MARGIN) ** 2)],
        }
        if warm is not None and warm[0].size == 2 * n - 1:
            solver = _si_solver(n, N, max_iter, True)
            args["lam_x0"], args["lam_g0"] = warm
        else:
            solver = _si_solver(n, N, max_iter)
        r = solver(**args)
        converged = solver.stats()["return_status"] in _IPOPT_OK
        xs = r["x"].full().ravel()
        a = np.clip(xs[:n], 0.0, None)
        t = np.r_[0.0, np.maximum.accumulate(np.clip(xs[n:], 0.0, None))]
        if not np.isfinite(a.sum()) or a.sum() <= 0.0:
            return t0, a0, math.inf, False, None
        mult = (r["lam_x"].full().ravel(), r["lam_g"].full().ravel())
        t, a = _si_clean(t, a / a.sum())
        gmax = max(float(impulse_vibration(t, a, g, z).max()) for g, z in zip(grids, zetas)) / vt
        return t, a, gmax, converged, mult

    def refine(
        t: np.ndarray, a: np.ndarray, mult: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[np.ndarray, np.ndarray] | None:
        nonlocal worst
        grids = [g.copy() for g in base]
        placed = [np.zeros(g.size, dtype=bool) for g in base]
        for _ in range(_SI_ROUNDS):
            worst, bad = _si_check(t, a, bands, zetas, vt)
            if worst <= 1.0 + HUMP_RTOL:
                return t, a
            for k, w in bad:
                g, used = grids[k], placed[k]
                j = int(np.argmin(np.abs(g[1:-1] - w))) + 1
                step = (bands[k][1] - bands[k][0]) / (g.size - 1)
                if used[j] and abs(g[j] - w) > 0.25 * step:
                    # a second maximum near an exchanged point: keep both constrained
                    free = np.nonzero(~used[1:-1])[0] + 1
                    if free.size:
                        j = int(free[np.argmin(np.abs(g[free] - w))])
                g[j] = w
                used[j] = True
            t_new, a_new, gmax, ok, m_new = solve(t, a, grids, mult)
            if not (ok and gmax <= 1.0 + 1e-6) and mult is not None:
                t_new, a_new, gmax, ok, m_new = solve(t, a, grids)  # cold re-start
            if gmax > 1.0 + 1e-6:
                return None  # no progress from here: try the next start
            t, a, mult = t_new, a_new, m_new
        worst, _ = _si_check(t, a, bands, zetas, vt)
        return (t, a) if worst <= 1.0 + HUMP_RTOL else None

    tried: list[float] = []
    fallback: list[tuple[float, np.ndarray, np.ndarray]] = []
    for t0, a0 in starts:
        t, a, gmax, converged, mult = solve(t0, a0, base)
        if gmax > 1.0 + 1e-6:
            continue
        if not converged:
            fallback.append((float(t[-1]), t, a))
            continue
        if any(abs(t[-1] - d) <= 1e-7 * d for d in tried):
            continue  # this optimum was refined already, without success
        out = refine(t, a, mult)
        if out is not None:
            return _si_tidy(*out, bands, zetas, vt)
        tried.append(float(t[-1]))
    for _, t, a in sorted(fallback, key=lambda c: c[0]):
        out = refine(t, a, None)
        if out is not None:
            return _si_tidy(*out, bands, zetas, vt)
    raise NumericalError(
        "SI design: no start led to a shaper with V <= vtol on the dense check grid after "
        f"{_SI_ROUNDS} refinement rounds (last excess factor {worst:.8f})"
    )


def si_final_check(sh: Shaper, bands: list[tuple[float, float]], vt: float) -> None:
    """Check that a designed shaper (after merging impulses) keeps ``V <= vt (1 + HUMP_RTOL)``.

    The check is that of :func:`si_optimise`: a dense grid per band, its local
    maxima refined by a bounded maximisation.

    Parameters
    ----------
    sh : Shaper
        The shaper (its damping ratio is that of every band).
    bands : list of (float, float)
        Bands ``(w_lo, w_hi)`` [rad/s].
    vt : float
        Tolerable vibration [-].

    Raises
    ------
    NumericalError
        If ``V > vt (1 + HUMP_RTOL)`` somewhere on a band.
    """
    t = np.asarray(sh.times_s)
    a = np.asarray(sh.amplitudes)
    worst, _ = _si_check(t, a, bands, [sh.zeta] * len(bands), vt)
    if worst > 1.0 + HUMP_RTOL:
        raise NumericalError(
            f"SI design: V = {worst * vt:.8g} > vtol = {vt} [-] on the bands {bands} rad/s"
        )
