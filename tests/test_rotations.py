"""Rotations against scipy's rotation vectors (an independent implementation)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bracketalg.rotations import hat, rotation_exp


def test_batched_exponential_is_scipys_rotation_vector():
    rng = np.random.default_rng(3)
    w = np.concatenate([rng.normal(size=(20, 3)) * 2, rng.normal(size=(5, 3)) * 1e-10,
                        np.zeros((1, 3))])
    assert np.allclose(rotation_exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-12)
    for v in w[:3]:  # one vector at a time gives the same matrices
        assert np.allclose(rotation_exp(v), Rotation.from_rotvec(v).as_matrix(), atol=1e-12)


def test_hat_is_the_cross_product():
    rng = np.random.default_rng(4)
    u, v = rng.normal(size=(2, 7, 3))
    assert np.allclose(np.einsum("nij,nj->ni", hat(u), v), np.cross(u, v))
