"""Singular lines: the curves on a 2-D plane where a mode is lost, traced and cached.

Seeds are the verified roots on a few cuts of the plane
(:func:`~flexmodel.analysis.singular_cuts.roots_on_cut`); each is followed by
pseudo-arclength continuation (:mod:`flexmodel.numerics.continuation`) of the
labelled system (:mod:`~flexmodel.analysis.singular_system`) with both plane
angles unknown (:func:`trace_line`), with a denser fallback where a trace
stops.  The lines are cached per model, plane, parameters and options
(:func:`clear_cache`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from flexmodel.analysis.lines import Line
from flexmodel.analysis.singular_cuts import roots_on_cut
from flexmodel.analysis.singular_system import labelled_system, singular_plane
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.progress import Progress
from flexmodel.core.validation import check_integer
from flexmodel.numerics.continuation import (
    CurveSystem,
    densify,
    trace_curve,
    trace_curve_partial,
    wrap,
)

__all__ = [
    "singular_lines",
    "trace_line",
    "clear_cache",
]

_TWO_PI = 2 * math.pi


# ---------------------------------------------------------------------------
# Lines
# ---------------------------------------------------------------------------


def singular_lines(
    sub: Subsystem,
    params: Parameters | None = None,
    step_deg: float = 0.2,
    n_cuts: int = 6,
    n_scan: int = 721,
    max_points: int = 100_000,
    plane: Plane | None = None,
    modes: tuple[int, ...] | None = None,
    progress: bool = False,
    workers: int = 1,
) -> list[Line]:
    """Trace every singular line of ``sub`` on the torus of a 2-D plane.

    Seeds are the roots on ``n_cuts`` cuts of constant first angle and of
    constant second angle (so a closed curve is found if it crosses any of
    them); each seed not already on a traced line of the same mode is
    continued by pseudo-arclength until the curve closes.  Consecutive
    points are at most ``1.2 step_deg`` degrees apart (0.24 deg by
    default).  ``modes`` (1-based, default all) are the modes traced.  A
    branch the continuation cannot follow (its step falls below the floor,
    as where two lines nearly touch) does not fail the map: the line keeps
    what was traced from its seed both ways, its ``failure`` says where it
    stopped, and the other seeds of that mode trace the rest.  ``progress``:
    a bar on stderr per mode, once the work takes more than a second.
    ``workers`` > 1 traces the modes in that many processes at once (each
    loads the model anew, from its origin; the lines are the same as in
    one process).  Results are cached per argument set (the Line objects
    are shared: do not modify them).

    Returns an empty list for a multi-input subsystem.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    step_deg : float, optional
        The continuation step [deg].
    n_cuts : int, optional
        Cuts of each kind that seed the tracing.
    n_scan : int, optional
        Scan points per cut.
    max_points : int, optional
        Points per line at most.
    plane : Plane, optional
        The plane (default: the model's default plane).
    modes : tuple of int, optional
        The modes traced (1-based; default all).
    progress : bool, optional
        A progress bar per mode on stderr (default False).
    workers : int, optional
        Processes tracing the modes at once (default 1: this process).

    Returns
    -------
    list of Line
        Every line on the torus.

    Raises
    ------
    ConfigurationError
        If the plane is not 2-D or does not fit the subsystem, or ``workers`` is
        not a positive integer.
    NumericalError
        If the continuation of a line fails.
    """
    workers = check_integer(workers, "workers (processes)", low=1)
    plane = singular_plane(sub, plane)
    if len(plane.vary) != 2:
        raise ConfigurationError(
            f"singular lines live on a plane of two angles; subsystem {sub.name} of model "
            f"{sub.model.name} depends on {', '.join(sub.configuration) or 'no angle'} "
            "(use singular_points for one angle, controllability_number for none)"
        )
    par = sub.model.Params() if params is None else params
    sub.model.pvec(par)
    chosen = tuple(range(1, sub.n_elastic + 1)) if modes is None else tuple(sorted(set(modes)))
    if any(not 1 <= k <= sub.n_elastic for k in chosen):
        raise ConfigurationError(f"modes must lie in 1..{sub.n_elastic} [-], got {modes!r}")
    key = (sub, plane, par, step_deg, n_cuts, n_scan, max_points, chosen)
    if key not in _LINES:
        _LINES[key] = _singular_lines(
            sub, plane, par, step_deg, n_cuts, n_scan, max_points, chosen, progress, workers
        )
    return list(_LINES[key])


_LINES: dict[tuple[object, ...], tuple[Line, ...]] = {}


def _singular_lines(
    sub: Subsystem,
    plane: Plane,
    params: Parameters,
    step_deg: float,
    n_cuts: int,
    n_scan: int,
    max_points: int,
    modes: tuple[int, ...],
    progress: bool,
    workers: int = 1,
) -> tuple[Line, ...]:
    if sub.n_joints != 1:
        return ()
    p = params.vector()
    with Progress(len(modes), f"lines {sub.name}", "mode", enabled=progress, delay=1.0) as bar:
        bar.start()
        step = math.radians(step_deg)
        seeds: list[tuple[int, np.ndarray]] = []
        cuts = -math.pi + (np.arange(n_cuts) + 0.5) * _TWO_PI / n_cuts
        for free in (1, 0):
            for c in cuts:
                seeds += roots_on_cut(sub, plane, free, float(c), p, n_scan, modes)
        names = (plane.vary[0], plane.vary[1])
        traced: dict[int, list[tuple[np.ndarray, bool, str | None]]] = {}
        if workers > 1 and len(modes) > 1:
            # the process pool's modules, imported only where modes are traced in parallel
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            ref = sub.model.reference
            ctx = multiprocessing.get_context("spawn")  # no fork of CasADi's or OpenMP's threads
            with ProcessPoolExecutor(min(workers, len(modes)), mp_context=ctx) as pool:
                jobs = {
                    pool.submit(
                        _trace_mode_in_a_process,
                        ref,
                        sub.name,
                        sub.damping_ratio,
                        (plane.vary, plane.fixed),
                        p,
                        step,
                        max_points,
                        mode,
                        [x0 for md, x0 in seeds if md == mode],
                    ): mode
                    for mode in modes
                }
                for job in as_completed(jobs):
                    mode = jobs[job]
                    traced[mode] = job.result()
                    done = sum(len(arr) for arr, _, _ in traced[mode])
                    bar.update(1, f"mode {mode}: {done} points")
        else:
            sys = labelled_system(sub, plane)
            for mode in modes:
                npts = 0

                def tick(n: int, mode: int = mode) -> None:
                    # within a mode: the bar's note counts the continuation's points
                    nonlocal npts
                    npts += n
                    bar.update(0, f"mode {mode}: {npts} points")

                traced[mode] = _trace_mode(
                    sys, p, step, max_points, [x0 for md, x0 in seeds if md == mode], tick
                )
                done = sum(len(arr) for arr, _, _ in traced[mode])
                bar.update(1, f"mode {mode}: {done} points")
    lines = [
        Line(mode, arr[:, 0], arr[:, 1], closed, names, arr, failure)
        for mode in modes
        for arr, closed, failure in traced[mode]
    ]
    lines.sort(key=lambda ln: (ln.mode, float(wrap(ln.a[0]))))
    return tuple(lines)


def _trace_mode(
    sys: CurveSystem,
    p: np.ndarray,
    step: float,
    max_points: int,
    seeds: list[np.ndarray],
    tick: Callable[[int], None] | None = None,
) -> list[tuple[np.ndarray, bool, str | None]]:
    """The lines of one mode from its seeds: each seed not on a line already traced."""
    trace_step = max(step, math.radians(1.5))
    out: list[tuple[np.ndarray, bool, str | None]] = []
    for x0 in seeds:
        if any(_near_points(x0[:2], arr, 3 * trace_step) for arr, _, _ in out):
            continue
        out.append(_trace_seed(sys, x0, p, step, max_points, tick))
    return out


def _trace_mode_in_a_process(
    model_ref: str,
    sub_name: str,
    damping_ratio: float,
    plane: tuple[tuple[str, ...], tuple[tuple[str, float], ...]],
    p: np.ndarray,
    step: float,
    max_points: int,
    mode: int,
    seeds: list[np.ndarray],
) -> list[tuple[np.ndarray, bool, str | None]]:
    """:func:`_trace_mode` in a worker process: the model loaded anew from its origin."""
    from flexmodel.core.loading import load_model

    model = load_model(model_ref)
    sub = model.subsystem(sub_name, damping_ratio)
    return _trace_mode(labelled_system(sub, Plane(model, *plane)), p, step, max_points, seeds)


def _trace_seed(
    sys: CurveSystem,
    x0: np.ndarray,
    p: np.ndarray,
    step: float,
    max_points: int,
    tick: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, bool, str | None]:
    """:func:`trace_line`, or where it fails the part traced from ``x0`` both ways, and why."""
    try:
        arr, closed = trace_line(sys, x0, p, step, max_points, tick)
        return arr, closed, None
    except NumericalError:
        pass
    coarse = max(step, math.radians(1.5))
    ahead, closed, why = trace_curve_partial(sys, x0, p, coarse, max_points, on_points=tick)
    if closed:  # the coarse trace closed where the fine one failed: keep it
        try:
            return densify(sys, ahead, p, step), True, None
        except NumericalError:
            return ahead, True, None
    back, _, why_back = trace_curve_partial(
        sys, x0, p, coarse, max_points, reverse=True, on_points=tick
    )
    arr = np.concatenate([back[::-1], ahead[1:]])
    try:
        arr = densify(sys, arr, p, step)
    except NumericalError:
        pass  # the traced points are on the curve; only the spacing is coarser
    reasons = [r for r in (why, why_back) if r is not None]
    return arr, False, "continuation stopped: " + "; ".join(reasons or ["max_points reached"])


def trace_line(
    sys: CurveSystem,
    x0: np.ndarray,
    p: np.ndarray,
    step: float,
    max_points: int = 100_000,
    on_points: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, bool]:
    """(points (K, 2 + unknowns), closed) of the line through the point ``x0`` of the curve.

    Traced by continuation with steps of ``max(step, 1.5 deg)``, then
    densified to ``step`` [rad] by batched Newton; where densification fails
    (a sharp turn between two traced points, near a reconnection of the
    lines) traced again with the fine step.

    Parameters
    ----------
    sys : CurveSystem
        The curve's system.
    x0 : ndarray
        A point of the curve (its unknowns).
    p : ndarray
        The parameter vector (SI units).
    step : float
        The spacing of the points [rad].
    max_points : int, optional
        Points at most.
    on_points : callable, optional
        Told the number of accepted points every 25 points (progress).

    Returns
    -------
    points : ndarray
        (K, 2 + unknowns): the plane's angles [rad] and the unknowns at each point.
    closed : bool
        Whether the curve closed.

    Raises
    ------
    NumericalError
        If the continuation fails.
    """
    arr, closed = trace_curve(sys, x0, p, max(step, math.radians(1.5)), max_points, on_points)
    try:
        arr = densify(sys, arr, p, step)
    except NumericalError:
        arr, closed = trace_curve(sys, x0, p, step, max_points, on_points)
    return arr, closed


def clear_cache() -> None:
    """Forget the traced lines (for benchmarks that time a cold trace)."""
    _LINES.clear()


def _near_points(pt: np.ndarray, arr: np.ndarray, tol: float) -> bool:
    """Whether ``pt`` lies within ``tol`` of a point of the traced ``arr`` (on the torus)."""
    d2 = wrap(arr[:, 0] - pt[0])
    d3 = wrap(arr[:, 1] - pt[1])
    return bool(np.min(np.hypot(d2, d3)) < tol)
