"""Robot parameters (Table 1 of the paper) as a frozen, validated dataclass."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from .errors import ParameterError
from .generated import flebot2 as _gen

__all__ = ["Flebot2Params", "PARAM_NAMES", "PARAM_UNITS", "parse_assignments"]

PARAM_NAMES: tuple[str, ...] = _gen.PARAM_NAMES
PARAM_UNITS: dict[str, str] = _gen.PARAM_UNITS


@dataclass(frozen=True)
class Flebot2Params:
    """Parameters of FLEBOT II; defaults are Table 1 of the paper.

    All quantities are link-side (reflected through the gears) and in SI
    units.  Under the lumped-mass model of Section 4.2, ``GJ3`` (link 3
    carries its mass on its axis) and the reduction ratios ``R1``-``R3``
    (inertias and servo gains are already link-side) do not enter the linear
    model; they are kept as parameters for completeness.

    Raises
    ------
    ParameterError
        If a value is not finite or not > 0 (``g`` may be 0).
    """

    l2: float = 0.50  # length of link 2 [m]
    l3: float = 0.44  # length of link 3 [m]
    EI2: float = 41.82  # bending stiffness of link 2 [N m^2]
    EI3: float = 13.23  # bending stiffness of link 3 [N m^2]
    GJ2: float = 32.17  # torsional stiffness of link 2 [N m^2]
    GJ3: float = 10.18  # torsional stiffness of link 3 [N m^2] (no effect)
    m2: float = 1.5  # mass at the elbow (tip of link 2) [kg]
    m3: float = 0.3  # mass at the tip of link 3 [kg]
    R1: float = 100.0  # reduction ratio of joint 1 [-] (no effect)
    R2: float = 100.0  # reduction ratio of joint 2 [-] (no effect)
    R3: float = 88.0  # reduction ratio of joint 3 [-] (no effect)
    Ia1: float = 0.326  # link-side actuator inertia, joint 1 [kg m^2]
    Ia2: float = 0.326  # link-side actuator inertia, joint 2 [kg m^2]
    Ia3: float = 0.041  # link-side actuator inertia, joint 3 [kg m^2]
    Lambda1: float = 150.7  # velocity-servo gain, joint 1 [N m s/rad]
    Lambda2: float = 150.7  # velocity-servo gain, joint 2 [N m s/rad]
    Lambda3: float = 38.9  # velocity-servo gain, joint 3 [N m s/rad]
    g: float = 9.80665  # gravitational acceleration [m/s^2] (not in Table 1)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            unit = PARAM_UNITS[f.name]
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{f.name} must be a number [{unit}], got {value!r}") from None
            if not math.isfinite(x):
                raise ParameterError(f"{f.name} must be finite [{unit}], got {x}")
            if f.name == "g":
                if x < 0:
                    raise ParameterError(f"g must be >= 0 m/s^2, got {x}")
            elif not x > 0:
                raise ParameterError(f"{f.name} must be > 0 {unit}, got {x}")
            object.__setattr__(self, f.name, x)

    def vector(self) -> np.ndarray:
        """The parameter vector ``p`` of the generated Functions (PARAM_NAMES order)."""
        return np.array([getattr(self, n) for n in PARAM_NAMES], dtype=float)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    def with_values(self, values: Mapping[str, float]) -> Flebot2Params:
        """A copy with some values replaced (validated; unknown names rejected)."""
        unknown = sorted(set(values) - set(PARAM_NAMES))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}; known: {', '.join(PARAM_NAMES)}"
            )
        return replace(self, **dict(values))


def parse_assignments(items: Iterable[str]) -> dict[str, float]:
    """Parse ``NAME=VALUE`` strings (the CLI's ``--set``) into a mapping.

    Raises
    ------
    ParameterError
        On a malformed item, an unknown name or a value that is not a number.
    """
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--set expects NAME=VALUE, got {item!r}")
        if name not in PARAM_NAMES:
            raise ParameterError(
                f"unknown parameter {name!r} in --set; known: {', '.join(PARAM_NAMES)}"
            )
        try:
            out[name] = float(text)
        except ValueError:
            raise ParameterError(
                f"{name} must be a number [{PARAM_UNITS[name]}], got {text!r}"
            ) from None
    return out
