"""Residual vibration ``V(omega)`` of a shaped step, its slope, and the band where ``V <= Vtol``.

For a second-order mode ``x'' + 2 zeta omega x' + omega^2 x = omega^2 u`` the
residual vibration is the amplitude of the vibration left after the last
impulse, relative to that of the unshaped step (Singer and Seering 1990),
evaluated in the overflow-free form with ``exp(-z w (t_N - t_i))`` inside the
sums (:func:`residual_vibration`, :func:`residual_vibration_slope`;
:func:`impulse_vibration` for raw impulses).

Insensitivity: the width of the contiguous band around the design frequency on
which ``V <= Vtol``, divided by the design frequency (:func:`insensitivity`).
Its edges are roots of ``V - Vtol`` (``scipy.optimize.brentq``), bracketed from
a scan (:func:`insensitivity_band`).  Humps that touch ``Vtol`` (EI shapers, SI
optima) count as inside the band up to the relative tolerance :data:`HUMP_RTOL`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from flexmodel.core.errors import NumericalError, ParameterError
from flexmodel.core.validation import check_array
from flexmodel.shaping.quantities import check_omega, check_vtol, check_zeta

if TYPE_CHECKING:
    from flexmodel.shaping.shaper import Shaper

__all__ = [
    "HUMP_RTOL",
    "residual_vibration",
    "residual_vibration_slope",
    "impulse_vibration",
    "insensitivity_band",
    "insensitivity",
]

#: Relative tolerance of ``V <= Vtol``: a hump up to ``Vtol (1 + HUMP_RTOL)`` is inside a band.
HUMP_RTOL = 1e-6


def _sums(
    times: np.ndarray, amps: np.ndarray, w: np.ndarray, zeta: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scaled sums ``C = sum A_i e^{-z w (t_N - t_i)} cos(w_d t_i)``, ``S`` (sin), and ``e``."""
    wd = w * math.sqrt(1.0 - zeta * zeta)
    e = np.exp(-zeta * w[:, None] * (times[-1] - times[None, :])) * amps[None, :]
    ph = wd[:, None] * times[None, :]
    return (e * np.cos(ph)).sum(axis=1), (e * np.sin(ph)).sum(axis=1), e


def residual_vibration(
    shaper: Shaper, omega_rad_s: ArrayLike, zeta: float | None = None
) -> np.ndarray:
    """Residual vibration ``V(w, zeta)`` [-] of a shaped step (Singer and Seering 1990).

    Parameters
    ----------
    shaper : Shaper
        The impulses.
    omega_rad_s : array_like
        Natural frequencies ``w`` of the mode [rad/s] (any shape; vectorised).
    zeta : float, optional
        Damping ratio of the mode [-]; default the shaper's.

    Returns
    -------
    numpy.ndarray
        ``V`` with the shape of ``omega_rad_s``: the amplitude of the vibration left
        at the last impulse relative to that of the unshaped step at its start
        (1 = no reduction).

    Raises
    ------
    ParameterError
        If a frequency is not positive and finite, or ``zeta`` is not in [0, 1).
    """
    z = check_zeta(shaper.zeta if zeta is None else zeta)
    w = check_array(omega_rad_s, "frequencies omega", "rad/s", low=0.0, error=ParameterError)
    flat = w.ravel()
    C, S, _ = _sums(np.asarray(shaper.times_s), np.asarray(shaper.amplitudes), flat, z)
    return np.hypot(C, S).reshape(w.shape)


def residual_vibration_slope(
    shaper: Shaper, omega_rad_s: ArrayLike, zeta: float | None = None
) -> np.ndarray:
    """Derivative ``dV/dw`` [1/(rad/s)] of :func:`residual_vibration` (analytic).

    ``dV/dw = (C C' + S S') / V`` with the scaled sums ``C``, ``S`` and
    ``C' = sum A_i e_i [-z (t_N - t_i) cos(w_d t_i) - sqrt(1 - z^2) t_i sin(w_d t_i)]``
    (``S'`` likewise).  Undefined (``nan``) where ``V = 0``.

    Parameters
    ----------
    shaper : Shaper
        The impulses.
    omega_rad_s : array_like
        Natural frequencies of the mode [rad/s].
    zeta : float, optional
        Its damping ratio [-] (default: the shaper's).

    Returns
    -------
    numpy.ndarray
        ``dV/dw`` [1/(rad/s)], the shape of ``omega_rad_s``.

    Raises
    ------
    ParameterError
        If a frequency is not positive and finite, or ``zeta`` is not in [0, 1).
    """
    z = check_zeta(shaper.zeta if zeta is None else zeta)
    w = check_array(omega_rad_s, "frequencies omega", "rad/s", low=0.0, error=ParameterError)
    flat = w.ravel()
    t = np.asarray(shaper.times_s)
    C, S, e = _sums(t, np.asarray(shaper.amplitudes), flat, z)
    q = math.sqrt(1.0 - z * z)
    ph = flat[:, None] * q * t[None, :]
    decay = -z * (t[-1] - t)[None, :]
    dC = (e * (decay * np.cos(ph) - q * t[None, :] * np.sin(ph))).sum(axis=1)
    dS = (e * (decay * np.sin(ph) + q * t[None, :] * np.cos(ph))).sum(axis=1)
    V = np.hypot(C, S)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(V > 0.0, (C * dC + S * dS) / V, np.nan)
    return out.reshape(w.shape)


