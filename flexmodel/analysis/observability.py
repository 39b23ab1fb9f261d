"""Vibration observability: where a sensor set cannot see a vibration mode.

The dual of :mod:`flexmodel.analysis.controllability`: the actuators lose
mode ``i`` where its clamped shape puts no reaction on the actuated joints
(``M12 phi_i = 0``); a sensor set loses it where the mode puts nothing into
any sensor.

Per mode (:func:`modal_observability`).  The mode's motion is the clamped
shape ``phi_i`` (mass-normalised, ``phi_i^T M22 phi_i = 1``) with the joints'
inertial recoil, ``psi_i = [-M11^-1 M12 phi_i; phi_i]`` (the joints move
where the mode's reaction ``M12 phi_i`` drives them; zero exactly where the
mode is uncontrollable).  For ``eta_i = cos(omega_i t)`` a sensor
``y = cq q + cv q' + ca q''`` reads the amplitude

    |C psi_i|_s = sqrt( ((cq - omega_i^2 ca) psi_i)^2 + (omega_i cv psi_i)^2 )

(``per_sensor``, in the sensor's unit per unit modal amplitude
[sqrt(kg) m]); the mode's observability is the 2-norm over the set,
``||C psi_i||``.  Mode ``i`` is *unobservable* from the set where every
sensor's reading vanishes; it is declared so where the scale-free reading
``|C psi_i|_s / (|c_s| |psi_i|)`` of every sensor is below
:data:`OBSERVABLE_TOL` (``|c_s|`` the norm of the sensor's row
``[cq - omega^2 ca, omega cv]``).  A collocated joint encoder is blind to a
mode exactly where the mode is uncontrollable from that joint (one input).

The observability matrix (:func:`observability_matrix`) of the servo-loop
plant of Eq. (13), ``x = [q; q']``,
``A = [[0, I], [-M^-1 K, -M^-1 (L Lambda L^T + D)]]`` (:func:`servo_plant`,
with the subsystem's modal damping ``D``, zero in the paper) and
``C = [Cq - Ca M^-1 K, Cv - Ca M^-1 (L Lambda L^T + D)]`` (the accelerations
eliminated), is ``O = [C; C A^; ...; C A^(2 nq - 1)]`` with ``A^ = A /
omega_ref`` (the time scaling of the controllability analysis,
``omega_ref = sqrt(trace(S K22) / m)``).  Its singular values are reported
raw (SI rows); the joint angles are part of ``x``, so a set without an
encoder never observes a constant joint offset (``sigma_min = 0``): the
per-mode test, not the rank of ``O``, says whether the vibration is seen.

Unobservable sets (:func:`unobservable_points`, :func:`unobservable_lines`):
for one sensor, mode ``i`` is lost where the one equation
``(cq - lam ca + cv) psi = 0`` holds with ``(K22 - lam M22) phi = 0``,
``phi^T M22 phi = 1``; on a 2-D plane these are curves, traced by the
continuation of the singular lines (the same :class:`CurveSystem`
machinery), on a cut points.  A set of several sensors loses a mode only
where all its sensors do: on a plane, generically isolated points, found on
the lines of the first sensor where the second's reading changes sign and
refined by Newton on the square system; checked against the others.

(Over 500 lines because it is one job, the dual of :mod:`~flexmodel.analysis.singular`:
the readings, the servo-loop plant, the labelled system and its scans, lines and set points
share the sensors' symbolic rows.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from flexmodel.analysis.lines import Line
from flexmodel.analysis.singular import eigen_residual, trace_line
from flexmodel.core.errors import ConfigurationError, NumericalError
from flexmodel.core.model import Config, Plane, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.sensors import (
    Sensor,
    noise_covariance,
    parse_sensors,
    sensor_rows,
    tip_jacobian,
)
from flexmodel.core.servo_loop import servo_loop
from flexmodel.numerics.continuation import CurveSystem, wrap

__all__ = [
    "OBSERVABLE_TOL",
    "ModalObservability",
    "modal_observability",
    "observability_matrix",
    "observe",
    "servo_plant",
    "ObservabilitySystem",
    "UnobservablePoint",
    "unobservable_points",
    "unobservable_lines",
    "unobservable_set_points",
]

#: Below this scale-free reading of every sensor, a mode is declared unobservable [-].
OBSERVABLE_TOL = 1e-8

_TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class ModalObservability:
    """Per-mode observability of a sensor set at one configuration.

    Parameters
    ----------
    frequencies : ndarray (m,)
        The clamped frequencies [rad/s].
    per_sensor : ndarray (m, n_sensors)
        ``|C psi_i|_s``: each sensor's reading of unit modal amplitude [sensor unit].
    observability : ndarray (m,)
        ``||C psi_i||``, the 2-norm over the sensors.
    relative : ndarray (m, n_sensors)
        The scale-free readings ``|C psi_i|_s / (|c_s| |psi_i|)`` in [0, 1] [-].
    observable : ndarray of bool (m,)
        Whether some sensor's relative reading reaches :data:`OBSERVABLE_TOL`.
    sensors : tuple of Sensor
        The sensors, in column order.
    """

    frequencies: np.ndarray
    per_sensor: np.ndarray
    observability: np.ndarray
    relative: np.ndarray
    observable: np.ndarray
    sensors: tuple[Sensor, ...]


def _psi(mats: dict[str, np.ndarray], phi: np.ndarray) -> np.ndarray:
    """Clamped shapes with the joints' recoil, ``[-M11^-1 M12 Phi; Phi]``."""
    return np.vstack([-np.linalg.solve(mats["M11"], mats["M12"] @ phi), phi])


