"""Experiment design for identification: which modes to measure, where.

Candidates are rows of the measurement CSV without a frequency: a subsystem, a
configuration, a kind and a mode.  A candidate grid (:func:`parse_candidates`)
is a comma-separated list of items:

* ``JOINT=LO:HI:STEP`` -- the joint's angles ``LO, LO + STEP, ... <= HI`` [deg]
  (``JOINT=A`` one angle, ``JOINT=A+B+C`` a list); every configuration
  variable of a candidate subsystem needs one;
* ``subsystem=NAME+NAME`` (default: every subsystem whose configuration the
  grid gives), ``kind=clamped+free`` (default both), ``mode=1+2`` (default all);

for example ``theta2=0:180:15,theta3=-90:90:30``.  A file name (``*.csv``) gives
candidate rows instead, in the measurement format (``omega_rad_s`` and
``sigma_rad_s`` optional and ignored).

:func:`design` chooses ``count`` distinct candidates that maximise ``log det``
of the Fisher information of ``ln p`` (D-optimal): greedily (the determinant
lemma, ``log(1 + j^T F^-1 j)``), then by exchanges until none improves it.  A
measurement is assumed to have the relative standard deviation
``relative_sigma`` at the model's predicted frequency.  The predicted standard
deviations are those :func:`flexmodel.studies.identify` will report
for measurements at the chosen rows (to first order).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexmodel.core.errors import ConfigurationError
from flexmodel.core.model import Model
from flexmodel.core.params import Parameters
from flexmodel.core.validation import check_integer
from flexmodel.studies.identifiability import identifiability
from flexmodel.studies.identification import Prior, predict
from flexmodel.studies.measurements import (
    DEFAULT_RELATIVE_SIGMA,
    KINDS,
    MAX_MEASURED_ANGLE_DEG,
    Measurement,
    read_measurements,
)

__all__ = ["parse_candidates", "DesignChoice", "design"]

#: The largest number of candidate rows a grid may make.
MAX_CANDIDATES = 20000


def _angles(text: str, item: str) -> list[float]:
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            lo, hi, step = parts
            if not (step > 0 and hi >= lo):
                raise ConfigurationError(
                    f"candidate grid {item!r}: LO:HI:STEP needs HI >= LO and STEP > 0 [deg]"
                )
            n = int(math.floor((hi - lo) / step + 1e-9)) + 1
            vals = [round(lo + i * step, 9) for i in range(n)]
        else:
            vals = [float(x) for x in text.split("+")]
    except ValueError:
        raise ConfigurationError(
            f"candidate grid {item!r}: expected LO:HI:STEP, A or A+B+... in degrees"
        ) from None
    for v in vals:
        if not (math.isfinite(v) and abs(v) <= MAX_MEASURED_ANGLE_DEG):
            raise ConfigurationError(
                f"candidate grid {item!r}: angles must be in [-{MAX_MEASURED_ANGLE_DEG:g}, "
                f"{MAX_MEASURED_ANGLE_DEG:g}] [deg], got {v:g}"
            )
    return vals


def parse_candidates(
    spec: str, model: Model, relative_sigma: float = DEFAULT_RELATIVE_SIGMA
) -> tuple[Measurement, ...]:
    """The candidate rows of a grid or a CSV file (the module's syntax).

    Parameters
    ----------
    spec : str
        A grid (``theta2=0:180:15,theta3=-90:90:30[,subsystem=...][,kind=...][,mode=...]``)
        or the name of a CSV file of candidate rows.
    model : Model
        The model.
    relative_sigma : float, optional
        The relative standard deviation a measurement will have [-].

    Returns
    -------
    tuple of Measurement
        The candidates (``omega`` 0 until predicted).

    Raises
    ------
    ConfigurationError
        On a malformed item, an unknown joint, subsystem, kind or mode, an angle out of
        range, a subsystem whose configuration the grid does not give, or too many rows.
    """
    path = Path(spec.strip())
    if spec.strip().lower().endswith(".csv") or path.is_file():
        try:
            lines = path.read_text().splitlines()
        except OSError as exc:
            raise ConfigurationError(
                f"cannot read the candidates {spec!r}: {exc.strerror}"
            ) from None
        head = next((i for i, ln in enumerate(lines) if ln.strip() and ln[0] != "#"), None)
        if head is not None and "omega_rad_s" not in lines[head]:  # no frequency yet
            lines = [ln + ",1" if ln.strip() and ln[0] != "#" else ln for ln in lines]
            lines[head] = lines[head][:-2] + ",omega_rad_s"
        rows = read_measurements("\n".join(lines) + "\n", model, relative_sigma)
        return tuple(
            Measurement(r.subsystem, r.config, r.kind, r.mode, 0.0, 0.0, False, r.line)
            for r in rows
        )
    grid: dict[str, list[float]] = {}
    subs: list[str] | None = None
    kinds: list[str] = list(KINDS)
    modes: list[int] | None = None
    for item in (x.strip() for x in spec.split(",") if x.strip()):
        key, sep, val = item.partition("=")
        key = key.strip()
        if not sep or not val.strip():
            raise ConfigurationError(f"candidate grid expects NAME=VALUES items, got {item!r}")
        if key == "subsystem":
            subs = [s.strip() for s in val.split("+")]
            for s in subs:
                if s not in model.subsystem_names:
                    raise ConfigurationError(
                        f"candidate grid: unknown subsystem {s!r}; model {model.name} has "
                        f"{', '.join(model.subsystem_names)}"
                    )
        elif key == "kind":
            kinds = [k.strip().lower() for k in val.split("+")]
            for k in kinds:
                if k not in KINDS:
                    raise ConfigurationError(
                        f"candidate grid: kind must be one of {', '.join(KINDS)}, got {k!r}"
                    )
        elif key == "mode":
            try:
                modes = [int(x) for x in val.split("+")]
            except ValueError:
                raise ConfigurationError(f"candidate grid {item!r}: modes are integers") from None
        elif key in model.configuration:
            if key in grid:
                raise ConfigurationError(f"candidate grid: {key} is given twice")
            grid[key] = _angles(val.strip(), item)
        else:
            raise ConfigurationError(
                f"candidate grid: unknown name {key!r}; expected a configuration angle of model "
                f"{model.name} ({', '.join(model.configuration)}), subsystem, kind or mode"
            )
    if subs is None:
        subs = [
            s for s in model.subsystem_names if set(model.subsystem(s).configuration) <= set(grid)
        ]
        if not subs:
            raise ConfigurationError(
                "candidate grid: no subsystem's configuration is given ("
                + "; ".join(
                    f"{s}: {', '.join(model.subsystem(s).configuration) or 'none'}"
                    for s in model.subsystem_names
                )
                + ")"
            )
    out: list[Measurement] = []
    for s in subs:
        sub = model.subsystem(s)
        missing = [j for j in sub.configuration if j not in grid]
        if missing:
            raise ConfigurationError(
                f"candidate grid: the {s} subsystem needs angles for {', '.join(missing)} [deg]"
            )
        m = len(sub.coordinates) - sub.n_joints
        ms = list(range(1, m + 1)) if modes is None else modes
        for mode in ms:
            if not 1 <= mode <= m:
                raise ConfigurationError(
                    f"candidate grid: mode {mode} does not exist: the {s} subsystem has modes 1 to {m}"
                )
        for vals in itertools.product(*(grid[j] for j in sub.configuration)):
            cfg = {j: math.radians(v) for j, v in zip(sub.configuration, vals)}
            for kind in kinds:
                out.extend(Measurement(s, cfg, kind, k, 0.0, 0.0, False) for k in ms)
        if len(out) > MAX_CANDIDATES:
            raise ConfigurationError(
                f"candidate grid makes more than {MAX_CANDIDATES} rows; use a coarser STEP"
            )
    return tuple(out)


@dataclass(frozen=True)
class DesignChoice:
    """The chosen measurements and what they will determine.

    Parameters
    ----------
    rows : tuple of Measurement
        The chosen rows, with the predicted frequency and the sigma assumed [rad/s].
    std : dict
        Predicted standard deviation of each varied parameter [SI units] (inf: undetermined).
    log_det : float
        ``log det`` of the Fisher information of ``ln p`` [-].
    identifiable : bool
        Whether the chosen rows (and priors) determine every varied parameter.
    null_directions : list of dict
        The combinations ``{name: coefficient of d ln p}`` they cannot determine.
    candidates : int
        The number of candidate rows.
    """

    rows: tuple[Measurement, ...]
    std: dict[str, float]
    log_det: float
    identifiable: bool
    null_directions: list[dict[str, float]]
    candidates: int

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``flexmodel identify --design --json``.

        Returns
        -------
        dict
            ``rows`` (each with ``omega_rad_s`` predicted and ``sigma_rad_s``), ``std``,
            ``log_det``, ``identifiable``, ``null_directions``, ``candidates``.
        """
        return {
            "rows": [r.row() for r in self.rows],
            "std": self.std,
            "log_det": self.log_det,
            "identifiable": self.identifiable,
            "null_directions": self.null_directions,
            "candidates": self.candidates,
        }


def _logdet(F: np.ndarray) -> float:
    sign, ld = np.linalg.slogdet(F)
    return float(ld) if sign > 0 else -math.inf


def _information_rows(
    model: Model,
    candidates: Sequence[Measurement],
    params: Parameters,
    vary: Sequence[str],
    relative_sigma: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted frequencies and ``d r / d ln p`` of every candidate (zero rows where
    two frequencies coincide: such a configuration is never chosen)."""
    omega = np.zeros(len(candidates))
    rows = np.zeros((len(candidates), len(vary)))
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, c in enumerate(candidates):
        groups.setdefault(c.where, []).append(i)
    for idx in groups.values():
        probe = [
            Measurement(c.subsystem, c.config, c.kind, c.mode, 1.0, 1e-300, False, c.line)
            for c in (candidates[i] for i in idx)
        ]
        try:
            pred = predict(model, probe, params, vary)
        except ConfigurationError:
            continue
        omega[idx] = pred.omega
        rows[idx] = pred.dlog / (relative_sigma * pred.omega[:, None])
    return omega, rows


def design(
    model: Model,
    candidates: Sequence[Measurement],
    vary: Sequence[str],
    count: int,
    params: Parameters | None = None,
    priors: Mapping[str, Prior] | None = None,
    relative_sigma: float = DEFAULT_RELATIVE_SIGMA,
) -> DesignChoice:
    """Choose ``count`` candidate rows that determine ``vary`` best (D-optimal).

    Parameters
    ----------
    model : Model
        The model.
    candidates : sequence of Measurement
        The candidate rows (:func:`parse_candidates`).
    vary : sequence of str
        The parameters to identify.
    count : int
        How many rows to choose (>= 1, at most the number of candidates).
    params : Parameters, optional
        The parameters the design is for (default: the model's nominal values).
    priors : mapping of str to Prior, optional
        Gaussian priors (their information is added).
    relative_sigma : float, optional
        The relative standard deviation of a measured frequency [-].

    Returns
    -------
    DesignChoice
        The rows, the predicted standard deviations and the identifiability.

    Raises
    ------
    ConfigurationError
        If ``count`` is out of range or a name is unknown.
    """
    params = model.Params() if params is None else params
    priors = dict(priors or {})
    vary = tuple(vary)
    for nm in (*vary, *priors):
        if nm not in model.Params.NAMES:
            raise ConfigurationError(f"unknown parameter {nm!r} for model {model.name}")
    count = check_integer(count, "number of measurements --count", low=1, high=len(candidates))
    omega, rows = _information_rows(model, candidates, params, vary, relative_sigma)
    k = len(vary)
    pv = np.array([getattr(params, nm) for nm in vary])
    F0 = np.zeros((k, k))
    for j, nm in enumerate(vary):
        if nm in priors:
            F0[j, j] += (pv[j] / priors[nm].sd) ** 2
    ridge = 1e-10 * max(float(np.max(np.sum(rows**2, axis=1))), 1e-300)
    reg = F0 + ridge * np.eye(k)
    chosen: list[int] = []
    F = reg.copy()
    for _ in range(count):
        Finv = np.linalg.inv(F)
        gain = np.einsum("ij,jk,ik->i", rows, Finv, rows)
        gain[chosen] = -np.inf
        best = int(np.argmax(gain))
        chosen.append(best)
        F += np.outer(rows[best], rows[best])
    for _ in range(10):  # exchanges until none improves log det
        improved = False
        for pos in range(count):
            base = F - np.outer(rows[chosen[pos]], rows[chosen[pos]])
            cur = _logdet(F)
            Binv = np.linalg.inv(base)
            gain = np.einsum("ij,jk,ik->i", rows, Binv, rows)
            gain[chosen] = -np.inf
            best = int(np.argmax(gain))
            if _logdet(base) + math.log1p(gain[best]) > cur + 1e-12:
                chosen[pos] = best
                F = base + np.outer(rows[best], rows[best])
                improved = True
        if not improved:
            break
    J = np.vstack(
        [rows[chosen]] + [np.sqrt(F0[j, j]) * np.eye(k)[j : j + 1] for j in range(k) if F0[j, j]]
    )
    ident = identifiability(J, vary)
    log_std = np.sqrt(np.clip(np.diag(ident.covariance), 0, None))
    std = np.where(ident.undetermined, np.inf, pv * log_std)
    out_rows = tuple(
        Measurement(
            candidates[i].subsystem,
            candidates[i].config,
            candidates[i].kind,
            candidates[i].mode,
            float(omega[i]),
            float(relative_sigma * omega[i]),
            True,
            candidates[i].line,
        )
        for i in chosen
    )
    return DesignChoice(
        rows=out_rows,
        std={nm: float(v) for nm, v in zip(vary, std)},
        log_det=_logdet(J.T @ J),
        identifiable=ident.identifiable,
        null_directions=ident.null_directions,
        candidates=len(candidates),
    )
