"""The explorer's state and its page address (query parameters).

A state is a model, one of its subsystems, the joint angles of the subsystem's
configuration [deg], the parameter values (SI units), the control law and the
shaper type.  In the address the query parameters are named after the model's
joints (angles in degrees) and parameters, plus ``model``, ``subsystem``,
``law`` and ``shaper``: ``?model=flebot2&subsystem=horizontal&theta2=-10&theta3=41&GJ2=30``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from urllib.parse import parse_qsl, urlencode

from flexmodel.control.loop import LAWS
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model, Subsystem
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_angle, check_scalar
from flexmodel.face.cli.common import default_subsystem
from flexmodel.shaping import SHAPER_TYPES

__all__ = ["ExploreState", "DEFAULT_LAW", "DEFAULT_SHAPER", "parameter_range"]

#: The law shown first (the library's default of ``closed_loop``).
DEFAULT_LAW = LAWS[0]
#: The shaper type shown first.
DEFAULT_SHAPER = "zv" if "zv" in SHAPER_TYPES else SHAPER_TYPES[0]

#: A parameter's slider spans its value divided and multiplied by this factor.
_SPAN = 3.0


def parameter_range(params: Parameters, name: str) -> tuple[float, float]:
    """The slider range of a parameter: a factor 3 either side of its default, within RANGES.

    Parameters
    ----------
    params : Parameters
        A parameter set of the model (its class holds the defaults and ranges).
    name : str
        The parameter's name.

    Returns
    -------
    lo, hi : float
        The range [the parameter's unit], widened to hold the current value.
    """
    cls = type(params)
    default = getattr(cls(), name)
    lo, hi = cls.RANGES[name]
    if default > 0:
        a, b = max(lo, default / _SPAN), min(hi, default * _SPAN)
    else:
        a, b = lo, min(hi, 1.0)
    value = getattr(params, name)
    return min(a, value), max(b, value)


@dataclass
class ExploreState:
    """What the explorer shows: model, subsystem, angles [deg], parameters, law, shaper.

    Parameters
    ----------
    model : Model
        The model.
    subsystem : str
        The subsystem's name.
    angles_deg : dict of str to float
        The subsystem's configuration angles [deg] (every one of
        ``Subsystem.configuration``).
    params : Parameters
        The parameter values (SI units).
    law : str
        The control law (``flexmodel.control.loop.LAWS``).
    shaper : str
        The shaper type (``flexmodel.shaping.SHAPER_TYPES``).
    """

    model: Model
    subsystem: str
    angles_deg: dict[str, float] = field(default_factory=dict)
    params: Parameters | None = None
    law: str = DEFAULT_LAW
    shaper: str = DEFAULT_SHAPER

    def __post_init__(self) -> None:
        if self.subsystem not in self.model.subsystem_names:
            raise ConfigurationError(
                f"subsystem must be one of {', '.join(self.model.subsystem_names)} of model "
                f"{self.model.name}, got {self.subsystem!r}"
            )
        if self.params is None:
            self.params = self.model.Params()
        if self.law not in LAWS:
            raise ConfigurationError(f"law must be one of {', '.join(LAWS)}, got {self.law!r}")
        if self.shaper not in SHAPER_TYPES:
            raise ConfigurationError(
                f"shaper must be one of {', '.join(SHAPER_TYPES)}, got {self.shaper!r}"
            )
        angles = {j: 0.0 for j in self.sub.configuration}
        for j, v in self.angles_deg.items():
            if j not in angles:
                raise ConfigurationError(
                    f"the {self.subsystem} subsystem of model {self.model.name} depends on "
                    f"{', '.join(angles) or 'no angle'}, got {j!r}"
                )
            angles[j] = check_angle(j, v, "deg")
        self.angles_deg = angles

    @property
    def sub(self) -> Subsystem:
        """The subsystem."""
        return self.model.subsystem(self.subsystem)

    @property
    def parameters(self) -> Parameters:
        """The parameter set (never None after construction)."""
        assert self.params is not None
        return self.params

    @property
    def config(self) -> dict[str, float]:
        """The configuration [rad], as the CLI passes it (``math.radians`` of the degrees)."""
        return {j: math.radians(v) for j, v in self.angles_deg.items()}

    def query(self) -> dict[str, str]:
        """The page's query parameters of this state (only parameters that differ from default).

        Returns
        -------
        dict of str to str
            ``model``, ``subsystem``, ``law``, ``shaper``, the angles [deg], changed parameters.
        """
        out = {"model": self.model.name, "subsystem": self.subsystem}
        out.update({j: f"{v:g}" for j, v in self.angles_deg.items()})
        nominal = self.model.Params()
        for k, v in self.parameters.to_dict().items():
            if v != getattr(nominal, k):
                out[k] = repr(float(v))
        out["law"] = self.law
        out["shaper"] = self.shaper
        return out

    def url(self, base: str = "") -> str:
        """``base`` followed by ``?`` and the query of :meth:`query`.

        Parameters
        ----------
        base : str, optional
            The page's address without a query.

        Returns
        -------
        str
            The address that reproduces this state.
        """
        return base + "?" + urlencode(self.query())

    @classmethod
    def from_query(cls, model: Model, query: Mapping[str, str] | str) -> ExploreState:
        """The state of a page's query (a mapping or the ``a=1&b=2`` text).

        Unknown query parameters are refused; absent ones take their defaults.

        Parameters
        ----------
        model : Model
            The model (the query's ``model`` names it; loaded by the caller).
        query : mapping or str
            The query parameters.

        Returns
        -------
        ExploreState
            The state.

        Raises
        ------
        ConfigurationError
            If a name is unknown or the subsystem, law or shaper is not one of the model's.
        ParameterError
            If an angle or a parameter value is invalid.
        """
        q = dict(parse_qsl(query.lstrip("?"))) if isinstance(query, str) else dict(query)
        q.pop("model", None)
        subsystem = q.pop("subsystem", None) or default_subsystem(model)
        law = q.pop("law", DEFAULT_LAW)
        shaper = q.pop("shaper", DEFAULT_SHAPER)
        angles: dict[str, float] = {}
        values: dict[str, float] = {}
        for k, v in q.items():
            if k in model.joints:
                angles[k] = check_angle(k, v, "deg")
            elif k in model.Params.NAMES:
                values[k] = check_scalar(v, k, model.Params.UNITS[k])
            else:
                raise ConfigurationError(
                    f"unknown query parameter {k!r}: expected model, subsystem, law, shaper, "
                    f"a joint ({', '.join(model.joints)}) or a parameter of model {model.name}"
                )
        sub = model.subsystem(subsystem) if subsystem in model.subsystem_names else None
        if sub is not None:  # joints outside the subsystem's configuration are ignored
            angles = {j: v for j, v in angles.items() if j in sub.configuration}
        return cls(model, subsystem, angles, model.Params().with_values(values), law, shaper)
