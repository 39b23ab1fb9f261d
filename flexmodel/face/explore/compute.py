"""What the explorer shows, computed on the library's public API (no Panel here).

* :func:`numbers` -- at the current configuration: clamped and free
  frequencies (``Subsystem.modes``, as ``flexmodel modes``), sigma_min/sigma_max and the
  per-mode participation (``flexmodel.analysis.sigma``, ``modal_coupling``), the
  closed-loop poles and damping ratios of the chosen law
  (``flexmodel.control.loop.closed_loop``, as ``flexmodel poles``) and the
  distance to the nearest singular line of each mode (to the traced polyline,
  ``flexmodel.analysis.lines.distance_to_lines``: its chord error is about
  step^2 curvature / 8, well below the 3 decimals [deg] shown);
* :func:`trace` -- the singular lines of the plane, warm-started from the lines
  of the previous parameter set (``flexmodel.studies.warm_lines``, as the sweeps
  do) and cold (``singular_lines``) where that is not trustworthy;
* :func:`sigma_map` and :func:`subspaces` -- the map of sigma_min/sigma_max
  on the plane (``flexmodel.analysis.maps.sigma``, compiled) and its regions
  between the lines;
* :func:`arm_drawing`, :func:`mode_shapes`, :func:`step` and
  :func:`sensitivities` for the other views.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexmodel import dynamics
from flexmodel.analysis import frequency_sensitivities, modal_coupling, resolved, sigma
from flexmodel.analysis import maps as sigma_maps
from flexmodel.analysis.lines import Line, distance_to_lines
from flexmodel.analysis.singular import singular_lines
from flexmodel.control import loop as closedloop
from flexmodel.core.errors import NumericalError
from flexmodel.core.plane import Plane
from flexmodel.face.explore.state import ExploreState
from flexmodel.studies import warm_lines

__all__ = [
    "LINE_STEP_DEG",
    "MAP_NODES",
    "Numbers",
    "plane_of",
    "numbers",
    "trace",
    "sigma_map",
    "subspaces",
    "arm_drawing",
    "mode_shapes",
    "step",
    "sensitivities",
]

#: Largest spacing of the drawn lines' points [deg] (distances use the exact foot point).
LINE_STEP_DEG = 0.5
#: Grid nodes per angle of the sigma map.
MAP_NODES = 145


@dataclass
class Numbers:
    """The numbers at one state (see :func:`numbers`).

    Parameters
    ----------
    clamped_rad_s, free_rad_s : ndarray
        Clamped and free frequencies, ascending [rad/s].
    ratio : float
        sigma_min/sigma_max of Gc [-] (NaN where it is not resolved in double precision:
        :func:`~flexmodel.analysis.controllability.relative_sv`).
    participation : ndarray
        Per-mode joint-effective modal mass fraction (0: uncontrollable) [-].
    law : str
        The control law.
    stabilizable : bool
        Whether the law can stabilise the loop.
    poles : list of (float, float) or None
        Per mode the closed-loop pole (real, imag) [rad/s], None where none is assigned.
    zeta : list of float or None
        Per mode the damping ratio [-].
    distance_deg : list of float
        Per mode the distance to its nearest singular line [deg] (inf: none; empty off a plane).
    """

    clamped_rad_s: np.ndarray
    free_rad_s: np.ndarray
    ratio: float
    participation: np.ndarray
    law: str
    stabilizable: bool
    poles: list[tuple[float, float] | None]
    zeta: list[float | None]
    distance_deg: list[float]


def plane_of(state: ExploreState) -> Plane | None:
    """The plane of the map: the first two configuration angles vary, the others fixed.

    Parameters
    ----------
    state : ExploreState
        The state (its angles fix the slice).

    Returns
    -------
    Plane or None
        The 2-D plane, or None for a subsystem with fewer than two angles.
    """
    conf = state.sub.configuration
    if len(conf) < 2:
        return None
    vary = tuple(conf[:2])
    fix = {j: v for j, v in state.config.items() if j not in vary}
    return state.model.plane(vary, fix)


def numbers(state: ExploreState, lines: list[Line] | None = None) -> Numbers:
    """The numbers panel at the state's configuration.

    Parameters
    ----------
    state : ExploreState
        The state.
    lines : list of Line, optional
        The traced lines of the state's plane (for the distances).

    Returns
    -------
    Numbers
        Frequencies, controllability, poles, damping ratios, distances.
    """
    sub, config, params = state.sub, state.config, state.parameters
    modes = sub.modes(config, params)
    sv = sigma(sub, config, params)
    coupling = modal_coupling(sub, config, params)
    loop = closedloop.closed_loop(sub, config, params, state.law)
    m = len(modes.clamped_rad_s)
    poles: list[tuple[float, float] | None] = [None] * m
    zeta: list[float | None] = [None] * m
    for i, mp in enumerate(loop.modes):
        if mp is not None and i < m:
            poles[i] = (float(mp.real), float(mp.imag))
            zeta[i] = float(mp.zeta)
    dist: list[float] = []
    plane = plane_of(state)
    if plane is not None and lines is not None:
        a, b = (config[j] for j in plane.vary)
        dist = [math.degrees(distance_to_lines(lines, a, b, k)) for k in range(1, m + 1)]
    return Numbers(
        modes.clamped_rad_s,
        modes.free_rad_s,
        # NaN where rounding leaves no digit of it (the Krylov matrix of many modes)
        float(sv["ratio"]) if resolved(sv["ratio_error"]) else math.nan,  # type: ignore[arg-type]
        np.asarray(coupling["participation"]),
        loop.law,
        bool(loop.stabilizable),
        poles,
        zeta,
        dist,
    )


def trace(state: ExploreState, previous: list[Line] | None = None) -> tuple[list[Line], bool]:
    """The singular lines of the state's plane, warm-started from ``previous`` when given.

    Parameters
    ----------
    state : ExploreState
        The state (its parameters and fixed angles).
    previous : list of Line, optional
        The lines of the state before (a nearby parameter set or slice).

    Returns
    -------
    lines : list of Line
        The lines (empty for a multi-input subsystem or without a plane).
    warm : bool
        Whether they came from the warm start.
    """
    plane = plane_of(state)
    sub = state.sub
    if plane is None or sub.n_joints != 1:
        return [], False
    if previous:
        try:
            out = warm_lines(sub, state.parameters, previous, plane, LINE_STEP_DEG)
        except NumericalError:
            out = None
        if out is not None:
            return list(out), True
    return singular_lines(sub, state.parameters, step_deg=LINE_STEP_DEG, plane=plane), False


def sigma_map(state: ExploreState, n: int = MAP_NODES) -> tuple[np.ndarray, np.ndarray]:
    """log10(sigma_min/sigma_max) on an n x n grid of the plane, and the grid's angles.

    Parameters
    ----------
    state : ExploreState
        The state.
    n : int, optional
        Nodes per angle (from -180 to 180 deg).

    Returns
    -------
    grid_deg : ndarray (n,)
        The angles of the grid in either direction [deg].
    log_ratio : ndarray (n, n)
        ``[i, j]``: at the first angle ``grid[j]``, the second ``grid[i]`` (image rows) [-].
    """
    plane = plane_of(state)
    assert plane is not None
    g = np.linspace(-180.0, 180.0, n)
    A, B = np.meshgrid(np.radians(g), np.radians(g), indexing="xy")
    s = sigma_maps.sigma(state.sub, A, B, state.parameters, plane=plane)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.log10(np.maximum(np.where(s[..., 0] > 0, s[..., -1] / s[..., 0], 0.0), 1e-300))
    return g, ratio


def subspaces(
    grid_deg: np.ndarray, lines: list[Line], pieces: list[list[Any]] | None = None
) -> tuple[np.ndarray, int]:
    """The regions of the map's grid between the lines (the controllable subspaces).

    The cells a line passes through are walls; the others are joined to their
    neighbours (periodic in both angles).  At the grid's resolution.

    Parameters
    ----------
    grid_deg : ndarray (n,)
        The grid's angles [deg].
    lines : list of Line
        The singular lines.
    pieces : list, optional
        ``Line.pieces()`` of each line, when the caller has them.

    Returns
    -------
    labels : ndarray (n, n) of int
        ``[i, j]`` region number (1...) at the first angle ``grid[j]``, the second ``grid[i]``;
        0 on a wall.
    count : int
        The number of regions.
    """
    from scipy import ndimage

    n = len(grid_deg)
    h = (grid_deg[-1] - grid_deg[0]) / (n - 1)
    wall = np.zeros((n, n), dtype=bool)
    for parts in pieces if pieces is not None else [ln.pieces() for ln in lines]:
        for a, b in parts:
            ad, bd = np.degrees(a), np.degrees(b)
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(ad), np.diff(bd)))])
            s_ = np.append(np.arange(0.0, arc[-1], 0.5 * h), arc[-1])  # finer than a cell
            xa, xb = np.interp(s_, arc, ad), np.interp(s_, arc, bd)
            j = np.clip(np.rint((xa - grid_deg[0]) / h).astype(int), 0, n - 1)
            i = np.clip(np.rint((xb - grid_deg[0]) / h).astype(int), 0, n - 1)
            wall[i, j] = True
    labels, count = ndimage.label(~wall)
    # periodic: the first and last rows/columns are the same angle (-180 = 180)
    parent = list(range(count + 1))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for u, v in zip(
        np.concatenate([labels[0], labels[:, 0]]), np.concatenate([labels[-1], labels[:, -1]])
    ):
        if u and v:
            parent[find(int(u))] = find(int(v))
    roots = sorted({find(k) for k in range(1, count + 1)})
    renum = {r: i + 1 for i, r in enumerate(roots)}
    lut = np.array([0] + [renum[find(k)] for k in range(1, count + 1)])
    return lut[labels], len(roots)


def _drawing_frame(state: ExploreState) -> tuple[np.ndarray, bool]:
    """The first joint's axis (unit vector) and whether the arm lies in the plane normal to it."""
    model = state.model
    axis = next(c.axis for c in model.metadata.coordinates if c.kind == "joint")
    e = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}[
        str(axis)
    ]
    return e, False


