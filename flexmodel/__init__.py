"""flexmodel: vibration controllability of flexible manipulators (FLEBOT II).

The model is derived symbolically in ``derive/`` (SymPy) and generated as
CasADi Functions in ``flexmodel.generated``; this package is the runtime.

>>> import flexmodel
>>> h = flexmodel.subsystem("horizontal")
>>> modes = h.modes(theta2=-0.1745, theta3=0.7156)   # radians
"""

from .errors import ConfigurationError, FlexmodelError, ParameterError
from .model import SUBSYSTEM_NAMES, Modes, Subsystem, subsystem
from .params import PARAM_NAMES, PARAM_UNITS, Flebot2Params, parse_assignments

__version__ = "0.1.0"

__all__ = [
    "ConfigurationError",
    "FlexmodelError",
    "ParameterError",
    "Flebot2Params",
    "PARAM_NAMES",
    "PARAM_UNITS",
    "parse_assignments",
    "Modes",
    "Subsystem",
    "SUBSYSTEM_NAMES",
    "subsystem",
]
