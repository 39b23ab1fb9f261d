"""Shaped moves: input shapers applied to the closed loop where feedback cannot reach a mode.

Near a singular line no joint feedback damps the lost mode (FLEBOT II at
point A: mode 1's closed-loop damping ratio is 0.006), but a feedforward
shaper does not need controllability of the damping, only the frequency.
This module shapes the reference step of the closed loop of
:mod:`flexmodel.control.loop` for its lightly damped vibration poles and
measures the residual vibration of every mode after the move.

The closed loop is linear, so the response to the shaped reference
``sum_i A_i step(t - t_i)`` is the superposition of shifted step responses
(exact).  The residual vibration of mode ``i`` is the amplitude of its
clamped-mode coordinate ``eta_i = phi_i^T M22 e`` at the end of the run,
``sqrt(eta_i^2 + (eta_i' / omega_i)^2)`` [sqrt(kg) m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexmodel import shaping
from flexmodel.control.loop import ClosedLoop, StepResponse, closed_loop, step_response
from flexmodel.control.weights import Weights
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "band_along_path",
    "path_shaper",
    "scheduled_shaping_study",
    "LIGHT_DAMPING",
    "closed_loop_shaper",
    "ShapedStep",
    "shaped_step",
    "modal_amplitude",
    "mismatch_study",
]

#: Vibration poles with a damping ratio below this are shaped (the others are
#: damped by the feedback; damped EI designs also end near zeta = 0.3).
LIGHT_DAMPING = 0.2


#: The most impulses a convolution of per-mode shapers may have.
MAX_IMPULSES = 400


def _convolve(a: shaping.Shaper, b: shaping.Shaper) -> shaping.Shaper:
    """Impulse-train convolution of shapers designed for different damping ratios."""
    if a.n_impulses * b.n_impulses > MAX_IMPULSES:
        raise ConfigurationError(
            f"shaping every lightly damped mode would convolve {a.n_impulses} x "
            f"{b.n_impulses} impulses (more than {MAX_IMPULSES}); shape fewer modes"
        )
    t = np.add.outer(a.times_s, b.times_s).ravel()
    amp = np.multiply.outer(a.amplitudes, b.amplitudes).ravel()
    order = np.argsort(t, kind="stable")
    t, amp = t[order], amp[order]
    keep_t, keep_a = [t[0]], [amp[0]]
    for ti, ai in zip(t[1:], amp[1:]):
        if ti - keep_t[-1] <= 1e-12 * max(1.0, ti):
            keep_a[-1] += ai
        else:
            keep_t.append(ti)
            keep_a.append(ai)
    return shaping.Shaper(
        tuple(keep_t),
        tuple(keep_a),
        f"{a.type}*{b.type}",
        a.omega_rad_s + b.omega_rad_s,
        zeta=min(a.zeta, b.zeta),
        vtol=a.vtol,
        mode_zetas=(a.mode_zetas or ()) + (b.mode_zetas or ()),
    )


def closed_loop_shaper(
    loop: ClosedLoop,
    kind: str,
    vtol: float = shaping.DEFAULT_VTOL,
    frequency_error: float = 0.0,
    light: float = LIGHT_DAMPING,
    max_modes: int = 3,
) -> shaping.Shaper | None:
    """A shaper of ``kind`` for the lightly damped vibration poles of ``loop``.

    At most ``max_modes`` of them (the lowest): each shaper multiplies the
    number of impulses of the convolution.

    Each pole with damping ratio below ``light`` gets a shaper designed for
    its natural frequency ``|s| (1 + frequency_error)`` (a model error when
    non-zero) and its damping ratio; several are convolved.  None if no pole
    is lightly damped.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop.
    kind : str
        The shaper type (:data:`flexmodel.shaping.SHAPER_TYPES`).
    vtol : float, optional
        Tolerable vibration [-].
    frequency_error : float, optional
        Relative error of the design frequency [-].
    light : float, optional
        Damping ratio below which a pole is shaped [-].
    max_modes : int, optional
        Poles shaped at most.

    Returns
    -------
    Shaper or None
        The shaper, or None if no pole is lightly damped.

    Raises
    ------
    ConfigurationError
        If the loop is not stabilisable.
    ParameterError
        If ``kind`` is not a shaper type or a quantity is out of range.
    """
    kind = shaping.check_shaper_type(kind)
    if not loop.stabilizable:
        raise ConfigurationError("the loop is not stabilisable: there is nothing to shape for")
    out: shaping.Shaper | None = None
    shaped_modes = 0
    for m in loop.modes:
        if m is None or m.zeta >= light:
            continue
        shaped_modes += 1
        if shaped_modes > max_modes:
            break
        w = math.hypot(m.real, m.imag) * (1 + frequency_error)
        s = shaping.design_shaper(kind, w, zeta=max(m.zeta, 0.0), vtol=vtol)
        out = s if out is None else _convolve(out, s)
    return out


def modal_amplitude(resp: StepResponse, index: int = -1) -> np.ndarray:
    """Amplitude of every clamped mode at sample ``index`` [sqrt(kg) m].

    Parameters
    ----------
    resp : StepResponse
        A step response.
    index : int, optional
        The sample (default: the last).

    Returns
    -------
    ndarray
        Per clamped mode [sqrt(kg) m].
    """
    sub = resp.loop.sub
    nq = len(sub.coordinates)
    e = resp.x[index, sub.n_joints : nq]
    ed = resp.x[index, nq + sub.n_joints : 2 * nq]
    return sub.modal_amplitudes(resp.loop.theta, e, ed, resp.loop.params)


@dataclass(frozen=True)
class ShapedStep:
    """A step and its shaped version on the same closed loop.

    Parameters
    ----------
    unshaped : StepResponse
        The unshaped step.
    shaped_x : ndarray
        The shaped step's states.
    shaper : Shaper or None
        The shaper.
    residual_unshaped : ndarray
        Each mode's amplitude at the end, unshaped [sqrt(kg) m].
    residual_shaped : ndarray
        Shaped [sqrt(kg) m].
    """

    unshaped: StepResponse
    shaped_x: np.ndarray  # (len(t), n) states of the shaped run
    shaper: shaping.Shaper | None
    residual_unshaped: np.ndarray  # per mode, at the end [sqrt(kg) m]
    residual_shaped: np.ndarray


def shaped_step(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    law: str = "structured",
    kind: str = "ei",
    vtol: float = shaping.DEFAULT_VTOL,
    step_deg: float = 10.0,
    duration: float = 6.0,
    dt: float = 1e-3,
    frequency_error: float = 0.0,
    shaper: shaping.Shaper | None = None,
    weights: Weights | None = None,
) -> ShapedStep:
    """The step of Section 5 at ``config``, unshaped and shaped for the closed loop's modes.

    ``shaper`` overrides the design (e.g. one designed for a band); otherwise
    :func:`closed_loop_shaper` with ``frequency_error``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"structured", "lqr"}, optional
        The law.
    kind : str, optional
        The shaper type.
    vtol : float, optional
        Tolerable vibration [-].
    step_deg : float, optional
        The step [deg].
    duration : float, optional
        Simulated time [s].
    dt : float, optional
        Output step [s].
    frequency_error : float, optional
        Relative error of the design frequency [-].
    shaper : Shaper, optional
        A shaper to use instead.
    weights : Weights, optional
        The LQ weights (default: :func:`~flexmodel.control.default_weights`, Bryson's rule).

    Returns
    -------
    ShapedStep
        Both steps and the residuals.

    Raises
    ------
    ConfigurationError
        If the loop is not stabilisable or the shaper leaves no mode to shape.
    ParameterError
        If ``kind`` is not a shaper type or a quantity is out of range.
    """
    if shaper is None:
        kind = shaping.check_shaper_type(kind)  # before the step is simulated
    resp = step_response(
        sub, config, params, law=law, step_deg=step_deg, duration=duration, dt=dt, weights=weights
    )
    sh = (
        shaper
        if shaper is not None
        else closed_loop_shaper(resp.loop, kind, vtol, frequency_error=frequency_error)
    )
    if sh is None:
        xs = resp.x
    else:
        if sh.duration_s >= duration:
            raise ConfigurationError(
                f"the shaper lasts {sh.duration_s:.3g} s, longer than the run ({duration} s)"
            )
        # superposition of shifted step responses (the loop is linear and at rest
        # before the first impulse; each impulse's step includes its own kick).
        # Impulse times are rounded to the output grid dt: use dt << the periods.
        xs = np.zeros_like(resp.x)
        for ti, ai in zip(sh.times_s, sh.amplitudes):
            k = int(round(ti / dt))
            xs[k:] += ai * resp.x[: len(resp.x) - k]
    res_u = modal_amplitude(resp)
    shaped = StepResponse(
        resp.t, xs, resp.v, resp.step_rad, resp.loop, resp.coordinates, resp.joint
    )
    res_s = modal_amplitude(shaped)
    return ShapedStep(resp, xs, sh, res_u, res_s)


def mismatch_study(
    sub: Subsystem,
    config: Config,
    params: Parameters | None = None,
    kinds: tuple[str, ...] = ("zv", "zvd", "ei", "ei2", "ei3"),
    errors: tuple[float, ...] = (-0.2, -0.1, 0.0, 0.1, 0.2),
    law: str = "structured",
    vtol: float = shaping.DEFAULT_VTOL,
    duration: float = 6.0,
) -> dict[str, dict[str, list[float]]]:
    """Residual vibration of every mode after the shaped step, per shaper and frequency error.

    The shaper is designed for the closed-loop frequencies times ``1 + error``
    (a model error) and applied to the nominal loop.  Returns
    ``{kind: {"error": [...], "mode 1": [ratio to unshaped, ...], ...}}``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    kinds : tuple of str, optional
        The shaper types.
    errors : tuple of float, optional
        Relative frequency errors [-].
    law : {"structured", "lqr"}, optional
        The law.
    vtol : float, optional
        Tolerable vibration [-].
    duration : float, optional
        Simulated time [s].

    Returns
    -------
    dict
        ``{kind: {"error": [...], "mode i": [ratio to unshaped, ...]}}``.
    """
    out: dict[str, dict[str, list[float]]] = {}
    for kind in kinds:
        rows: dict[str, list[float]] = {"error": list(errors)}
        for err in errors:
            r = shaped_step(
                sub, config, params, law, kind, vtol, duration=duration, frequency_error=err
            )
            ratio = r.residual_shaped / r.residual_unshaped
            for i, x in enumerate(ratio):
                rows.setdefault(f"mode {i + 1}", []).append(float(x))
            rows.setdefault("duration_s", []).append(
                float(r.shaper.duration_s) if r.shaper else 0.0
            )
        out[kind] = rows
    return out


def resample(path: np.ndarray, n: int) -> np.ndarray:
    path = np.asarray(path, float)
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0], np.cumsum(seg)])
    u = np.linspace(0, s[-1], n)
    return np.stack([np.interp(u, s, path[:, 0]), np.interp(u, s, path[:, 1])], axis=1)


def band_along_path(
    sub: Subsystem,
    path: np.ndarray,
    plane: Plane,
    params: Parameters | None = None,
    law: str = "lqr",
    samples: int = 9,
) -> dict[int, tuple[float, float]]:
    """Band [rad/s] of each lightly damped closed-loop mode's frequency along a polyline.

    The loop frozen at ``samples`` configurations of the path (stabilisable
    ones); the natural frequency ``|s|`` of every vibration pole with damping
    ratio below 0.2.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    path : ndarray
        (N, 2) vertices: the plane's angles [rad].
    plane : Plane
        The plane.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law.
    samples : int, optional
        Configurations along the path.

    Returns
    -------
    dict of int to (float, float)
        Per mode, the band of its frequency [rad/s].
    """
    pts = resample(path, samples)
    freqs: dict[int, list[float]] = {}
    for a, b in pts:
        loop = closed_loop(sub, plane.theta(a, b), params, law)
        if not loop.stabilizable:
            continue
        for m in loop.modes:
            if m is not None and m.zeta < 0.2:
                freqs.setdefault(m.mode, []).append(math.hypot(m.real, m.imag))
    return {k: (min(v), max(v)) for k, v in freqs.items()}


def path_shaper(
    bands: dict[int, tuple[float, float]], vtol: float = shaping.DEFAULT_VTOL, margin: float = 0.03
) -> shaping.Shaper:
    """The SI shaper with V <= vtol over every mode's band (widened by ``margin``).

    Parameters
    ----------
    bands : dict of int to (float, float)
        Per mode, a band [rad/s].
    vtol : float, optional
        Tolerable vibration [-].
    margin : float, optional
        Relative widening of each band [-].

    Returns
    -------
    Shaper
        The SI shaper.

    Raises
    ------
    ConfigurationError
        If no band is given (no lightly damped mode along the path).
    """
    if not bands:
        raise ConfigurationError("no lightly damped mode along the path: nothing to shape")
    omegas, bb = [], []
    for _, (lo, hi) in sorted(bands.items()):
        lo, hi = lo * (1 - margin), hi * (1 + margin)
        omegas.append(math.sqrt(lo * hi))
        bb.append((lo, hi))
    return shaping.design_shaper("si", omegas if len(omegas) > 1 else omegas[0], 0.0, vtol,
                          bb if len(bb) > 1 else bb[0])  # fmt: skip


def scheduled_shaping_study(
    sub: Subsystem,
    path_deg: np.ndarray,
    params: Parameters | None = None,
    law: str = "lqr",
    vtol: float = shaping.DEFAULT_VTOL,
    samples: int = 7,
    plane: Plane | None = None,
) -> dict[str, object]:
    """SI over the band a path sweeps against a shaper for its end configuration only.

    Both shapers are applied to the step of the linear closed loop frozen at
    ``samples`` configurations along the path; returns the bands, both
    shapers' durations and, per configuration, the residual of every mode
    relative to the unshaped step.

    Parameters
    ----------
    sub : Subsystem
        The subsystem the law acts on.
    path_deg : ndarray
        (N, 2) vertices: the plane's angles [deg].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    law : {"lqr", "structured"}, optional
        The law.
    vtol : float, optional
        Tolerable vibration [-].
    samples : int, optional
        Configurations along the path.
    plane : Plane, optional
        The plane (default: the model's default plane).

    Returns
    -------
    dict
        The bands [rad/s], both shapers' durations [s] and the residuals per configuration [-].
    """
    plane = sub.model.plane() if plane is None else plane
    path = np.radians(np.asarray(path_deg, float))
    bands = band_along_path(sub, path, plane, params, law)
    si = path_shaper(bands, vtol)
    end = plane.theta(*path[-1])
    end_loop = closed_loop(sub, end, params, law)
    end_shaper = closed_loop_shaper(end_loop, "ei", vtol)
    rows = []
    for a, b in resample(path, samples):
        th = plane.theta(a, b)
        try:
            r_si = shaped_step(sub, th, params, law, shaper=si, duration=6.0)
            r_end = shaped_step(sub, th, params, law, shaper=end_shaper, duration=6.0)
        except ConfigurationError:
            continue
        rows.append(
            {
                "config_deg": [float(np.degrees(a)), float(np.degrees(b))],
                "si_band": (r_si.residual_shaped / r_si.residual_unshaped).tolist(),
                "end_only": (r_end.residual_shaped / r_end.residual_unshaped).tolist(),
            }
        )
    return {
        "bands_rad_s": {f"mode {k}": list(v) for k, v in bands.items()},
        "si_duration_s": si.duration_s,
        "end_shaper_duration_s": None if end_shaper is None else end_shaper.duration_s,
        "configurations": rows,
    }