def impulse_vibration(times: np.ndarray, amps: np.ndarray, w: ArrayLike, z: float) -> np.ndarray:
    """``V`` [-] of raw impulses at the frequencies ``w`` [rad/s], unchecked (inner loops).

    Parameters
    ----------
    times : numpy.ndarray
        Impulse times [s], ascending.
    amps : numpy.ndarray
        Impulse amplitudes [-].
    w : array_like
        Frequencies [rad/s].
    z : float
        Damping ratio [-].

    Returns
    -------
    numpy.ndarray
        ``V`` [-], flat, one value per frequency.
    """
    C, S, _ = _sums(times, amps, np.asarray(w, dtype=float).ravel(), z)
    return np.hypot(C, S)


def _band_edge(
    times: np.ndarray, amps: np.ndarray, z: float, vt: float, w0: float, direction: int
) -> float:
    """Edge of the band ``V <= vt`` from ``w0`` in ``direction`` (+1 up, -1 down) [rad/s]."""
    # scipy.optimize costs ~0.3 s to import: only where a band edge is computed
    from scipy.optimize import brentq, minimize_scalar

    thr = vt * (1.0 + HUMP_RTOL)
    dur = max(float(times[-1]), math.pi / w0)
    dw = min(1e-3 * w0, 2.0 * math.pi / (dur * 400.0))
    # between two scan points V can exceed the larger one by at most dur^2 dw^2 / 8
    slack = dur * dur * dw * dw / 8.0 + 1e-12
    f = lambda w: float(impulse_vibration(times, amps, np.array([w]), z)[0]) - vt
    w_lim = 50.0 * w0 if direction > 0 else 1e-9 * w0
    w_free = math.inf  # above it V <= vt for certain (damped, last impulse below vt)
    if direction > 0 and z > 0.0 and abs(amps[-1]) < vt:
        # V <= A_N + sum_(i<N) |A_i| exp(-z w (t_N - t_i)), decreasing in w
        tail = lambda w: float(
            np.sum(np.abs(amps[:-1]) * np.exp(-z * w * (times[-1] - times[:-1])))
        )
        margin = vt - abs(amps[-1])
        if tail(w0) <= margin:
            return math.inf
        w_hi = w0
        while tail(w_hi) > margin and w_hi < 1e4 * w0:
            w_hi *= 2.0
        if tail(w_hi) <= margin:
            w_free = float(brentq(lambda w: tail(w) - margin, w0, w_hi))
            w_lim = min(max(w_lim, w_free), 200.0 * w0)
    chunk = 4000
    start = w0
    prev_w, prev_v = w0, float(impulse_vibration(times, amps, np.array([w0]), z)[0])
    while True:
        ws = start + direction * dw * np.arange(1, chunk + 1)
        if direction < 0:
            ws = ws[ws > w_lim]
        if direction > 0 and ws.size and ws[0] > w_free:
            return math.inf
        if ws.size == 0 or (direction > 0 and ws[0] > w_lim):
            raise NumericalError(
                f"no band edge of V <= vtol found between {w0:.6g} and {w_lim:.6g} rad/s"
            )
        vs = impulse_vibration(times, amps, ws, z)
        allw = np.r_[prev_w, ws]
        allv = np.r_[prev_v, vs]
        out = np.nonzero(allv > thr)[0]
        stop = int(out[0]) if out.size else allw.size
        # sub-grid humps: refine every discrete local maximum that comes close to vt
        cut_w: float | None = None
        mid = allv[1:-1]
        peaks = np.nonzero((mid >= allv[:-2]) & (mid >= allv[2:]) & (mid > vt - slack))[0] + 1
        for k in peaks[peaks < stop]:
            a, b = sorted((allw[k - 1], allw[k + 1]))
            r = minimize_scalar(
                lambda w: -float(impulse_vibration(times, amps, np.array([w]), z)[0]),
                bounds=(a, b),
                method="bounded",
                options={"xatol": 1e-13 * w0},
            )
            if -r.fun > thr:
                cut_w = float(r.x)
                stop = int(k)
                break
        if cut_w is not None or out.size:
            w_out = cut_w if cut_w is not None else float(allw[stop])
            k = stop - 1
            while k > 0 and allv[k] >= vt:
                k -= 1
            w_in = float(allw[k])
            if f(w_in) >= 0.0:
                raise NumericalError("could not bracket the band edge of V = vtol")
            a, b = sorted((w_in, w_out))
            return float(brentq(f, a, b, xtol=1e-14 * w0, rtol=4 * np.finfo(float).eps))
        prev_w, prev_v = float(ws[-1]), float(vs[-1])
        start = prev_w