def modal_observability(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    config: Config,
    params: Parameters | None = None,
) -> ModalObservability:
    """Every clamped mode's reading by every sensor of a set (module docstring).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : sequence of Sensor or str
        The sensor set (specs as for :func:`flexmodel.core.sensors.parse_sensor`).
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    ModalObservability
        Frequencies, readings and the per-mode verdict.

    Raises
    ------
    ConfigurationError, ParameterError
        If a spec or the configuration is invalid.
    """
    sens = parse_sensors(sensors, sub.model)
    mats = sub.matrices(config, params)
    modes = sub.modes(config, params)
    w, psi = modes.clamped_rad_s, _psi(mats, modes.clamped_shapes)
    m, ns = len(w), len(sens)
    per = np.zeros((m, ns))
    rel = np.zeros((m, ns))
    for s, sen in enumerate(sens):
        cq, cv, ca_ = sensor_rows(sub, sen, config, params)
        for i in range(m):
            r, v = cq - w[i] ** 2 * ca_, w[i] * cv
            per[i, s] = math.hypot(float(r @ psi[:, i]), float(v @ psi[:, i]))
            scale = math.sqrt(float(r @ r + v @ v)) * float(np.linalg.norm(psi[:, i]))
            rel[i, s] = per[i, s] / scale if scale > 0 else 0.0
    obs = np.sqrt((per**2).sum(axis=1))
    seen = np.asarray((rel >= OBSERVABLE_TOL).any(axis=1))
    return ModalObservability(w, per, obs, rel, seen, sens)


def observability_matrix(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    config: Config,
    params: Parameters | None = None,
    scaled: bool = True,
) -> np.ndarray:
    """The observability matrix of the servo-loop plant (module docstring).

    Parameters
    ----------
    sub : Subsystem
        The subsystem (its joints need servo gains).
    sensors : sequence of Sensor or str
        The sensor set.
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    scaled : bool, optional
        Time-scale ``A`` by ``omega_ref`` (default True; False: the raw ``A``).

    Returns
    -------
    ndarray (2 nq n_sensors, 2 nq)
        ``O = [C; C A^; ...; C A^(2 nq - 1)]``.

    Raises
    ------
    ConfigurationError
        If a joint has no servo gain, or a spec or the configuration is invalid.
    """
    plant = servo_plant(sub, sensors, config, params)
    A, C = plant["A"], plant["C"]
    if scaled:
        mats = sub.matrices(config, params)
        A = A / math.sqrt(np.trace(mats["S"] @ mats["K22"]) / sub.n_elastic)
    blocks = [C]
    for _ in range(A.shape[0] - 1):
        blocks.append(blocks[-1] @ A)
    return np.vstack(blocks)