def arm_drawing(state: ExploreState) -> dict[str, np.ndarray]:
    """The rigid arm's nodes in the plane of the first joint [m].

    The arm is drawn in the plane that contains the first joint's axis and the
    arm (horizontal: the distance from the axis, vertical: along the axis); an
    arm that lies in the plane normal to the axis (one link turning about it)
    is drawn in that plane.

    Parameters
    ----------
    state : ExploreState
        The state.

    Returns
    -------
    dict
        ``x``, ``y`` (the base, then every node, then the chain's end) [m].
    """
    model = state.model
    theta = model.theta(state.config)
    r = np.array(model.function("points")(theta, state.parameters.vector()))  # (3, n)
    e, _ = _drawing_frame(state)
    along = e @ r
    perp = r - np.outer(e, along)
    if np.allclose(along, 0.0, atol=1e-12):  # planar arm: the plane normal to the axis
        basis = np.eye(3)[[k for k in range(3) if abs(e[k]) < 0.5]]
        x, y = basis[0] @ r, basis[1] @ r
    else:
        x, y = np.linalg.norm(perp, axis=0), along
        # the sign of the distance: the side of the first node
        ref = perp[:, np.argmax(np.linalg.norm(perp, axis=0))]
        x = np.sign(ref @ perp + 0.0) * x
    return {"x": np.concatenate([[0.0], x]), "y": np.concatenate([[0.0], y])}


