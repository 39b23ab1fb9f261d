"""Small dense linear algebra the model's numbers share.

:func:`spd_inverse` is the stiffness from a compliance in numbers, as the
generated modules form it in SX (``spd_inverse`` there): the single
configuration (:meth:`~flexmodel.core.subsystem.Subsystem.matrices`) and the
batches (:func:`~flexmodel.numerics.batched_modes.batch_matrices`) take it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["spd_inverse"]


def spd_inverse(C: np.ndarray) -> np.ndarray:
    """Batched inverse of symmetric positive definite compliances, as the generated code forms it.

    ``inv(C)`` symmetrised, one Newton-Schulz step ``X (2 I - C X)``,
    symmetrised again (the generated modules' ``spd_inverse``, in numbers).

    Parameters
    ----------
    C : ndarray (..., n, n)
        Symmetric positive definite matrices (compliances [m/N]).

    Returns
    -------
    ndarray (..., n, n)
        Their inverses (stiffnesses [N/m]), symmetric.
    """
    X = np.linalg.inv(C)
    X = 0.5 * (X + np.swapaxes(X, -1, -2))
    eye = np.eye(C.shape[-1])
    X = X @ (2 * eye - C @ X)
    return 0.5 * (X + np.swapaxes(X, -1, -2))