def servo_plant(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    config: Config,
    params: Parameters | None = None,
) -> dict[str, np.ndarray]:
    """The servo-loop plant of Eq. (13) with the sensors as outputs, ``x = [q; q']``.

    ``x' = A x + B u``, ``y = C x + D u`` with ``u = theta_c'`` the velocity command
    [rad/s]: ``(A, B)`` are :func:`flexmodel.core.servo_loop.servo_loop` (the one source
    of Eq. (13), also under the design plant :func:`flexmodel.control.design_plant`),
    ``C = [Cq, Cv] + Ca A_2``, ``D = Ca B_2`` (the accelerations eliminated through the
    ``q''`` rows ``A_2``, ``B_2``) and ``R = diag(noise_sd^2)``.

    The plant carries the subsystem's modal damping (``model.subsystem(name,
    damping_ratio)``), as the design plant does: it is the plant the Kalman filter of
    :mod:`flexmodel.control.estimation` runs on (there the design plant's ``(A, B)``
    with these sensor rows), so its numbers are the filter's.  The per-mode verdict
    (:func:`modal_observability`, on the undamped clamped shapes, which a modal damping
    ``D22 = 2 zeta M22 sqrtm(M22^-1 K22)`` shares) does not depend on the damping; the
    singular values of :func:`observability_matrix` do.  Without a damping ratio (the
    paper) there is none.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (its joints need servo gains).
    sensors : sequence of Sensor or str
        The sensor set.
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict of str to ndarray
        ``A``, ``B``, ``C``, ``D`` and the noise covariance ``R``.

    Raises
    ------
    ConfigurationError
        If a joint has no servo gain, or a spec or the configuration is invalid, or
        with a damping ratio and more than two elastic coordinates (as
        :func:`flexmodel.core.servo_loop.servo_loop_function`).
    """
    sens = parse_sensors(sensors, sub.model)
    A, B = servo_loop(sub, config, params)
    nq = len(sub.coordinates)
    Cq, Cv, Ca = (np.array(r) for r in zip(*(sensor_rows(sub, s, config, params) for s in sens)))
    # y = Cq q + Cv q' + Ca q'', and q'' is the lower half of x' = A x + B u
    return {
        "A": A,
        "B": B,
        "C": np.hstack([Cq, Cv]) + Ca @ A[nq:],
        "D": Ca @ B[nq:],
        "R": noise_covariance(sens),
    }


def observe(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    config: Config,
    params: Parameters | None = None,
) -> dict[str, object]:
    """The ``flexmodel observe`` report of a sensor set at one configuration.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : sequence of Sensor or str
        The sensor set.
    config : mapping or sequence
        The configuration [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict
        ``modes`` (per mode: ``mode``, ``frequency_rad_s``, ``observability``,
        ``per_sensor`` {spec: reading}, ``relative`` {spec: scale-free reading}),
        ``sigma`` (singular values of the time-scaled observability matrix, descending),
        ``observable`` (every mode observable) and ``sensors`` (spec, unit, noise_sd).

    Raises
    ------
    ConfigurationError, ParameterError
        If a spec or the configuration is invalid.
    """
    mo = modal_observability(sub, sensors, config, params)
    sig = np.linalg.svd(observability_matrix(sub, mo.sensors, config, params), compute_uv=False)
    specs = [s.spec for s in mo.sensors]
    return {
        "modes": [
            {
                "mode": i + 1,
                "frequency_rad_s": float(mo.frequencies[i]),
                "observability": float(mo.observability[i]),
                "per_sensor": dict(zip(specs, map(float, mo.per_sensor[i]))),
                "relative": dict(zip(specs, map(float, mo.relative[i]))),
                "observable": bool(mo.observable[i]),
            }
            for i in range(len(mo.frequencies))
        ],
        "sigma": [float(v) for v in sig],
        "observable": bool(mo.observable.all()),
        "sensors": [{"spec": s.spec, "unit": s.unit, "noise_sd": s.noise_sd} for s in mo.sensors],
    }


# ---------------------------------------------------------------------------
# The labelled system of one sensor
# ---------------------------------------------------------------------------


