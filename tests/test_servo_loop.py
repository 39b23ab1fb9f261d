"""The servo-loop plant of Eq. (13), one source under the design plant and the sensor plant.

The reference here is formed independently, in numbers: ``M``, ``K``, ``L`` of
``Subsystem.matrices``, the servo gains read from the parameters by name, the modal damping
from the clamped modes (``D22 = M22 Phi diag(2 zeta omega) Phi^T M22``, LAPACK), and
``M^-1`` by ``numpy.linalg.solve``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from conftest import MODEL, random_params

import flexmodel
from flexmodel.analysis.observability import servo_plant
from flexmodel.control.plant import design_plant
from flexmodel.core.errors import ConfigurationError
from flexmodel.core.servo_loop import servo_loop

ARM3 = flexmodel.load_model("arm3")


def _reference(sub, config, params, gains):  # type: ignore[no-untyped-def]
    """(A, B) of M q'' + (L Lambda L^T + diag(0, D22)) q' + K q = L Lambda u, on [q; q']."""
    mats = sub.matrices(config, params)
    M, K, L = mats["M"], mats["K"], mats["L"]
    nq, nj = M.shape[0], sub.n_joints
    lam = np.array([getattr(params, g) for g in gains])
    D = L @ np.diag(lam) @ L.T
    w2, phi = scipy.linalg.eigh(mats["K22"], mats["M22"])
    W = mats["M22"] @ phi
    D[nj:, nj:] += W @ np.diag(2 * sub.damping_ratio * np.sqrt(w2)) @ W.T
    A = np.block(
        [[np.zeros((nq, nq)), np.eye(nq)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]]
    )
    B = np.vstack([np.zeros((nq, nj)), np.linalg.solve(M, L * lam)])
    return A, B


def _arm3_params(rng: np.random.Generator):  # type: ignore[no-untyped-def]
    base = ARM3.Params()
    names = [n for n in ARM3.Params.NAMES if n != "g"]
    return base.with_values(
        {n: getattr(base, n) * float(np.exp(rng.uniform(-0.5, 0.5))) for n in names}
    )


CASES = [
    # (model, subsystem, damping ratio, servo gain names)
    (MODEL, "horizontal", 0.0, ["Lambda1"]),
    (MODEL, "horizontal", 0.05, ["Lambda1"]),
    (MODEL, "vertical", 0.05, ["Lambda2", "Lambda3"]),
    (ARM3, "horizontal", 0.0, ["Lambda1"]),
    (ARM3, "vertical", 0.0, ["Lambda2", "Lambda3", "Lambda4"]),
]


@pytest.mark.parametrize(("model", "name", "zeta", "gains"), CASES)
def test_design_and_sensor_plants_share_the_damped_servo_loop(model, name, zeta, gains):  # type: ignore[no-untyped-def]
    """At a random configuration and parameter set: the sensor plant's (A, B), and the design
    plant's [q; q'] block and command column, are the servo loop of Eq. (13) with the damping."""
    rng = np.random.default_rng(20261221)
    sub = model.subsystem(name, zeta)
    par = random_params(rng) if model is MODEL else _arm3_params(rng)
    cfg = dict(zip(sub.configuration, rng.uniform(-np.pi, np.pi, size=sub.d)))
    A_ref, B_ref = _reference(sub, cfg, par, gains)
    n, nj = A_ref.shape[0], sub.n_joints
    scale_a, scale_b = np.abs(A_ref).max(), np.abs(B_ref).max()

    A, B = servo_loop(sub, cfg, par)
    assert np.abs(A - A_ref).max() <= 1e-12 * scale_a
    assert np.abs(B - B_ref).max() <= 1e-12 * scale_b

    pl = servo_plant(sub, ["coord:" + sub.joints[0]], cfg, par)
    assert np.abs(pl["A"] - A_ref).max() <= 1e-12 * scale_a
    assert np.abs(pl["B"] - B_ref).max() <= 1e-12 * scale_b

    Ad, Bd = design_plant(sub, cfg, par)
    assert np.abs(Ad[:n, :n] - A_ref).max() <= 1e-12 * scale_a
    assert np.abs(Ad[:n, n:] - B_ref).max() <= 1e-12 * scale_b
    assert not Ad[n:].any()
    assert np.array_equal(Bd, np.vstack([np.zeros((n, nj)), np.eye(nj)]))


def test_damping_on_more_than_two_elastic_coordinates_is_refused_by_both_plants():
    """The symbolic modal damping exists up to two elastic coordinates: arm3's horizontal
    subsystem (three) with a damping ratio is a ConfigurationError on both paths alike."""
    sub = ARM3.subsystem("horizontal", 0.05)
    cfg = {"theta2": 0.3, "theta3": -0.4, "theta4": 1.0}
    with pytest.raises(ConfigurationError, match="2 elastic coordinates"):
        design_plant(sub, cfg)
    with pytest.raises(ConfigurationError, match="2 elastic coordinates"):
        servo_plant(sub, ["coord:theta1"], cfg)
