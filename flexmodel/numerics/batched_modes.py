"""Clamped modes over batches of configurations, with the eigenvector sign carried.

The per-mode controllability test needs the clamped mode shapes ``phi_i``
along a path (a cut of the torus, a joint-space segment).  Their sign is
arbitrary at each point; :func:`carry_sign` makes it continuous along the
path (no global convention is needed, and none that is continuous need exist
on the torus: docs/model.md).  :func:`signed_reaction` is the scan that
singular sets and crossings share: ``f[i, j] = M12 phi_i`` at path point
``j`` for a single-input subsystem, zero exactly where mode ``i`` is lost.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from flexmodel.core.linalg import spd_inverse
from flexmodel.core.model import Subsystem
from flexmodel.numerics.batch import BatchedFunction, batched

__all__ = [
    "matrices_function",
    "batch_matrices",
    "clamped_batch",
    "carry_sign",
    "signed_reaction",
    "spd_inverse",
]


def _flexible(sub: Subsystem) -> bool:
    """Whether K of ``sub`` is formed in numbers from the compiled compliance (m > 2)."""
    return sub.n_elastic > 2 and sub.compliance is not None


@cache
def matrices_function(sub: Subsystem) -> BatchedFunction:
    """Compiled batch evaluator theta -> [vec(M); vec(K)] of a subsystem.

    For more than two elastic coordinates the second part is ``vec(C22)``,
    the compliance, and :func:`batch_matrices` inverts it in numbers: the SX
    of ``K22`` holds the symbolic inverse of ``C22``, whose C code (~m^3
    operations and their temporaries) took gcc minutes at 16 segments.

    Parameters
    ----------
    sub : Subsystem
        The subsystem.

    Returns
    -------
    BatchedFunction
        ``theta -> [vec(M); vec(K)]`` (``vec(C22)`` for the second part when m > 2).
    """
    theta = ca.SX.sym("theta", len(sub.model.joints))
    p = ca.SX.sym("p", len(sub.model.Params.NAMES))
    if _flexible(sub):
        assert sub.compliance is not None
        second = sub.compliance(theta, p)
        tag = "MC"
    else:
        second = sub.K(theta, p)
        tag = "MK"
    out = ca.densify(ca.vertcat(ca.vec(sub.M(theta, p)), ca.vec(second)))
    return batched(ca.Function(f"{tag}_{sub.model.name}_{sub.name}", [theta, p], [out]))


def batch_matrices(
    sub: Subsystem, theta: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """M and K at the joint vectors ``theta`` (N, nj): arrays (N, n, n) (compiled).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    theta : ndarray (N, nj)
        Joint vectors [rad].
    p : ndarray
        The parameter vector (SI units).

    Returns
    -------
    M : ndarray (N, n, n)
        Mass matrices.
    K : ndarray (N, n, n)
        Stiffness matrices.
    """
    nq = len(sub.coordinates)
    out = matrices_function(sub).rows(np.atleast_2d(theta), p)
    N = out.shape[0]
    M = out[:, : nq * nq].reshape(N, nq, nq).transpose(0, 2, 1)
    if _flexible(sub):
        m, nj = sub.n_elastic, sub.n_joints
        C = out[:, nq * nq :].reshape(N, m, m).transpose(0, 2, 1)
        K = np.zeros((N, nq, nq))
        K[:, nj:, nj:] = spd_inverse(C)
        return M, K
    K = out[:, nq * nq :].reshape(N, nq, nq).transpose(0, 2, 1)
    return M, K


def clamped_batch(M22: np.ndarray, K22: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched generalised eigenproblem (K22, M22): (lam (N, m), phi (N, m, m)), ascending.

    Parameters
    ----------
    M22 : ndarray (N, m, m)
        Elastic mass blocks [kg].
    K22 : ndarray (N, m, m)
        Elastic stiffness blocks [N/m].

    Returns
    -------
    lam : ndarray (N, m)
        Eigenvalues ``omega^2`` [rad^2/s^2], ascending.
    phi : ndarray (N, m, m)
        Mass-normalised shapes.
    """
    L = np.linalg.cholesky(M22)
    Linv = np.linalg.inv(L)
    Kt = Linv @ K22 @ np.swapaxes(Linv, 1, 2)
    lam, V = np.linalg.eigh((Kt + np.swapaxes(Kt, 1, 2)) / 2)
    phi = np.swapaxes(Linv, 1, 2) @ V
    return lam, phi


def carry_sign(phi: np.ndarray, M22: np.ndarray) -> np.ndarray:
    """Flip eigenvectors along a path so that consecutive ones have M22-dot > 0.

    ``phi`` (N, m, m), columns = modes; vectorised: the sign of point j is the
    product of the signs of the consecutive dots up to j.

    Parameters
    ----------
    phi : ndarray (N, m, m)
        Eigenvectors along a path (columns: modes).
    M22 : ndarray (N, m, m)
        Elastic mass blocks [kg].

    Returns
    -------
    ndarray (N, m, m)
        The eigenvectors with their signs carried.
    """
    dots = np.einsum("jai,jab,jbi->ji", phi[1:], M22[1:], phi[:-1])
    sign = np.concatenate(
        [np.ones((1, phi.shape[2])), np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)]
    )
    return phi * sign[:, None, :]


def signed_reaction(
    sub: Subsystem, theta: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``f[i, j] = M12 phi_i`` along the path ``theta`` (N, nj), sign carried; and lam, phi.

    Single-input subsystems (``M12`` is a row).

    Parameters
    ----------
    sub : Subsystem
        The subsystem.
    theta : ndarray (N, nj)
        Joint vectors along the path [rad].
    p : ndarray
        The parameter vector (SI units).

    Returns
    -------
    f : ndarray (N, m)
        ``M12 phi_i`` [sqrt(kg) m].
    lam : ndarray (N, m)
        Clamped eigenvalues [rad^2/s^2].
    phi : ndarray (N, m, m)
        Clamped shapes, sign carried.
    """
    M, K = batch_matrices(sub, theta, p)
    nj = sub.n_joints
    M12, M22, K22 = M[:, :nj, nj:], M[:, nj:, nj:], K[:, nj:, nj:]
    lam, phi = clamped_batch(M22, K22)
    phi = carry_sign(phi, M22)
    f = np.einsum("ja,jai->ij", M12[:, 0, :], phi)
    return f, lam, phi
