"""Identifiability: what the singular values of a scaled Jacobian leave undetermined.

For ``J = d r / d ln p`` (the residuals normalised by their standard
deviations), the covariance of ``ln p`` is ``V diag(1/s^2) V^T`` over the
determined directions; a right singular vector with ``s < NULL_RTOL s_max``, or
with a standard deviation of ``ln p`` above :data:`MAX_LOG_STD` along it, is a
null direction: a combination of relative changes ``d ln p`` the data cannot
see.  The null space is reported in reduced row echelon form, so independent
combinations (every mass and stiffness scaled together; a parameter no
frequency depends on) come out separately.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["NULL_RTOL", "MAX_LOG_STD", "Identifiability", "identifiability"]

#: A singular value below this fraction of the largest one is a null direction [-].
NULL_RTOL = 1e-7

#: A direction whose standard deviation of ``ln p`` exceeds this is not determined [-].
MAX_LOG_STD = 1.0


@dataclass(frozen=True)
class Identifiability:
    """The singular values of a scaled Jacobian and what they leave undetermined.

    Parameters
    ----------
    singular_values : ndarray
        Descending [-].
    covariance : ndarray (k, k)
        Covariance of ``ln p`` over the determined directions [-].
    null_directions : list of dict
        Each ``{name: coefficient}`` of ``d ln p`` (largest magnitude 1, positive), the
        names with a coefficient above 1e-6 in magnitude.
    undetermined : ndarray of bool (k,)
        The parameters that take part in a null direction.
    """

    singular_values: np.ndarray
    covariance: np.ndarray
    null_directions: list[dict[str, float]]
    undetermined: np.ndarray

    @property
    def identifiable(self) -> bool:
        """Whether no direction is undetermined."""
        return not self.null_directions


def identifiability(J: np.ndarray, names: Sequence[str], scale: float = 1.0) -> Identifiability:
    """Singular values, covariance and null directions of ``J = d r / d ln p``.

    Parameters
    ----------
    J : ndarray (n, k)
        The Jacobian of the normalised residuals with respect to ``ln p`` [-].
    names : sequence of str
        The parameters (columns).
    scale : float, optional
        The residual variance the covariance is multiplied by [-].

    Returns
    -------
    Identifiability
        The singular values, the covariance of ``ln p`` and the null directions.
    """
    k = len(names)
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    s_all = np.zeros(k)
    s_all[: len(s)] = s
    smax = s_all[0] if k else 0.0
    with np.errstate(divide="ignore"):
        log_std = math.sqrt(scale) / s_all
    null = (s_all <= NULL_RTOL * smax) | (log_std > MAX_LOG_STD)
    keep = ~null
    V = Vt.T
    cov = (V[:, keep] / s_all[keep] ** 2) @ V[:, keep].T * scale
    dirs: list[dict[str, float]] = []
    undetermined = np.zeros(k, bool)
    for v in _echelon(V[:, null].T):
        v = v / v[np.argmax(np.abs(v))]
        part = np.abs(v) > 1e-6
        undetermined |= part
        dirs.append({names[int(i)]: float(v[i]) for i in np.flatnonzero(part)})
    return Identifiability(s_all, cov, dirs, undetermined)


def _echelon(N: np.ndarray) -> list[np.ndarray]:
    """A basis of the row space of ``N`` in reduced row echelon form (sparse, readable).

    A null space of dimension two (every mass and stiffness scaled together, and a
    parameter no frequency depends on) is then reported as those two directions,
    not as two arbitrary mixtures of them.
    """
    A = np.array(N, float)
    rows, cols = A.shape
    r = 0
    for c in range(cols):
        if r == rows:
            break
        piv = r + int(np.argmax(np.abs(A[r:, c])))
        if abs(A[piv, c]) < 1e-8:
            continue
        A[[r, piv]] = A[[piv, r]]
        A[r] /= A[r, c]
        for i in range(rows):
            if i != r:
                A[i] -= A[i, c] * A[r]
        r += 1
    A[np.abs(A) < 1e-9] = 0.0
    return [A[i] for i in range(r)]