def _rows_sx(sub: Subsystem, sensor: Sensor, theta: ca.SX, p: ca.SX) -> tuple[ca.SX, ...]:
    """The rows ``(cq, cv, ca)`` (1 x nq) of one sensor, symbolic in ``theta`` and ``p``."""
    model = sub.model
    idx = list(model.metadata.subsystems[sub.name].indices)
    nq, nj = len(idx), sub.n_joints
    cq, cv, ca_ = ca.SX(1, nq), ca.SX(1, nq), ca.SX(1, nq)
    if sensor.kind in ("coord", "rate"):
        k = model.coordinates.index(sensor.target)
        if k in idx:
            (cq if sensor.kind == "coord" else cv)[0, idx.index(k)] = 1
    elif sensor.kind == "accel":
        q = ca.vertcat(theta, ca.SX(len(model.coordinates) - len(model.joints), 1))
        J = tip_jacobian(model, sensor.target)(q, p)
        ca_ = ca.hcat([J["xyz".index(str(sensor.axis)), i] for i in idx])
    else:
        W = model.function("root_moments")(theta, p)
        r = 3 * [lk.name for lk in model.metadata.links].index(sensor.target)
        r += 2 if sensor.kind == "torsion" else "xy".index(str(sensor.axis))
        nj_model = len(model.joints)
        w = ca.hcat([W[r, i - nj_model] for i in idx[nj:]])
        cq = ca.horzcat(ca.SX(1, nj), w @ sub.K(theta, p)[nj:, nj:])
    return cq, cv, ca_


def _reading_sx(
    sub: Subsystem, sensor: Sensor, theta: ca.SX, p: ca.SX, lam: ca.SX, phi: ca.SX
) -> ca.SX:
    """``(cq - lam ca + cv) psi`` of one sensor, symbolic (zero where it misses the mode)."""
    nj = sub.n_joints
    M = sub.M(theta, p)
    psi = ca.vertcat(-ca.solve(M[:nj, :nj], M[:nj, nj:] @ phi), phi)
    cq, cv, ca_ = _rows_sx(sub, sensor, theta, p)
    return (cq + cv - lam * ca_) @ psi


@cache
def _scan_function(sub: Subsystem, sensor: Sensor) -> ca.Function:
    """(theta, p) -> (M, K, cq, cv, ca) of ``sub`` and one sensor, for batched scans."""
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    rows = _rows_sx(sub, sensor, theta, p)
    return ca.Function("scan", [theta, p], [sub.M(theta, p), sub.K(theta, p), *rows])


class ObservabilitySystem(CurveSystem):
    """``(K22 - lam M22) phi = 0``, readings ``= 0``, ``phi^T M22 phi = 1`` on a 2-D plane.

    Unknowns ``x = (a, b, lam, phi)``; one sensor gives a curve, two a square system.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    plane : Plane
        A 2-D plane.
    sensors : tuple of Sensor
        One sensor (a curve) or two (points; :meth:`square`).
    """

    def __init__(self, sub: Subsystem, plane: Plane, sensors: tuple[Sensor, ...]) -> None:
        m = sub.n_elastic
        a, b, lam = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("lam")
        phi = ca.SX.sym("phi", m)
        p = ca.SX.sym("p", len(sub.model.Params.NAMES))
        theta = plane.embed([a, b])
        nj = sub.n_joints
        M22 = sub.M(theta, p)[nj:, nj:]
        # a structural (numerically nil, 1e-300) dependence on both angles: a sensor whose
        # lines are straight (coord:w3 on FLEBOT II: theta3 = const) leaves the cut solvers'
        # Jacobian structurally singular otherwise
        eps = 1e-300 * (ca.sin(a) + ca.sin(b) + 3)
        reads = [_reading_sx(sub, s, theta, p, lam, phi) + eps for s in sensors]
        self.readings = ca.Function("readings", [ca.vertcat(a, b, lam, phi), p], [ca.vcat(reads)])
        F = ca.vertcat(eigen_residual(sub, theta, p, lam, phi, M22), reads[0])
        F = ca.vertcat(F, ca.dot(phi, M22 @ phi) - 1)
        x = ca.vertcat(a, b, lam, phi)
        self.m = m
        super().__init__(x, p, F)
        #: Newton on the square system (two sensors: both readings zero), else None
        self.square: ca.Function | None = None
        if len(sensors) >= 2:
            Fs = ca.vertcat(F, reads[1])
            self.square = ca.rootfinder(
                "square", "newton", ca.Function("Fs", [x, p], [Fs]), {"error_on_fail": False}
            )


