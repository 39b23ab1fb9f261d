"""Sensors: linear maps of the coordinates, velocities and accelerations at the linearisation.

A :class:`Sensor` measures, at the linearisation of Eq. (5) about rest
(``q' = 0``, ``e = 0``; gravity compensated, docs/model.md), one output

    y = Cq dq + Cv dq' + Ca dq''

of a subsystem's coordinates ``q = [theta; e]`` (joints first, then the
elastic coordinates, :attr:`flexmodel.core.Subsystem.coordinates`), with
additive white noise of standard deviation ``noise_sd`` (in the sensor's
``unit``).  :func:`output_matrices` returns the three rows of every sensor
of a set at one configuration.

Specs (the command line's ``--sensor`` and :func:`parse_sensor`)::

    KIND:TARGET[:AXIS][@NOISE_SD]

=======================  ==========================================================  =======
spec                     what it measures (sign convention)                          unit
=======================  ==========================================================  =======
``coord:NAME``           the coordinate ``NAME`` (a joint angle or an elastic          rad, m
                         coordinate, as the model names it: ``coord:theta1``,
                         ``coord:w3``), ``Cq`` row = unit vector
``rate:NAME``            its rate, ``Cv`` row = unit vector                            rad/s,
                                                                                       m/s
``strain:LINK:x``        bending moment at the root of ``LINK`` that bends it         N m
                         along its local ``+x`` (the moment about its local
                         ``ey`` of every load beyond the root; the model's row
                         ``"LINK x-bending"``: a tip load ``F`` along ``+ex`` of a
                         cantilever of length ``l`` reads ``+F l``)
``strain:LINK:y``        the same along its local ``+y`` (about ``-ex``; row            N m
                         ``"LINK y-bending"``: a tip load ``F`` along ``+ey`` reads
                         ``+F l``)
``torsion:LINK``         twisting moment at the root of ``LINK``: the component       N m
                         along the link's axis ``+t`` (root to tip) of the moment
                         of every load beyond the root
``accel:LINK:x|y|z``     absolute acceleration of the tip node of ``LINK`` (its       m/s^2
                         last mass node) along the base frame's ``X``, ``Y`` or
                         ``Z``: ``a = J(theta) q''`` with ``J`` the Jacobian of
                         the node's base-frame position w.r.t. ``q`` at ``e = 0``
                         (``J' q'`` is of second order at rest); kinematic
                         acceleration, no gravity term
=======================  ==========================================================  =======

A description may name sensors (its optional ``[sensors]`` table,
``NAME = "SPEC"``, docs/robots.md; kept in the generated ``METADATA["sensors"]``):
a bare ``NAME`` is then a spec too (:func:`named_sensors`).

``@NOISE_SD`` sets the noise standard deviation in the sensor's unit
(default :data:`DEFAULT_NOISE_SD` of its kind).  The moments are those of
the chain's compliance (Castigliano, docs/model.md): the elastic
coordinates' forces are ``K22 e`` and the moments ``W K22 e`` with ``W`` the
generated ``root_moments`` table (moments per unit coordinate force), so a
strain or torsion row is ``Cq = [0, W_row K22]``.  The accelerometer uses the
generated ``node_positions`` (the deformed node positions, differentiated
by CasADi).

A sensor whose target does not move in a subsystem (``coord:v2`` on FLEBOT
II's horizontal subsystem, whose linear motion leaves ``v2`` at rest) has a
zero row there: that is its linearised map, not an error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.core.model import Config, Model, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "KINDS",
    "DEFAULT_NOISE_SD",
    "Sensor",
    "parse_sensor",
    "parse_sensors",
    "named_sensors",
    "output_matrices",
    "sensor_rows",
    "noise_covariance",
    "tip_jacobian",
]

#: The sensor kinds, in the order of the table of the module docstring.
KINDS: tuple[str, ...] = ("coord", "rate", "strain", "torsion", "accel")

#: Default noise standard deviation per kind, in the sensor's unit (``coord`` and ``rate``:
#: per unit of the coordinate; an encoder of 2^16 counts per turn has ~1e-4 rad).
DEFAULT_NOISE_SD: dict[str, float] = {
    "coord": 1e-4,
    "rate": 1e-3,
    "strain": 1e-2,
    "torsion": 1e-2,
    "accel": 1e-2,
}

_AXES = {"strain": ("x", "y"), "accel": ("x", "y", "z")}


@dataclass(frozen=True)
class Sensor:
    """One sensor: what it measures, where, and its noise.

    Parameters
    ----------
    spec : str
        The canonical spec ``KIND:TARGET[:AXIS]`` (without the noise).
    kind : str
        One of :data:`KINDS`.
    target : str
        The coordinate (``coord``, ``rate``) or the link (``strain``, ``torsion``, ``accel``).
    axis : str or None
        ``"x"``/``"y"`` (strain: the link's local axes), ``"x"``/``"y"``/``"z"`` (accel: the
        base frame's), None for the others.
    noise_sd : float
        Standard deviation of the measurement noise, in ``unit``.
    unit : str
        The unit of the measurement (``rad``, ``m``, ``rad/s``, ``m/s``, ``N m``, ``m/s^2``).
    """

    spec: str
    kind: str
    target: str
    axis: str | None
    noise_sd: float
    unit: str


_SPEC = re.compile(r"^\s*([^@]*?)\s*(?:@\s*(\S+))?\s*$")


def parse_sensor(spec: str, model: Model) -> Sensor:
    """The :class:`Sensor` of a spec ``KIND:TARGET[:AXIS][@NOISE_SD]`` on ``model``.

    Parameters
    ----------
    spec : str
        The spec (module docstring), e.g. ``"coord:w3"``, ``"strain:link2:y@0.005"``.
    model : Model
        The model whose coordinates and links the spec names.

    Returns
    -------
    Sensor
        The sensor, its spec canonical (lower-case kind and axis, no noise).

    Raises
    ------
    ConfigurationError
        If the kind is unknown, the coordinate or link is not the model's, the axis is missing
        or not allowed, the link has no mass node (an accelerometer), or the model was
        generated without the tables strain, torsion and accel need.
    ParameterError
        If the noise standard deviation is not a positive finite number.
    """
    if not isinstance(spec, str):
        raise ConfigurationError(f"a sensor spec is a string KIND:TARGET[:AXIS], got {spec!r}")
    named = model.metadata.raw.get("sensors") or {}
    if ":" not in spec and spec.split("@")[0].strip() in named:
        name, _, sd_text = spec.partition("@")
        base = named[name.strip()]
        spec = base if not sd_text else f"{base.split('@')[0]}@{sd_text}"
    m = _SPEC.match(spec)
    body, noise = (m.group(1), m.group(2)) if m else (spec, None)
    parts = [s.strip() for s in body.split(":")]
    kind = parts[0].lower()
    if kind not in KINDS:
        names = f"; named sensors of model {model.name}: {', '.join(named)}" if named else ""
        raise ConfigurationError(
            f"unknown sensor kind {parts[0]!r} in {spec!r}; expected one of {', '.join(KINDS)} "
            f"(KIND:TARGET[:AXIS][@NOISE_SD]){names}"
        )
    n_expected = 3 if kind in _AXES else 2
    if len(parts) != n_expected or not all(parts[1:]):
        form = {
            "coord": "coord:COORDINATE",
            "rate": "rate:COORDINATE",
            "strain": "strain:LINK:x|y",
            "torsion": "torsion:LINK",
            "accel": "accel:LINK:x|y|z",
        }[kind]
        raise ConfigurationError(f"sensor spec {spec!r} must be of the form {form}[@NOISE_SD]")
    target = parts[1]
    axis = parts[2].lower() if kind in _AXES else None
    if kind in ("coord", "rate"):
        if target not in model.coordinates:
            raise ConfigurationError(
                f"sensor {spec!r}: {target!r} is not a coordinate of model {model.name} "
                f"(coordinates: {', '.join(model.coordinates)})"
            )
        cu = model.metadata.coordinates[model.coordinates.index(target)].unit
        unit = cu if kind == "coord" else f"{cu}/s"
    else:
        links = tuple(lk.name for lk in model.metadata.links)
        if target not in links:
            raise ConfigurationError(
                f"sensor {spec!r}: {target!r} is not a link of model {model.name} "
                f"(links: {', '.join(links) or 'none'})"
            )
        if axis is not None and axis not in _AXES[kind]:
            raise ConfigurationError(
                f"sensor {spec!r}: axis {parts[2]!r} must be one of {', '.join(_AXES[kind])}"
            )
        needed = "node_positions" if kind == "accel" else "root_moments"
        if not hasattr(model.module, needed):
            raise ConfigurationError(
                f"sensor {spec!r}: the generated module of model {model.name} has no "
                f"{needed!r} Function; derive it again with this flexmodel (flexmodel derive)"
            )
        if kind == "accel" and model.metadata.links[links.index(target)].nodes == 0:
            raise ConfigurationError(
                f"sensor {spec!r}: link {target!r} of model {model.name} carries no mass node "
                "(an accelerometer sits on the tip node of a link)"
            )
        unit = "m/s^2" if kind == "accel" else "N m"
    sd = DEFAULT_NOISE_SD[kind]
    if noise is not None:
        try:
            sd = float(noise)
        except ValueError:
            raise ParameterError(
                f"sensor {spec!r}: noise standard deviation must be a number [{unit}], "
                f"got {noise!r}"
            ) from None
        if not (math.isfinite(sd) and sd > 0):
            raise ParameterError(
                f"sensor {spec!r}: noise standard deviation must be in (0, inf) [{unit}], got {sd}"
            )
    canon = ":".join([kind, target] + ([axis] if axis is not None else []))
    return Sensor(canon, kind, target, axis, sd, unit)


def named_sensors(model: Model) -> dict[str, Sensor]:
    """The sensors a model's description names (its ``[sensors]`` table), parsed.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    dict of str to Sensor
        Name -> sensor, in the description's order (empty without a ``[sensors]`` table).

    Raises
    ------
    ConfigurationError, ParameterError
        If a named spec does not fit the model (:func:`parse_sensor`).
    """
    named = model.metadata.raw.get("sensors") or {}
    return {str(k): parse_sensor(str(v), model) for k, v in named.items()}


def parse_sensors(specs: Sequence[str | Sensor], model: Model) -> tuple[Sensor, ...]:
    """Sensors of several specs (a :class:`Sensor` is kept as it is).

    Parameters
    ----------
    specs : sequence of str or Sensor
        The specs (module docstring).
    model : Model
        The model.

    Returns
    -------
    tuple of Sensor
        The sensors, in order.

    Raises
    ------
    ConfigurationError
        If there is no sensor, a spec is invalid or a spec appears twice.
    ParameterError
        As :func:`parse_sensor`.
    """
    if isinstance(specs, (str, Sensor)):
        specs = [specs]
    out = tuple(s if isinstance(s, Sensor) else parse_sensor(s, model) for s in specs)
    if not out:
        raise ConfigurationError("a sensor set needs at least one sensor (--sensor SPEC)")
    seen = [s.spec for s in out]
    dup = sorted({s for s in seen if seen.count(s) > 1})
    if dup:
        raise ConfigurationError(f"sensor {dup[0]!r} appears twice in the sensor set")
    return out


@cache
def tip_jacobian(model: Model, link: str) -> ca.Function:
    """The Jacobian of a link's tip node position, as a CasADi Function.

    Parameters
    ----------
    model : Model
        The model.
    link : str
        A link of the model that carries nodes.

    Returns
    -------
    casadi.Function
        ``(q, p) -> d r_tip / d q`` (3 x nq), the base-frame position of the link's
        tip node differentiated by the coordinates (cached per model and link).
    """
    col = -1
    for lk in model.metadata.links:
        col += lk.nodes
        if lk.name == link:
            break
    f = model.function("node_positions")
    q = ca.SX.sym("q", len(model.coordinates))
    p = ca.SX.sym("p", len(model.Params.NAMES))
    r = f(q, p)[:, col]
    return ca.Function(f"tip_jacobian_{link}", [q, p], [ca.jacobian(r, q)])


def _link_rows(model: Model, link: str) -> int:
    return 3 * [lk.name for lk in model.metadata.links].index(link)


def sensor_rows(
    sub: Subsystem, sensor: Sensor, config: Config, params: Parameters | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rows ``(cq, cv, ca)`` of one sensor on ``sub`` at ``config``.

    Parameters
    ----------
    sub : Subsystem
        The subsystem (its coordinates are the columns).
    sensor : Sensor
        The sensor.
    config : mapping or sequence
        The configuration (as for :meth:`flexmodel.core.Subsystem.theta`) [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    cq, cv, ca : ndarray (nq,)
        The maps of the coordinates, velocities and accelerations [sensor unit per unit].

    Raises
    ------
    ConfigurationError, ParameterError
        As :meth:`flexmodel.core.Subsystem.matrices`.
    """
    model = sub.model
    idx = model.metadata.subsystems[sub.name].indices
    nq = len(idx)
    cq, cv, ca_ = np.zeros(nq), np.zeros(nq), np.zeros(nq)
    if sensor.kind in ("coord", "rate"):
        k = model.coordinates.index(sensor.target)
        if k in idx:
            (cq if sensor.kind == "coord" else cv)[idx.index(k)] = 1.0
        return cq, cv, ca_
    theta, p = sub.arguments(config, params)
    if sensor.kind == "accel":
        q = np.zeros(len(model.coordinates))
        q[: len(model.joints)] = theta
        J = np.array(tip_jacobian(model, sensor.target)(q, p))
        ca_[:] = J["xyz".index(str(sensor.axis)), list(idx)]
        return cq, cv, ca_
    W = np.array(model.function("root_moments")(theta, p))
    row = _link_rows(model, sensor.target) + (
        2 if sensor.kind == "torsion" else "xy".index(str(sensor.axis))
    )
    nj_model = len(model.joints)
    e_cols = [i - nj_model for i in idx[sub.n_joints :]]
    K22 = sub.linear_blocks(config, params)["K22"]
    cq[sub.n_joints :] = W[row, e_cols] @ K22
    return cq, cv, ca_


def output_matrices(
    sub: Subsystem,
    sensors: Sequence[Sensor | str],
    q: Config = (),
    params: Parameters | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Cq, Cv, Ca)`` with ``y = Cq dq + Cv dq' + Ca dq''`` for a sensor set at a configuration.

    Parameters
    ----------
    sub : Subsystem
        The subsystem; the columns are its coordinates (``sub.coordinates``: joints, then
        elastic coordinates).
    sensors : sequence of Sensor or str
        The sensors (specs are parsed by :func:`parse_sensor`); the rows, in order.
    q : mapping or sequence
        The configuration of the linearisation (as for :meth:`flexmodel.core.Subsystem.theta`)
        [rad].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    Cq, Cv, Ca : ndarray (n_sensors, nq)
        The output maps of the coordinates, velocities and accelerations, each row in the
        sensor's unit per unit of the coordinate (rad, m).

    Raises
    ------
    ConfigurationError, ParameterError
        If a spec or the configuration is invalid.
    """
    sens = parse_sensors(sensors, sub.model)
    rows = [sensor_rows(sub, s, q, params) for s in sens]
    return tuple(np.array([r[k] for r in rows]) for k in range(3))  # type: ignore[return-value]


def noise_covariance(sensors: Sequence[Sensor]) -> np.ndarray:
    """The measurement noise covariance ``R = diag(noise_sd^2)`` of a sensor set.

    Parameters
    ----------
    sensors : sequence of Sensor
        The sensors (parsed; :func:`parse_sensors`).

    Returns
    -------
    ndarray (n_sensors, n_sensors)
        The diagonal covariance, each entry in the sensor's unit squared.
    """
    return np.diag([s.noise_sd**2 for s in sensors])
