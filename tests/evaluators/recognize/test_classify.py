"""Khachiyan's ellipsoid against known ellipses; flat clouds."""

from __future__ import annotations

import numpy as np

from bracketalg.evaluators.recognize import (
    class_ellipsoid,
    khachiyan_ellipsoid,
)

SEED = 20261214


def test_khachiyan_recovers_a_sampled_ellipse():
    """Points covering an ellipse's boundary (plus interior points): the minimum-volume
    enclosing ellipsoid is that ellipse."""
    rng = np.random.default_rng(SEED)
    L = np.array([[3.0, 0.0], [1.0, 0.5]])
    c0 = np.array([2.0, -1.0])
    u = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    circle = np.stack([np.cos(u), np.sin(u)], 1)
    inner = rng.uniform(-0.5, 0.5, (40, 2))
    P = np.vstack([circle, inner]) @ L.T + c0
    c, A = khachiyan_ellipsoid(P, tol=1e-7)
    A0 = np.linalg.inv(L @ L.T)
    assert np.allclose(c, c0, atol=1e-3)
    assert np.allclose(A, A0, rtol=1e-2, atol=1e-3)
    assert np.all(np.einsum("ij,jk,ik->i", P - c, A, P - c) <= 1 + 1e-9)


def test_flat_cloud_ellipsoid_encloses_and_is_full_dimensional():
    rng = np.random.default_rng(SEED)
    P = np.zeros((30, 3))
    P[:, :2] = rng.normal(size=(30, 2))
    c, A = class_ellipsoid(P, floor=0.01)
    assert np.all(np.einsum("ij,jk,ik->i", P - c, A, P - c) <= 1 + 1e-9)
    assert np.linalg.eigvalsh(A).min() > 0
    # a single point: a ball of radius floor
    c1, A1 = class_ellipsoid(P[:1], floor=0.5)
    assert np.allclose(c1, P[0]) and np.allclose(A1, 4 * np.eye(3))