@cache
def _system(sub: Subsystem, plane: Plane, sensors: tuple[Sensor, ...]) -> ObservabilitySystem:
    return ObservabilitySystem(sub, plane, sensors)


def _readings_on_cut(
    sub: Subsystem,
    sensor: Sensor,
    thetas: np.ndarray,
    params: Parameters | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed readings (n, m), eigenvalues (n, m), shapes (n, m, m) along a path, sign-carried.

    Evaluated in one batch (CasADi ``map``), the clamped problems by LAPACK on the stack.
    """
    n, m, nj = len(thetas), sub.n_elastic, sub.n_joints
    nq = nj + m
    f = _scan_function(sub, sensor).map(n)
    p = sub.model.pvec(params)
    Ms, Ks, cq, cv, ca_ = (np.array(v) for v in f(np.asarray(thetas).T, p))
    M = Ms.reshape(nq, n, nq).transpose(1, 0, 2)
    K = Ks.reshape(nq, n, nq).transpose(1, 0, 2)
    M11, M12, M22, K22 = M[:, :nj, :nj], M[:, :nj, nj:], M[:, nj:, nj:], K[:, nj:, nj:]
    Lc = np.linalg.cholesky(M22)
    Li = np.linalg.inv(Lc)
    lam, U = np.linalg.eigh(Li @ K22 @ Li.transpose(0, 2, 1))
    phi = Li.transpose(0, 2, 1) @ U  # mass-normalised clamped shapes
    for k in range(1, n):
        sgn = np.sign(np.einsum("ij,ik,kj->j", phi[k - 1], M22[k], phi[k]))
        phi[k] = phi[k] * np.where(sgn == 0, 1.0, sgn)
    psi = np.concatenate([-np.linalg.solve(M11, M12 @ phi), phi], axis=1)
    rq = (cq + cv).reshape(n, nq)
    ra = ca_.reshape(n, nq)
    g = np.einsum("nq,nqm->nm", rq, psi) - lam * np.einsum("nq,nqm->nm", ra, psi)
    return g, lam, phi


@dataclass(frozen=True)
class UnobservablePoint:
    """A configuration where mode ``mode`` is unobservable from a sensor set.

    Parameters
    ----------
    mode : int
        The mode (1-based).
    angles : tuple of float
        The plane's varying angles [rad].
    names : tuple of str
        Their joints.
    omega : float
        The mode's clamped frequency there [rad/s].
    relative : float
        The largest scale-free reading of the set there [-].
    """

    mode: int
    angles: tuple[float, ...]
    names: tuple[str, ...]
    omega: float
    relative: float


def _verify(
    sub: Subsystem,
    sensors: tuple[Sensor, ...],
    mode: int,
    plane: Plane,
    ang: Sequence[float | None] | np.ndarray,
    params: Parameters | None,
) -> UnobservablePoint:
    vals = [float(a) for a in ang if a is not None]
    th = plane.theta(*vals)
    mo = modal_observability(sub, sensors, th, params)
    rel = float(mo.relative[mode - 1].max())
    if rel >= OBSERVABLE_TOL:
        raise NumericalError(
            f"mode {mode} at {dict(zip(plane.vary, map(float, ang)))} rad: the sensors read "
            f"{rel:.3e} >= {OBSERVABLE_TOL:g} (relative); the root did not converge"
        )
    angles = tuple(float(wrap(a)) for a in vals)
    return UnobservablePoint(mode, angles, tuple(plane.vary), float(mo.frequencies[mode - 1]), rel)


def _plane_for(sub: Subsystem, plane: Plane | None) -> Plane:
    if plane is not None:
        return plane
    if len(sub.configuration) == 1:
        return sub.model.plane(sub.configuration)
    return sub.model.plane()


def unobservable_points(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    value: float | None = None,
    params: Parameters | None = None,
    plane: Plane | None = None,
    modes: tuple[int, ...] | None = None,
    n_scan: int = 1441,
) -> list[UnobservablePoint]:
    """Every configuration of a cut where a mode is unobservable from the sensor set.

    On a 2-D plane the cut fixes the first angle at ``value`` [rad] and runs the second over
    (-pi, pi]; on a 1-D plane every angle.  Roots of the first sensor's signed reading
    (scanned with the eigenvector's sign carried), refined by bisection, kept where every
    sensor's relative reading is below :data:`OBSERVABLE_TOL` (verified).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : sequence of Sensor or str
        The sensor set.
    value : float, optional
        The cut's first angle on a 2-D plane [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        The plane (default: the model's default plane, or the subsystem's one angle).
    modes : tuple of int, optional
        The modes looked at (1-based; default all).
    n_scan : int, optional
        Scan points of the cut.

    Returns
    -------
    list of UnobservablePoint
        The verified points, by mode and angle.

    Raises
    ------
    ConfigurationError
        If ``value`` is missing on a 2-D plane or the plane has no angle.
    """
    sens = parse_sensors(sensors, sub.model)
    plane = _plane_for(sub, plane)
    if len(plane.vary) == 0:
        raise ConfigurationError(f"subsystem {sub.name} depends on no joint angle: no points")
    if len(plane.vary) == 2 and value is None:
        raise ConfigurationError(f"give the value of {plane.vary[0]} [rad] of the cut")
    chosen = modes or tuple(range(1, sub.n_elastic + 1))
    s = np.linspace(-math.pi, math.pi, n_scan)

    def th_of(b: float) -> np.ndarray:
        return plane.theta(value, b) if len(plane.vary) == 2 else plane.theta(b)

    g, _, _ = _readings_on_cut(sub, sens[0], np.array([th_of(b) for b in s]), params)
    out: list[UnobservablePoint] = []
    for mode in chosen:
        col = g[:, mode - 1]
        if np.all(np.abs(col) <= 1e-14 * max(1.0, np.abs(col).max())):
            continue  # the sensor does not move in this subsystem: no isolated points
        for k in np.nonzero(np.sign(col[:-1]) * np.sign(col[1:]) <= 0)[0]:
            if col[k] == 0 and k > 0:
                continue
            lo, hi = float(s[k]), float(s[k + 1])
            ref = _readings_on_cut(sub, sens[0], np.array([th_of(lo)]), params)[2][0]

            def f(b: float, ref: np.ndarray = ref, mode: int = mode) -> float:
                g1, _, sh = _readings_on_cut(sub, sens[0], np.array([th_of(b)]), params)
                sgn = np.sign(ref[:, mode - 1] @ sh[0][:, mode - 1]) or 1.0
                return float(g1[0, mode - 1] * sgn)

            fa, fb = f(lo), f(hi)
            if fa * fb > 0:
                continue
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                fm = f(mid)
                if fm == 0 or hi - lo < 1e-15:
                    lo = hi = mid
                    break
                if fa * fm <= 0:
                    hi, fb = mid, fm
                else:
                    lo, fa = mid, fm
            b = 0.5 * (lo + hi)
            ang = (value, b) if len(plane.vary) == 2 else (b,)
            try:
                pt = _verify(sub, sens, mode, plane, ang, params)
            except NumericalError:
                continue  # a sign change of the first sensor that another sensor sees
            if not any(q.mode == mode and abs(q.angles[-1] - pt.angles[-1]) < 1e-9 for q in out):
                out.append(pt)
    out.sort(key=lambda q: (q.mode, q.angles[-1]))
    return out


def unobservable_lines(
    sub: Subsystem,
    sensor: Sensor | str,
    params: Parameters | None = None,
    plane: Plane | None = None,
    modes: tuple[int, ...] | None = None,
    step_deg: float = 0.5,
    n_cuts: int = 4,
    n_scan: int = 361,
) -> list[Line]:
    """The lines on a 2-D plane where a mode is unobservable from one sensor.

    Seeds are the points on ``n_cuts`` cuts of constant first angle and of constant second
    angle; each seed not already on a line of its mode is continued (pseudo-arclength, the
    singular lines' tracer).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensor : Sensor or str
        The one sensor.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        A 2-D plane (default: the model's default plane).
    modes : tuple of int, optional
        The modes traced (1-based; default all).
    step_deg : float, optional
        The continuation step [deg].
    n_cuts : int, optional
        Cuts of each kind that seed the tracing.
    n_scan : int, optional
        Scan points per cut.

    Returns
    -------
    list of Line
        The lines (``Line.mode`` the mode lost there).

    Raises
    ------
    ConfigurationError
        If the plane is not 2-D.
    """
    (sen,) = parse_sensors([sensor], sub.model)
    plane = _plane_for(sub, plane)
    if len(plane.vary) != 2:
        raise ConfigurationError("unobservable lines live on a plane of two angles")
    sys = _system(sub, plane, (sen,))
    p = sub.model.pvec(params)
    chosen = modes or tuple(range(1, sub.n_elastic + 1))
    swapped = Plane(sub.model, (plane.vary[1], plane.vary[0]), plane.fixed)
    seeds: list[tuple[int, np.ndarray]] = []
    cuts = -math.pi + (np.arange(n_cuts) + 0.5) * _TWO_PI / n_cuts
    for pl, flip in ((plane, False), (swapped, True)):
        for c in cuts:
            for pt in unobservable_points(sub, [sen], float(c), params, pl, chosen, n_scan):
                a, b = pt.angles[::-1] if flip else pt.angles
                seeds.append((pt.mode, _unknowns(sub, plane, (a, b), pt.mode, params)))
    lines: list[Line] = []
    step = math.radians(step_deg)
    for mode, x0 in seeds:
        if any(ln.mode == mode and _near(x0[:2], ln, 3 * max(step, 0.026)) for ln in lines):
            continue
        try:
            arr, closed = trace_line(sys, x0, p, step)
            failure = None
        except NumericalError as exc:
            arr, closed, failure = x0[None, :], False, str(exc)
        names = (plane.vary[0], plane.vary[1])
        lines.append(Line(mode, arr[:, 0], arr[:, 1], closed, names, arr, failure))
    lines.sort(key=lambda ln: (ln.mode, float(wrap(ln.a[0]))))
    return lines


def _unknowns(
    sub: Subsystem, plane: Plane, ang: tuple[float, float], mode: int, params: Parameters | None
) -> np.ndarray:
    modes = sub.modes(plane.theta(*ang), params)
    w = modes.clamped_rad_s[mode - 1]
    return np.concatenate([ang, [w**2], modes.clamped_shapes[:, mode - 1]])


def _near(pt: np.ndarray, line: Line, tol: float) -> bool:
    d = np.hypot(wrap(line.a - pt[0]), wrap(line.b - pt[1]))
    return bool(np.min(d) < tol)


def unobservable_set_points(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    params: Parameters | None = None,
    plane: Plane | None = None,
    modes: tuple[int, ...] | None = None,
) -> list[UnobservablePoint]:
    """Isolated points of a 2-D plane where a set of two or more sensors loses a mode.

    On each line of the first sensor, the sign changes of the second sensor's reading,
    refined by Newton on the square system (both readings zero), then verified against every
    sensor (:data:`OBSERVABLE_TOL`).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    sensors : sequence of Sensor or str
        Two or more sensors.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    plane : Plane, optional
        A 2-D plane (default: the model's default plane).
    modes : tuple of int, optional
        The modes looked at (1-based; default all).

    Returns
    -------
    list of UnobservablePoint
        The verified points.

    Raises
    ------
    ConfigurationError
        If fewer than two sensors are given or the plane is not 2-D.
    """
    sens = parse_sensors(sensors, sub.model)
    if len(sens) < 2:
        raise ConfigurationError("unobservable_set_points needs two or more sensors")
    plane = _plane_for(sub, plane)
    sys = _system(sub, plane, sens[:2])
    p = sub.model.pvec(params)
    out: list[UnobservablePoint] = []
    for ln in unobservable_lines(sub, sens[0], params, plane, modes):
        if ln.unknowns is None:
            continue
        r = np.array([float(np.array(sys.readings(x, p))[1, 0]) for x in ln.unknowns])
        for k in np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)[0]:
            assert sys.square is not None
            x = np.array(sys.square(ln.unknowns[k], p)).ravel()
            try:
                pt = _verify(sub, sens, ln.mode, plane, x[:2], params)
            except NumericalError:
                continue
            if not any(
                q.mode == pt.mode
                and np.hypot(wrap(q.angles[0] - pt.angles[0]), wrap(q.angles[1] - pt.angles[1]))
                < 1e-6
                for q in out
            ):
                out.append(pt)
    out.sort(key=lambda q: (q.mode, q.angles))
    return out
