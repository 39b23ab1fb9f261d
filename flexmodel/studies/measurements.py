"""Measured vibration frequencies: the tidy CSV of :func:`flexmodel.studies.identify`.

One row per measured mode::

    subsystem,theta2_deg,theta3_deg,kind,mode,omega_rad_s,sigma_rad_s
    horizontal,-10,41,clamped,1,10.92,0.05
    vertical,,35,free,2,88.1,

* ``subsystem``: a subsystem of the model;
* ``<joint>_deg``: one column per configuration variable of the model (the
  union over the subsystems in the file); a row fills those of its own
  subsystem (empty elsewhere) [deg], within +-:data:`MAX_MEASURED_ANGLE_DEG`;
  a subsystem that depends on no angle (d = 0) needs none;
* ``kind``: ``clamped`` (joints held) or ``free``;
* ``mode``: 1-based, in ascending frequency within the kind;
* ``omega_rad_s``: the measured natural frequency [rad/s], > 0;
* ``sigma_rad_s`` (optional column, a cell may be empty): its standard
  deviation [rad/s], > 0; where not given, ``relative_sigma * omega``
  (:data:`DEFAULT_RELATIVE_SIGMA` = 0.5 %).

Lines starting with ``#`` and blank lines are skipped.  Every refusal is a
:class:`~flexmodel.core.errors.ConfigurationError` naming the line, the
column, the quantity and its unit.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model

__all__ = [
    "DEFAULT_RELATIVE_SIGMA",
    "MAX_MEASURED_ANGLE_DEG",
    "KINDS",
    "Measurement",
    "read_measurements",
    "measurements_csv",
]

#: The standard deviation of a measured frequency whose ``sigma_rad_s`` is not given [-].
DEFAULT_RELATIVE_SIGMA = 0.005

#: The largest joint angle magnitude a measurement row may give [deg].
MAX_MEASURED_ANGLE_DEG = 360.0

#: The kinds of frequency: joints held (``clamped``) or free.
KINDS = ("clamped", "free")


@dataclass(frozen=True)
class Measurement:
    """One measured mode.

    Parameters
    ----------
    subsystem : str
        The subsystem.
    config : mapping of str to float
        Its configuration angles ``{joint: rad}``.
    kind : {"clamped", "free"}
        Joints held or free.
    mode : int
        1-based, ascending in frequency within the kind.
    omega : float
        The measured frequency [rad/s].
    sigma : float
        Its standard deviation [rad/s].
    sigma_given : bool
        Whether ``sigma`` was measured (False: the default relative one).
    line : int
        The line of the CSV file it came from (0: not from a file).
    """

    subsystem: str
    config: Mapping[str, float]
    kind: str
    mode: int
    omega: float
    sigma: float
    sigma_given: bool = True
    line: int = 0
    _key: tuple[object, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        key = (self.subsystem, tuple(sorted(self.config.items())))
        object.__setattr__(self, "_key", key)

    @property
    def where(self) -> tuple[object, ...]:
        """``(subsystem, sorted config items)``: the rows measured at one configuration."""
        return self._key

    def row(self) -> dict[str, object]:
        """The row as a dictionary (angles in degrees, as in the CSV).

        Returns
        -------
        dict
            ``subsystem``, ``<joint>_deg``, ``kind``, ``mode``, ``omega_rad_s``, ``sigma_rad_s``.
        """
        out: dict[str, object] = {"subsystem": self.subsystem}
        out.update({f"{j}_deg": math.degrees(v) for j, v in self.config.items()})
        out.update(kind=self.kind, mode=self.mode, omega_rad_s=self.omega, sigma_rad_s=self.sigma)
        return out


def _number(text: str, what: str, unit: str, where: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ConfigurationError(
            f"{where}: {what} must be a number [{unit}], got {text!r}"
        ) from None
    if not math.isfinite(x):
        raise ConfigurationError(f"{where}: {what} must be finite [{unit}], got {text!r}")
    return x


def _lines(source: str | Path | Iterable[str]) -> tuple[str, list[tuple[int, str]]]:
    if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source):
        path = Path(source)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ConfigurationError(
                f"cannot read the measurements {str(path)!r}: {exc.strerror}"
            ) from None
        name = str(path)
    elif isinstance(source, str):
        text, name = source, "measurements"
    else:
        text, name = "\n".join(source), "measurements"
    rows = [
        (i, line)
        for i, line in enumerate(io.StringIO(text).read().splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    return name, rows


def read_measurements(
    source: str | Path | Iterable[str],
    model: Model,
    relative_sigma: float = DEFAULT_RELATIVE_SIGMA,
) -> tuple[Measurement, ...]:
    """Read and check measured frequencies (the module's CSV format).

    Parameters
    ----------
    source : str, Path or iterable of str
        A file name, the CSV text itself (a string with a newline), or its lines.
    model : Model
        The model whose subsystems, joints and modes the rows name.
    relative_sigma : float, optional
        The standard deviation of a frequency whose ``sigma_rad_s`` is empty or
        absent, relative to it [-], > 0.

    Returns
    -------
    tuple of Measurement
        The rows, in file order.

    Raises
    ------
    ConfigurationError
        If the file cannot be read, a column is unknown or missing, a subsystem or
        kind is unknown, a mode does not exist, an angle is missing, out of range or
        given for a joint the subsystem does not depend on, or a frequency or its
        sigma is not a positive number; the message names the line.
    """
    if not (isinstance(relative_sigma, (int, float)) and 0 < relative_sigma < 1):
        raise ConfigurationError(
            f"the relative sigma of a measured frequency must be in (0, 1) [-], got {relative_sigma}"
        )
    name, lines = _lines(source)
    if not lines:
        raise ConfigurationError(f"{name}: no measurement rows (expected a header line first)")
    header_line, header_text = lines[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    joints = [j for j in model.joints if j in model.configuration]
    angle_cols = {f"{j}_deg": j for j in joints}
    required = ("subsystem", "kind", "mode", "omega_rad_s")
    known = (*required, "sigma_rad_s", *angle_cols)
    for col in header:
        if col not in known:
            raise ConfigurationError(
                f"{name} line {header_line}: unknown column {col!r}; the columns of model "
                f"{model.name} are {', '.join(known)}"
            )
    if len(set(header)) != len(header):
        raise ConfigurationError(f"{name} line {header_line}: a column is repeated")
    for col in required:
        if col not in header:
            raise ConfigurationError(f"{name} line {header_line}: missing column {col!r}")
    out: list[Measurement] = []
    n_modes: dict[str, int] = {}
    for lineno, text in lines[1:]:
        where = f"{name} line {lineno}"
        cells = [c.strip() for c in next(csv.reader([text]))]
        if len(cells) != len(header):
            raise ConfigurationError(
                f"{where}: {len(cells)} cells, the header has {len(header)} columns"
            )
        row = dict(zip(header, cells))
        subname = row["subsystem"]
        if subname not in model.subsystem_names:
            raise ConfigurationError(
                f"{where}: unknown subsystem {subname!r}; model {model.name} has "
                f"{', '.join(model.subsystem_names)}"
            )
        sub = model.subsystem(subname)
        config: dict[str, float] = {}
        for col, joint in angle_cols.items():
            cell = row.get(col, "")
            if joint in sub.configuration:
                if not cell:
                    raise ConfigurationError(
                        f"{where}: the {subname} subsystem needs the angle {col} [deg]"
                    )
                deg = _number(cell, f"angle {col}", "deg", where)
                if abs(deg) > MAX_MEASURED_ANGLE_DEG:
                    raise ConfigurationError(
                        f"{where}: angle {col} must be in [-{MAX_MEASURED_ANGLE_DEG:g}, "
                        f"{MAX_MEASURED_ANGLE_DEG:g}] [deg], got {deg:g}"
                    )
                config[joint] = math.radians(deg)
            elif cell:
                raise ConfigurationError(
                    f"{where}: the {subname} subsystem does not depend on {joint}; leave "
                    f"{col} empty"
                )
        kind = row["kind"].lower()
        if kind not in KINDS:
            raise ConfigurationError(
                f"{where}: kind must be one of {', '.join(KINDS)}, got {row['kind']!r}"
            )
        m = n_modes.setdefault(subname, len(sub.coordinates) - sub.n_joints)
        try:
            mode = int(row["mode"])
        except ValueError:
            raise ConfigurationError(
                f"{where}: mode must be an integer from 1 to {m} [-], got {row['mode']!r}"
            ) from None
        if not 1 <= mode <= m:
            raise ConfigurationError(
                f"{where}: mode {mode} does not exist: the {subname} subsystem has {kind} "
                f"modes 1 to {m} [-]"
            )
        omega = _number(row["omega_rad_s"], "frequency omega_rad_s", "rad/s", where)
        if omega <= 0:
            raise ConfigurationError(
                f"{where}: frequency omega_rad_s must be > 0 [rad/s], got {omega:g}"
            )
        cell = row.get("sigma_rad_s", "")
        if cell:
            sigma = _number(cell, "standard deviation sigma_rad_s", "rad/s", where)
            if sigma <= 0:
                raise ConfigurationError(
                    f"{where}: standard deviation sigma_rad_s must be > 0 [rad/s], got {sigma:g}"
                )
            given = True
        else:
            sigma, given = relative_sigma * omega, False
        out.append(Measurement(subname, config, kind, mode, omega, sigma, given, lineno))
    if not out:
        raise ConfigurationError(f"{name}: no measurement rows after the header")
    return tuple(out)


def measurements_csv(rows: Iterable[Measurement], model: Model, sigma: bool = True) -> str:
    """The CSV text of measurement rows (the format :func:`read_measurements` reads).

    Parameters
    ----------
    rows : iterable of Measurement
        The rows.
    model : Model
        Their model (its configuration variables are the angle columns).
    sigma : bool, optional
        Whether to write the ``sigma_rad_s`` column.

    Returns
    -------
    str
        The header and one line per row.
    """
    joints = [j for j in model.joints if j in model.configuration]
    cols = ["subsystem", *(f"{j}_deg" for j in joints), "kind", "mode", "omega_rad_s"]
    cols += ["sigma_rad_s"] if sigma else []
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        angles = [f"{math.degrees(r.config[j]):.12g}" if j in r.config else "" for j in joints]
        line = [r.subsystem, *angles, r.kind, str(r.mode), f"{r.omega:.15g}"]
        line += [f"{r.sigma:.15g}"] if sigma else []
        w.writerow(line)
    return buf.getvalue()
