"""The model layer: what a robot is at run time.

`Model`, `Subsystem`, `Plane`, the servo-loop plant of Eq. (13), loading and caching of
generated modules, parameters, the generated modules' metadata schema, errors, input
validation and progress reporting.

May import: `flexmodel.generated`, `flexmodel.derive` (to derive a description on load);
nothing else of flexmodel.
"""

from flexmodel.core.errors import (
    ConfigurationError,
    FlexmodelError,
    FlexmodelPerformanceWarning,
    NumericalError,
    ParameterError,
)
from flexmodel.core.loading import (
    load_model,
    shipped_models,
)
from flexmodel.core.metadata import (
    SUPPORTED_GENERATORS,
    CoordinateInfo,
    JointInfo,
    LinkInfo,
    MetadataError,
    ModelMetadata,
    ParameterInfo,
    SubsystemInfo,
    read_metadata,
)
from flexmodel.core.model import (
    Model,
)
from flexmodel.core.params import (
    DECADES,
    Parameters,
    allowed_range,
    parameters_class,
    parse_assignments,
    parse_ranges,
)
from flexmodel.core.plane import (
    Plane,
)
from flexmodel.core.progress import (
    Progress,
)
from flexmodel.core.sensors import (
    DEFAULT_NOISE_SD,
    KINDS,
    Sensor,
    named_sensors,
    noise_covariance,
    output_matrices,
    parse_sensor,
    parse_sensors,
    sensor_rows,
    tip_jacobian,
)
from flexmodel.core.servo_loop import (
    servo_loop,
    servo_loop_function,
)
from flexmodel.core.subsystem import (
    Config,
    Modes,
    Subsystem,
)
from flexmodel.core.util import (
    cache_dir,
    jsonable,
)
from flexmodel.core.validation import (
    MAX_ANGLE_DEG,
    check_angle,
    check_array,
    check_integer,
    check_interval,
    check_scalar,
)

__all__ = [
    "Sensor",
    "KINDS",
    "DEFAULT_NOISE_SD",
    "parse_sensor",
    "named_sensors",
    "noise_covariance",
    "tip_jacobian",
    "parse_sensors",
    "output_matrices",
    "sensor_rows",
    "FlexmodelError",
    "ParameterError",
    "ConfigurationError",
    "NumericalError",
    "FlexmodelPerformanceWarning",
    "check_scalar",
    "check_integer",
    "check_interval",
    "check_array",
    "check_angle",
    "MAX_ANGLE_DEG",
    "Progress",
    "SUPPORTED_GENERATORS",
    "MetadataError",
    "JointInfo",
    "LinkInfo",
    "CoordinateInfo",
    "ParameterInfo",
    "SubsystemInfo",
    "ModelMetadata",
    "read_metadata",
    "Parameters",
    "parameters_class",
    "parse_assignments",
    "parse_ranges",
    "DECADES",
    "allowed_range",
    "Plane",
    "Model",
    "Subsystem",
    "Modes",
    "Config",
    "servo_loop",
    "servo_loop_function",
    "load_model",
    "shipped_models",
    "jsonable",
    "cache_dir",
]
