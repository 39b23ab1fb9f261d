"""The model layer: what a robot is at run time.

`Model`, `Subsystem`, `Plane`, the servo-loop plant of Eq. (13), loading and caching of
generated modules, parameters, the generated modules' metadata schema, errors, input
validation and progress reporting.

May import: `flexmodel.generated`, `flexmodel.derive` (to derive a description on load);
nothing else of flexmodel.
"""

from typing import TYPE_CHECKING

# servo_loop is both a module and its function: imported now, so that the name is the function
# whenever the module is imported (as before; its imports are those of flexmodel.core.model).
from flexmodel.core.servo_loop import servo_loop, servo_loop_function

# The re-exports: imported from their module on first use (flexmodel.core.lazy),
# so that importing the layer (or one name of it) loads only what is used.
if TYPE_CHECKING:
    from flexmodel.core.errors import (
        ConfigurationError,
        FlexmodelError,
        FlexmodelPerformanceWarning,
        NumericalError,
        ParameterError,
    )
    from flexmodel.core.lazy import lazy_exports, static_exports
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
else:
    from flexmodel.core.lazy import lazy_exports

    __getattr__, __dir__ = lazy_exports(__name__, __file__)

__all__ = [
    "lazy_exports",
    "static_exports",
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
