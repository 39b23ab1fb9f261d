"""The LQ weights by Bryson's rule, their scales from the model, and the small-deflection check.

Bryson's rule weighs each state and input by the inverse square of its largest
acceptable value: ``Q = diag(1/x_max^2)``, ``R = diag(1/v_max^2)``.  The maxima
(:func:`bryson_scales`) are, by key:

========  ========  ==========================================================
key       unit      default
========  ========  ==========================================================
theta     rad       0.1, every joint angle
e         m         :data:`DEFLECTION_FRACTION` (1 %) of the length of the
                    link an elastic coordinate belongs to
dtheta    rad/s     1.0, every joint rate
de        m/s       ``e`` of the coordinate times the subsystem's lowest
                    clamped frequency at its reference configuration (every
                    configuration angle 0) [rad/s]: the rate of a vibration
                    of amplitude ``e`` in the slowest mode (computed once per
                    subsystem and parameter values)
u         rad/s     1.0, every velocity command
v         rad/s^2   10.0, every command rate
rotation  rad       :data:`ROTATION_SCALE` (0.01 rad), every elastic coordinate
                    that is an angle (a body's node rotation, an elastic
                    joint's deflection; an elastic prismatic joint's
                    deflection takes ``e`` or :data:`PRISMATIC_DEFLECTION_SCALE`);
                    its rate scale is it times the lowest clamped frequency
========  ========  ==========================================================

A description's ``[bryson]`` table (docs/robots.md) replaces any of them for
that robot (FLEBOT II's states the scales its designs were made with:
``e = 5 mm``, ``de = 0.15 m/s``), and ``overrides`` (the CLI's
``--bryson KEY=VALUE``) replaces them for one call.  The joint scales do not
depend on the robot's size: they are angles and rates of the commanded motion.

The linear model holds for small deflections.  :func:`deflection_report`
compares a response's largest elastic deflections with
:data:`SMALL_DEFLECTION_FRACTION` of their links' lengths, and
:func:`warn_large_deflection` warns (:class:`LargeDeflectionWarning`) when a
design's predicted deflection leaves that range.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexmodel.core.errors import ConfigurationError, ParameterError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters

__all__ = [
    "BRYSON_MAX",
    "BRYSON_UNITS",
    "DEFLECTION_FRACTION",
    "SMALL_DEFLECTION_FRACTION",
    "LargeDeflectionWarning",
    "Weights",
    "bryson_scales",
    "default_weights",
    "link_lengths",
    "ROTATION_SCALE",
    "PRISMATIC_DEFLECTION_SCALE",
    "deflection_report",
    "warn_large_deflection",
]

#: The maxima of Bryson's rule with which the FLEBOT II designs were made (its
#: description's ``[bryson]`` table): joint angle [rad], elastic deflection [m],
#: joint rate [rad/s], deflection rate [m/s], command [rad/s], command rate [rad/s^2].
BRYSON_MAX = {"theta": 0.1, "e": 0.005, "dtheta": 1.0, "de": 0.15, "u": 1.0, "v": 10.0}
#: The unit of each key of the scales.
BRYSON_UNITS = {
    "theta": "rad",
    "e": "m",
    "dtheta": "rad/s",
    "de": "m/s",
    "u": "rad/s",
    "v": "rad/s^2",
    "rotation": "rad",
}
#: The default scale of an elastic coordinate that is an angle (the rotation of a node that
#: carries a body, the deflection of an elastic revolute joint) [rad], and of an elastic
#: prismatic joint's deflection [m].
ROTATION_SCALE = 0.01
PRISMATIC_DEFLECTION_SCALE = 0.001
#: The default elastic-deflection scale, as a fraction of the link's length.
DEFLECTION_FRACTION = 0.01
#: The small-deflection range of the model: a link's own deflection (relative
#: to its root, the coordinate redefinitions undone) up to this fraction of its
#: length, the usual limit of linear beam theory.  A cantilever's tip slope is
#: 1.5 w/L, so at 10 % the slope is 0.15 rad, where sin and tan differ from the
#: angle by under 0.8 % and the tip's axial shortening (0.6 (w/L)^2 L) is 0.6 %
#: of the length: the model's linearisation in the deflections (docs/model.md,
#: assumptions) holds to that order; beyond it its numbers lose their meaning.
SMALL_DEFLECTION_FRACTION = 0.1

_JOINT_DEFAULTS = {k: BRYSON_MAX[k] for k in ("theta", "dtheta", "u", "v")}


class LargeDeflectionWarning(UserWarning):
    """A design's predicted deflection leaves the model's small-deflection range."""


@dataclass(frozen=True)
class Weights:
    """LQ weights ``Q`` (n x n, on ``x = [q; q'; u]``) and ``R`` (nj x nj).

    Parameters
    ----------
    Q : ndarray (n, n)
        The state weight [1/SI unit^2 of each state].
    R : ndarray (nj, nj)
        The input weight [1/(rad/s^2)^2].
    """

    Q: np.ndarray
    R: np.ndarray


def link_lengths(sub: Subsystem, params: Parameters | None = None) -> dict[str, float]:
    """The length [m] of the link of each elastic translation of ``sub``.

    The translations of a link's nodes (unit m) only: a node's rotation and an elastic
    joint's deflection are not lengths along a link (:func:`bryson_scales` gives them
    :data:`ROTATION_SCALE` and :data:`PRISMATIC_DEFLECTION_SCALE`).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict of str to float
        ``{coordinate: length of its link [m]}``, the elastic translations in order.
    """
    model = sub.model
    par = model.Params() if params is None else params
    values = par.to_dict()
    lengths = {}
    for c in sub.coordinates[sub.n_joints :]:
        info = model.metadata.coordinate(c)
        if info.link is None or info.unit != "m":
            continue
        link = next(k for k in model.metadata.links if k.name == info.link)
        lengths[c] = float(values[link.length]) if link.length in values else float(link.length)
    return lengths


def _check_overrides(overrides: Mapping[str, float]) -> dict[str, float]:
    out = {}
    for key, value in overrides.items():
        if key not in BRYSON_UNITS:
            raise ConfigurationError(
                f"unknown Bryson scale {key!r} (known: {', '.join(BRYSON_UNITS)})"
            )
        unit = BRYSON_UNITS[key]
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(
                f"Bryson scale {key} must be a number [{unit}], got {value!r}"
            ) from None
        if not math.isfinite(x) or x <= 0:
            raise ParameterError(
                f"Bryson scale {key} must be positive and finite [{unit}], got {x}"
            )
        out[key] = x
    return out


#: (model, subsystem name, parameter vector) -> reference frequency [rad/s].
_REFERENCE_FREQUENCY: dict[tuple[Model, str, tuple[float, ...]], float] = {}


def _reference_frequency(sub: Subsystem, params: Parameters | None) -> float:
    """The lowest clamped frequency of ``sub`` at its reference configuration [rad/s].

    Cached per model, subsystem and parameter values (the whole vector, so a changed
    parameter is a new entry; the damping ratio does not enter the undamped modes):
    :func:`default_weights` asks for it on every design of a robot without a
    ``[bryson]`` table.
    """
    key = (sub.model, sub.name, tuple(float(v) for v in sub.model.pvec(params)))
    omega = _REFERENCE_FREQUENCY.get(key)
    if omega is None:
        zero = dict.fromkeys(sub.configuration, 0.0)
        omega = float(np.min(sub.modes(sub.theta(zero), params).clamped_rad_s))
        if len(_REFERENCE_FREQUENCY) >= 256:
            _REFERENCE_FREQUENCY.clear()
        _REFERENCE_FREQUENCY[key] = omega
    return omega


def bryson_scales(
    sub: Subsystem,
    params: Parameters | None = None,
    overrides: Mapping[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """The maxima of Bryson's rule for ``sub``, one per state and input.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults); the lengths and the
        reference frequency follow them.
    overrides : mapping of str to float, optional
        Scales replacing the description's and the defaults, by key of
        :data:`BRYSON_UNITS` (SI units), the same for every joint or
        coordinate.

    Returns
    -------
    dict of str to ndarray
        ``theta``, ``dtheta``, ``u`` and ``v`` (one per joint of ``sub``) and
        ``e`` and ``de`` (one per elastic coordinate) [units of :data:`BRYSON_UNITS`].

    Raises
    ------
    ConfigurationError
        If an override's key is unknown.
    ParameterError
        If an override is not a positive finite number.
    """
    given = dict(sub.model.metadata.bryson)
    given.update(_check_overrides(overrides or {}))
    nj, m = sub.n_joints, sub.n_elastic
    out = {k: np.full(nj, given.get(k, v)) for k, v in _JOINT_DEFAULTS.items()}
    lengths = link_lengths(sub, params)
    e = np.empty(m)
    for i, c in enumerate(sub.coordinates[sub.n_joints :]):
        if c in lengths:
            e[i] = given["e"] if "e" in given else DEFLECTION_FRACTION * lengths[c]
        elif sub.model.metadata.coordinate(c).unit == "rad":
            e[i] = given.get("rotation", ROTATION_SCALE)
        else:  # an elastic prismatic joint's deflection
            e[i] = given.get("e", PRISMATIC_DEFLECTION_SCALE)
    de = e * _reference_frequency(sub, params) if m else np.zeros(0)
    if "de" in given:  # [m/s]: the rates of the elastic coordinates that are lengths
        angles = [sub.model.metadata.coordinate(c).unit == "rad" for c in sub.coordinates[nj:]]
        de = np.where(angles, de, given["de"])
    out["e"], out["de"] = e, de
    return out


def default_weights(
    sub: Subsystem,
    params: Parameters | None = None,
    overrides: Mapping[str, float] | None = None,
) -> Weights:
    """Bryson's-rule weights ``Q = diag(1/x_max^2)``, ``R = diag(1/v_max^2)``.

    The maxima are :func:`bryson_scales`: the description's ``[bryson]``
    table where it has one (FLEBOT II: 0.1 rad per joint angle, 5 mm per
    elastic deflection, 1 rad/s per joint rate, 0.15 m/s per deflection rate,
    1 rad/s per velocity command and 10 rad/s^2 per command rate), else 1 %
    of the link's length per deflection and that times the lowest clamped
    frequency per deflection rate.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    params : Parameters, optional
        The parameters (default: the model's defaults).
    overrides : mapping of str to float, optional
        Scales replacing the description's and the defaults (see :func:`bryson_scales`).

    Returns
    -------
    Weights
        Bryson's-rule ``Q`` and ``R``.

    Raises
    ------
    ConfigurationError
        If an override's key is unknown.
    ParameterError
        If an override is not a positive finite number.
    """
    s = bryson_scales(sub, params, overrides)
    diag = np.concatenate([s["theta"], s["e"], s["dtheta"], s["de"], s["u"]])
    return Weights(np.diag(1.0 / np.square(diag)), np.diag(1.0 / np.square(s["v"])))


def _own_deflections(sub: Subsystem) -> np.ndarray:
    """The matrix taking the elastic coordinates to each link's own deflections.

    A redefined coordinate (``w3 = 1*w2 + 1*w3r``, replacing ``w3r``) is
    mapped back to the deflection it replaced (``w3r = w3 - w2``), which is
    relative to its link's root; the others are their own.
    """
    names = sub.coordinates[sub.n_joints :]
    T = np.eye(len(names))
    for i, c in enumerate(names):
        info = sub.model.metadata.coordinate(c)
        if not info.definition or not info.replaces:
            continue
        terms = {
            name: float(coef.replace(" ", ""))
            for coef, name in re.findall(r"([+-]?\s*[0-9.eE+-]+)\*(\w+)", info.definition)
        }
        own = terms.pop(info.replaces)
        row = np.zeros(len(names))
        row[i] = 1.0 / own
        for name, coef in terms.items():
            if name not in names:  # a coordinate of another subsystem: leave the row as is
                break
            row[names.index(name)] -= coef / own
        else:
            T[i] = row
    return T


def deflection_report(
    sub: Subsystem, deflections: np.ndarray, params: Parameters | None = None
) -> dict[str, dict[str, Any]]:
    """The largest deflection of each elastic coordinate, against its link's length.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    deflections : ndarray (nt, m)
        Deflections over time, one column per elastic coordinate of ``sub`` [m].
    params : Parameters, optional
        The parameters (default: the model's defaults).

    Returns
    -------
    dict
        ``{coordinate: {"link": ..., "max_m": ..., "length_m": ..., "fraction": ...}}``: the
        largest magnitude of the link's own deflection at that coordinate (a
        redefined coordinate's definition undone: FLEBOT II's ``w3 = w2 + w3r``
        gives ``w3r``), its link's length and their ratio.

    Raises
    ------
    ConfigurationError
        If ``deflections`` has not one column per elastic coordinate.
    """
    d = np.asarray(deflections, dtype=float)
    lengths = link_lengths(sub, params)
    names = list(sub.coordinates[sub.n_joints :])
    if d.ndim != 2 or d.shape[1] != len(names):
        raise ConfigurationError(
            f"deflections must have one column per elastic coordinate ({len(names)}), "
            f"got shape {d.shape}"
        )
    keep = [names.index(c) for c in lengths]
    own = (d @ _own_deflections(sub).T)[:, keep]
    peak = np.max(np.abs(own), axis=0) if own.shape[0] else np.zeros(own.shape[1])
    return {
        c: {
            "link": str(sub.model.metadata.coordinate(c).link),
            "max_m": float(x),
            "length_m": L,
            "fraction": float(x / L),
        }
        for (c, L), x in zip(lengths.items(), peak)
    }


def warn_large_deflection(
    sub: Subsystem, deflections: np.ndarray, params: Parameters | None = None, what: str = ""
) -> dict[str, dict[str, Any]]:
    """Warn if a deflection exceeds :data:`SMALL_DEFLECTION_FRACTION` of its link's length.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    deflections : ndarray (nt, m)
        Deflections over time, one column per elastic coordinate of ``sub`` [m].
    params : Parameters, optional
        The parameters (default: the model's defaults).
    what : str, optional
        The response, for the message (``"the step response"``).

    Returns
    -------
    dict
        :func:`deflection_report` of ``deflections``.

    Raises
    ------
    ConfigurationError
        If ``deflections`` has not one column per elastic coordinate.

    Warns
    -----
    LargeDeflectionWarning
        Naming the coordinate with the largest fraction.
    """
    report = deflection_report(sub, deflections, params)
    if report:
        c, r = max(report.items(), key=lambda kv: kv[1]["fraction"])
        if r["fraction"] > SMALL_DEFLECTION_FRACTION:
            warnings.warn(
                f"{what or 'the response'}: {r['link']} deflects {r['max_m'] * 1e3:.4g} mm at {c} "
                f"(relative to its root), {100 * r['fraction']:.3g} % of its length "
                f"({r['length_m']:g} m); the "
                f"model holds for small deflections (up to {100 * SMALL_DEFLECTION_FRACTION:g} % of the length): "
                "a smaller step or larger Bryson scales keep the design inside it",
                LargeDeflectionWarning,
                stacklevel=2,
            )
    return report
