"""Parameter identification from measured vibration frequencies.

Weighted least squares on the frequencies of :func:`identify`: the residual of
measured mode ``i`` is ``(omega_model_i - omega_i) / sigma_i`` (the relative
residual ``omega_model / omega - 1`` divided by the relative standard deviation
``sigma / omega``), of a Gaussian prior ``(p - mu) / sd``.  The unknowns are the
logarithms of the varied parameters (they stay positive), and the Jacobian is
exact: ``d omega / d ln p = p d omega / d p`` from
:func:`flexmodel.analysis.sensitivity.frequency_sensitivities` (the eigenvalue
derivatives ``phi^T (dK - lambda dM) phi`` of the CasADi Jacobians of ``M`` and
``K``).  The solver is Gauss-Newton with Levenberg-Marquardt damping on the
truncated singular value decomposition of that Jacobian, so a direction the
data cannot determine is never moved: its estimate stays the start's (or the
prior's, which then determines it).

Mode matching: measured mode ``k`` of a kind is the model's ``k``-th frequency
of that kind (ascending), at every iteration; an assignment is *ambiguous*
when another model mode of that kind lies within :data:`AMBIGUITY_SIGMAS`
standard deviations of the measured frequency.

Uncertainty and identifiability come from the singular values ``s`` of the
scaled Jacobian at the optimum
(:func:`flexmodel.studies.identifiability.identifiability`): the covariance of
``ln p`` is ``V diag(1/s^2) V^T`` (times the residual variance when no row
gives its sigma), and a right singular vector with ``s < NULL_RTOL s_max`` or
a standard deviation of ``ln p`` above :data:`MAX_LOG_STD` along it is a null
direction: a combination of relative changes ``d ln p`` the data cannot see.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexmodel.analysis.sensitivity import frequency_sensitivities
from flexmodel.core.errors import ConfigurationError, NumericalError, ParameterError
from flexmodel.core.model import Model
from flexmodel.core.params import Parameters
from flexmodel.studies.identifiability import NULL_RTOL, identifiability
from flexmodel.studies.measurements import Measurement

__all__ = [
    "AMBIGUITY_SIGMAS",
    "Prior",
    "Prediction",
    "IdentifyResult",
    "predict",
    "identify",
]

#: A mode assignment is ambiguous when another model mode lies within this many sigma.
AMBIGUITY_SIGMAS = 3.0

#: Iteration limit and step tolerance (in ``ln p``) of the Gauss-Newton iteration.
MAX_ITERATIONS = 100
STEP_TOL = 1e-11

#: A note says so when the reduced chi-square of the given sigmas exceeds this [-].
CHI2_WARN = 9.0

#: Converged when a full Gauss-Newton step would lower the cost by less than this (relative).
DECREASE_TOL = 1e-16


@dataclass(frozen=True)
class Prior:
    """A Gaussian prior on one parameter: ``value`` +- ``sd`` [its SI unit].

    Parameters
    ----------
    value : float
        The prior mean, > 0.
    sd : float
        Its standard deviation, > 0.
    """

    value: float
    sd: float


@dataclass(frozen=True)
class Prediction:
    """The model's frequencies at the measured rows and their log-derivatives.

    Parameters
    ----------
    omega : ndarray (n,)
        The model frequency matched to each row [rad/s].
    dlog : ndarray (n, k)
        ``d omega / d ln p`` of each row for each varied parameter [rad/s].
    ambiguous : ndarray of bool (n,)
        Whether another model mode of the row's kind lies within
        :data:`AMBIGUITY_SIGMAS` sigma of the measured frequency.
    """

    omega: np.ndarray
    dlog: np.ndarray
    ambiguous: np.ndarray


def predict(
    model: Model, rows: Sequence[Measurement], params: Parameters, names: Sequence[str]
) -> Prediction:
    """The model's frequency of each measured row and its derivatives.

    Parameters
    ----------
    model : Model
        The model.
    rows : sequence of Measurement
        The measured rows.
    params : Parameters
        The parameters.
    names : sequence of str
        The varied parameters.

    Returns
    -------
    Prediction
        Frequencies [rad/s], ``d omega / d ln p`` [rad/s] and the ambiguity flags.

    Raises
    ------
    ConfigurationError
        If two model frequencies of a kind coincide at a measured configuration.
    """
    n, k = len(rows), len(names)
    omega, dlog, amb = np.zeros(n), np.zeros((n, k)), np.zeros(n, bool)
    pv = np.array([getattr(params, nm) for nm in names])
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, r in enumerate(rows):
        groups.setdefault(r.where, []).append(i)
    for idx in groups.values():
        r0 = rows[idx[0]]
        sub = model.subsystem(r0.subsystem)
        try:
            s = frequency_sensitivities(sub, dict(r0.config), params)
        except ConfigurationError as exc:
            angles = ", ".join(f"{j} = {math.degrees(v):g} deg" for j, v in r0.config.items())
            raise ConfigurationError(
                f"the {r0.subsystem} subsystem at {angles or 'its configuration'} "
                f"(line {r0.line}): {exc}"
            ) from None
        for i in idx:
            r = rows[i]
            w = s["omega"][r.kind]
            omega[i] = w[r.mode - 1]
            dlog[i] = [s[r.kind][nm][r.mode - 1] for nm in names]
            others = np.delete(w, r.mode - 1)
            amb[i] = bool(np.any(np.abs(others - r.omega) <= AMBIGUITY_SIGMAS * r.sigma))
    return Prediction(omega, dlog * pv, amb)


@dataclass(frozen=True)
class IdentifyResult:
    """The identified parameters, their uncertainty and the fit.

    Parameters
    ----------
    names : tuple of str
        The varied parameters.
    estimates : dict
        ``{name: value}`` [SI units].
    std : dict
        ``{name: standard deviation}`` [SI units]; infinite for a parameter in a null
        direction.
    correlation : ndarray (k, k)
        The correlation matrix (NaN in the rows of undetermined parameters).
    identifiable : bool
        Whether the data (and priors) determine every varied parameter.
    null_directions : list of dict
        ``{name: coefficient of d ln p}`` of each combination the data cannot determine.
    singular_values : ndarray
        Of the scaled Jacobian at the optimum [-].
    residuals : list of dict
        Each row with ``model_rad_s``, ``normalised`` (residual / sigma) and ``ambiguous``.
    cost : float
        Half the sum of squared normalised residuals (priors included) [-].
    iterations : int
        Gauss-Newton iterations.
    params : Parameters
        The full parameter set at the optimum.
    sigma_scale : float
        The residual variance the covariance was scaled by (1: the given sigmas).
    notes : tuple of str
        What the user should know (undetermined estimates, ambiguous modes).
    """

    names: tuple[str, ...]
    estimates: dict[str, float]
    std: dict[str, float]
    correlation: np.ndarray
    identifiable: bool
    null_directions: list[dict[str, float]]
    singular_values: np.ndarray
    residuals: list[dict[str, Any]]
    cost: float
    iterations: int
    params: Parameters
    sigma_scale: float = 1.0
    notes: tuple[str, ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        """The result as the JSON object of ``flexmodel identify --json``.

        Returns
        -------
        dict
            ``estimates``, ``std``, ``correlation``, ``identifiable``, ``null_directions``,
            ``singular_values``, ``residuals``, ``cost``, ``iterations``, ``sigma_scale``,
            ``notes`` (infinities and NaN become null).
        """
        return {
            "estimates": self.estimates,
            "std": self.std,
            "correlation": self.correlation,
            "identifiable": self.identifiable,
            "null_directions": self.null_directions,
            "singular_values": self.singular_values,
            "residuals": self.residuals,
            "cost": self.cost,
            "iterations": self.iterations,
            "sigma_scale": self.sigma_scale,
            "notes": list(self.notes),
        }


def _residuals(
    model: Model,
    rows: Sequence[Measurement],
    base: Parameters,
    names: Sequence[str],
    x: np.ndarray,
    priors: Mapping[str, Prior],
) -> tuple[np.ndarray, np.ndarray, Prediction, Parameters]:
    params = base.with_values(dict(zip(names, np.exp(x).tolist())))
    pred = predict(model, rows, params, names)
    meas = np.array([r.omega for r in rows])
    sig = np.array([r.sigma for r in rows])
    res = [(pred.omega - meas) / sig]
    jac = [pred.dlog / sig[:, None]]
    pv = np.exp(x)
    for j, nm in enumerate(names):
        if nm in priors:
            pr = priors[nm]
            res.append(np.array([(pv[j] - pr.value) / pr.sd]))
            row = np.zeros((1, len(names)))
            row[0, j] = pv[j] / pr.sd
            jac.append(row)
    return np.concatenate(res), np.vstack(jac), pred, params


def _check_inputs(
    model: Model,
    rows: Sequence[Measurement],
    vary: Sequence[str],
    start: Mapping[str, float],
    priors: Mapping[str, Prior],
) -> None:
    names = model.Params.NAMES
    if not vary:
        raise ParameterError("identify needs at least one parameter to vary")
    for what, keys in (("vary", vary), ("start", start), ("prior", priors)):
        for nm in keys:
            if nm not in names:
                raise ParameterError(
                    f"unknown parameter {nm!r} in {what} for model {model.name}; "
                    f"known: {', '.join(names)}"
                )
    if len(set(vary)) != len(vary):
        raise ParameterError(f"a parameter is repeated in vary: {', '.join(vary)}")
    for what, keys in (("start", start), ("prior", priors)):
        for nm in keys:
            if nm not in vary:
                raise ParameterError(f"{what} {nm} is not a varied parameter ({', '.join(vary)})")
    for nm, pr in priors.items():
        unit = model.Params.UNITS[nm]
        if not (math.isfinite(pr.value) and pr.value > 0):
            raise ParameterError(f"the prior value of {nm} must be > 0 [{unit}], got {pr.value}")
        if not (math.isfinite(pr.sd) and pr.sd > 0):
            raise ParameterError(f"the prior sd of {nm} must be > 0 [{unit}], got {pr.sd}")
    if not rows:
        raise ConfigurationError("identify needs at least one measured frequency")


def identify(
    model: Model,
    measurements: Sequence[Measurement],
    vary: Sequence[str],
    start: Mapping[str, float] | None = None,
    priors: Mapping[str, Prior] | None = None,
    params: Parameters | None = None,
) -> IdentifyResult:
    """Fit the parameters ``vary`` to measured frequencies (weighted least squares).

    Parameters
    ----------
    model : Model
        The model.
    measurements : sequence of Measurement
        The measured modes (:func:`flexmodel.studies.measurements.read_measurements`).
    vary : sequence of str
        The parameters to identify (> 0 each).
    start : mapping of str to float, optional
        Start values of some varied parameters [SI units] (default: ``params``' values).
    priors : mapping of str to Prior, optional
        Gaussian priors on some varied parameters.
    params : Parameters, optional
        The other parameters and the default start (default: the model's nominal values).

    Returns
    -------
    IdentifyResult
        Estimates, standard deviations, correlations, identifiability and the fit.

    Raises
    ------
    ParameterError
        If a name is unknown, not varied or repeated, or a start or prior is not positive.
    ConfigurationError
        If there is no measurement, or two model frequencies coincide at a measured row.
    NumericalError
        If the iteration does not converge.
    """
    start = dict(start or {})
    priors = dict(priors or {})
    vary = tuple(vary)
    _check_inputs(model, measurements, vary, start, priors)
    base = (model.Params() if params is None else params).with_values(start)
    x = np.log([getattr(base, nm) for nm in vary])
    if not np.all(np.isfinite(x)):
        zero = [nm for nm in vary if getattr(base, nm) <= 0]
        raise ParameterError(f"a varied parameter must start > 0: {', '.join(zero)} is 0")
    r, J, pred, cur = _residuals(model, measurements, base, vary, x, priors)
    cost = 0.5 * float(r @ r)
    lam, it, converged = 0.0, 0, False
    while it < MAX_ITERATIONS:
        it += 1
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        keep = s > NULL_RTOL * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
        g = U.T @ r
        # the Gauss-Newton model's decrease of the full step: negligible at the optimum
        gain = 0.5 * float(np.sum(np.where(keep, g, 0.0) ** 2))
        if gain <= DECREASE_TOL * max(cost, 1.0):
            converged = True
            break
        accepted = False
        for _ in range(40):
            d = np.where(keep, s / (s**2 + lam * s[0] ** 2 + 1e-300), 0.0)
            step = -(Vt.T @ (d * g))
            big = np.max(np.abs(step)) if step.size else 0.0
            if big > 1.0:  # at most a factor e per iteration
                step /= big
            try:
                r2, J2, pred2, cur2 = _residuals(model, measurements, base, vary, x + step, priors)
            except (ParameterError, ConfigurationError):  # out of range, or modes coincide: damp
                lam = max(4 * lam, 1e-6)
                continue
            cost2 = 0.5 * float(r2 @ r2)
            if cost2 <= cost * (1 + 1e-14):
                x, r, J, pred, cur = x + step, r2, J2, pred2, cur2
                cost, accepted = cost2, True
                lam = lam / 4 if lam > 1e-9 else 0.0
                break
            lam = max(4 * lam, 1e-6)
        if not accepted:
            converged = _stationary(J, r)
            break
        if step.size and np.max(np.abs(step)) < STEP_TOL:
            converged = True
            break
    if not converged:
        raise NumericalError(
            f"the fit of {', '.join(vary)} did not converge in {it} iterations "
            f"(cost {cost:.6g}); try another --start or a prior"
        )
    return _result(model, measurements, vary, x, r, J, pred, cur, cost, it, priors)


def _stationary(J: np.ndarray, r: np.ndarray) -> bool:
    """Whether the gradient is negligible: no damped step decreases the cost any more."""
    g = J.T @ r
    scale = float(np.linalg.norm(J, ord=2)) * max(float(np.linalg.norm(r)), 1.0)
    return bool(np.linalg.norm(g) <= 1e-8 * scale)


def _result(
    model: Model,
    rows: Sequence[Measurement],
    vary: tuple[str, ...],
    x: np.ndarray,
    r: np.ndarray,
    J: np.ndarray,
    pred: Prediction,
    params: Parameters,
    cost: float,
    it: int,
    priors: Mapping[str, Prior],
) -> IdentifyResult:
    n, k = len(rows), len(vary)
    scale = 1.0
    given = any(row.sigma_given for row in rows)
    dof = n + len(priors) - k
    if not given and dof > 0:
        scale = 2 * cost / dof
    ident = identifiability(J, vary, scale)
    pv = np.exp(x)
    log_std = np.sqrt(np.clip(np.diag(ident.covariance), 0, None))
    std = np.where(ident.undetermined, np.inf, pv * log_std)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = ident.covariance / np.outer(log_std, log_std)
    corr[ident.undetermined, :] = np.nan
    corr[:, ident.undetermined] = np.nan
    residuals = []
    for i, row in enumerate(rows):
        d = row.row()
        d.update(
            line=row.line,
            model_rad_s=float(pred.omega[i]),
            normalised=float(r[i]),
            ambiguous=bool(pred.ambiguous[i]),
        )
        residuals.append(d)
    notes = []
    for dvec in ident.null_directions:
        comb = " + ".join(f"{c:.3g} d ln {nm}" for nm, c in dvec.items())
        notes.append(
            f"the data cannot determine {comb}: the estimates along it are the start's"
            + (" and the priors'" if priors else "")
        )
    if given and dof > 0 and 2 * cost / dof > CHI2_WARN:
        notes.append(
            f"the residuals are {math.sqrt(2 * cost / dof):.3g} times the sigmas (rms): the "
            "sigmas are too small, a mode is assigned wrongly, or the model lacks something"
        )
    amb = [row.line or i + 1 for i, row in enumerate(rows) if pred.ambiguous[i]]
    if amb:
        notes.append(
            "ambiguous mode assignment (another model mode within "
            f"{AMBIGUITY_SIGMAS:g} sigma) at rows on lines {', '.join(map(str, amb))}"
        )
    return IdentifyResult(
        names=vary,
        estimates={nm: float(v) for nm, v in zip(vary, pv)},
        std={nm: float(v) for nm, v in zip(vary, std)},
        correlation=corr,
        identifiable=ident.identifiable,
        null_directions=ident.null_directions,
        singular_values=ident.singular_values,
        residuals=residuals,
        cost=cost,
        iterations=it,
        params=params,
        sigma_scale=scale,
        notes=tuple(notes),
    )
