"""Studies over many parameter sets.

Sweeps on Dask with warm-started lines, the clear-workspace design of parameters, and
the identification of parameters from measured frequencies (with its experiment design).

May import every layer below the face.
"""

from flexmodel.studies.clearance import (
    Clearance,
    DesignResult,
    clearances,
    design_clearance,
    parse_bounds,
)
from flexmodel.studies.design import DesignChoice, design, parse_candidates
from flexmodel.studies.identifiability import Identifiability, identifiability
from flexmodel.studies.identification import (
    IdentifyResult,
    Prediction,
    Prior,
    identify,
    predict,
)
from flexmodel.studies.measurements import (
    DEFAULT_RELATIVE_SIGMA,
    Measurement,
    measurements_csv,
    read_measurements,
)
from flexmodel.studies.sweeps import (
    SweepResult,
    parse_vary,
    snake_order,
    sweep,
    warm_lines,
)

__all__ = [
    "SweepResult",
    "sweep",
    "parse_vary",
    "warm_lines",
    "snake_order",
    "Clearance",
    "DesignResult",
    "clearances",
    "design_clearance",
    "parse_bounds",
    "identify",
    "identifiability",
    "predict",
    "Prior",
    "Prediction",
    "Identifiability",
    "IdentifyResult",
    "design",
    "parse_candidates",
    "DesignChoice",
    "Measurement",
    "read_measurements",
    "measurements_csv",
    "DEFAULT_RELATIVE_SIGMA",
]