def mode_shapes(state: ExploreState) -> dict[str, Any]:
    """The clamped mode shapes: deflection of each elastic coordinate, per mode.

    Parameters
    ----------
    state : ExploreState
        The state.

    Returns
    -------
    dict
        ``coordinates`` (names of the elastic coordinates, chain order) and
        ``shapes`` (m, m): column k the k-th clamped mode, scaled to a largest
        entry of 1 [-].
    """
    sub = state.sub
    phi = np.asarray(sub.modes(state.config, state.parameters).clamped_shapes, dtype=float)
    scale = np.max(np.abs(phi), axis=0)
    sign = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    return {
        "coordinates": list(sub.coordinates[sub.n_joints :]),
        "shapes": phi / (scale * sign),
    }


def step(state: ExploreState, duration: float = 3.0) -> dict[str, np.ndarray]:
    """The step of the chosen law, unshaped and shaped (``flexmodel step --shaper``).

    Parameters
    ----------
    state : ExploreState
        The state (law and shaper).
    duration : float, optional
        Simulated time [s].

    Returns
    -------
    dict
        ``t`` [s], ``unshaped`` and ``shaped`` (the stepped joint [deg]).
    """
    st = dynamics.shaped_step(
        state.sub,
        state.config,
        state.parameters,
        state.law,
        state.shaper,
        duration=duration,
        dt=5e-3,
    )
    r = st.unshaped
    j = r.joint
    return {
        "t": r.t,
        "unshaped": np.degrees(r.x[:, j]),
        "shaped": np.degrees(st.shaped_x[:, j]),
    }


def sensitivities(state: ExploreState) -> dict[str, Any]:
    """Relative sensitivities of the clamped frequencies to each parameter [-].

    ``(p / omega) d omega / d p`` of ``flexmodel.analysis.frequency_sensitivities``.

    Parameters
    ----------
    state : ExploreState
        The state.

    Returns
    -------
    dict
        ``names`` (the parameters) and ``relative`` (len(names), m).
    """
    params = state.parameters
    s = frequency_sensitivities(state.sub, state.config, params)
    omega = np.asarray(s["omega"]["clamped"] if isinstance(s["omega"], dict) else s["omega"])
    names = list(s["clamped"])
    rel = np.array([np.asarray(s["clamped"][k]) * getattr(params, k) / omega for k in names])
    return {"names": names, "relative": rel}