def insensitivity_band(
    shaper: Shaper,
    vtol: float | None = None,
    omega_rad_s: float | None = None,
    zeta: float | None = None,
) -> tuple[float, float]:
    """Contiguous band ``(w_lo, w_hi)`` [rad/s] around ``omega`` on which ``V <= vtol``.

    The edges are roots of ``V - vtol`` (``brentq``), bracketed from a scan with
    step ``min(1e-3 omega, 2 pi / (400 t_N))`` outward from ``omega``; discrete
    local maxima of the scan near ``vtol`` are refined by a bounded maximisation,
    so no sub-grid excursion above ``vtol (1 + HUMP_RTOL)`` is missed.  Humps up
    to ``vtol (1 + HUMP_RTOL)`` are inside the band.

    Parameters
    ----------
    shaper : Shaper
        The shaper (any number of modes).
    vtol : float, optional
        Level [-]; default ``shaper.vtol``.
    omega_rad_s : float, optional
        Frequency the band must contain [rad/s]; default the first design frequency.
    zeta : float, optional
        Damping ratio of the mode [-]; default ``shaper.zeta``.

    Returns
    -------
    (float, float)
        ``(w_lo, w_hi)`` [rad/s].  ``w_hi = inf`` if ``V <= vtol`` at every higher
        frequency (possible with damping: ``V -> |A_N|`` as ``w -> inf``); proved by
        the bound ``V <= |A_N| + sum_(i<N) |A_i| exp(-zeta w (t_N - t_i))``.

    Raises
    ------
    ParameterError
        If ``V(omega) > vtol``: there is no such band.
    NumericalError
        If no upper edge is found below ``50 omega`` (undamped) or ``200 omega``.
    """
    vt = check_vtol(shaper.vtol if vtol is None else vtol)
    w0 = check_omega(shaper.omega_rad_s[0] if omega_rad_s is None else omega_rad_s)
    z = check_zeta(shaper.zeta if zeta is None else zeta)
    t = np.asarray(shaper.times_s)
    a = np.asarray(shaper.amplitudes)
    v0 = float(impulse_vibration(t, a, np.array([w0]), z)[0])
    if v0 > vt * (1.0 + HUMP_RTOL):
        raise ParameterError(
            f"the residual vibration at omega = {w0:.6g} rad/s is V = {v0:.6g} [-] > vtol = "
            f"{vt:.6g} [-]: no band with V <= vtol contains it"
        )
    return _band_edge(t, a, z, vt, w0, -1), _band_edge(t, a, z, vt, w0, +1)


def insensitivity(
    shaper: Shaper,
    vtol: float | None = None,
    omega_rad_s: float | None = None,
    zeta: float | None = None,
) -> float:
    """Insensitivity [-]: width of :func:`insensitivity_band` divided by the design frequency.

    Parameters
    ----------
    shaper : Shaper
        A single-mode shaper.
    vtol : float, optional
        The level of ``V`` [-] (default: the shaper's).
    omega_rad_s : float, optional
        The frequency the width is divided by [rad/s] (default: the design frequency).
    zeta : float, optional
        The damping ratio of the mode [-] (default: the shaper's).

    Returns
    -------
    float
        ``(w_hi - w_lo) / omega`` [-] of the band where ``V <= vtol``; 0 where ``V(omega) > vtol``,
        ``inf`` where the band is unbounded above.

    Raises
    ------
    ParameterError
        If a quantity is out of its range or the shaper has several design frequencies.
    """
    w0 = check_omega(shaper.omega_rad_s[0] if omega_rad_s is None else omega_rad_s)
    lo, hi = insensitivity_band(shaper, vtol, w0, zeta)
    return (hi - lo) / w0
