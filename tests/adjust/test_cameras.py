"""Cameras: projection Jacobians against finite differences, SO(3) right Jacobian,
triangulation, similarity alignment against a known transform."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bracketalg.adjust.cameras import align_similarity, project, triangulate
from bracketalg.rotations import right_jacobian, rotation_exp

K = np.array([[900.0, 0, 640], [0, 900.0, 480], [0, 0, 1]])


def test_rotation_exp_is_scipys_rotation_vector():
    rng = np.random.default_rng(0)
    for _ in range(5):
        w = rng.normal(size=3)
        assert np.allclose(rotation_exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-12)


def test_right_jacobian_linearises_the_exponential():
    rng = np.random.default_rng(1)
    w, d = rng.normal(size=3), 1e-6 * rng.normal(size=3)
    lhs = rotation_exp(w + d)
    rhs = rotation_exp(w) @ rotation_exp(right_jacobian(w) @ d)
    assert np.abs(lhs - rhs).max() < 1e-10


def test_projection_jacobians_equal_finite_differences():
    rng = np.random.default_rng(2)
    R = Rotation.from_rotvec(rng.normal(size=3) * 0.3).as_matrix()
    C = np.array([0.5, -0.2, -8.0])
    X = rng.normal(size=(4, 3)) + R.T @ np.array([0, 0, 1.0]) * 8 + C
    pix, dX, dW, dC = project(K, R, C, X, jacobians=True)
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fdX = (project(K, R, C, X + e) - project(K, R, C, X - e)) / (2 * h)
        fdC = (project(K, R, C + e, X) - project(K, R, C - e, X)) / (2 * h)
        fdW = (project(K, rotation_exp(e) @ R, C, X)
               - project(K, rotation_exp(-e) @ R, C, X)) / (2 * h)
        assert np.allclose(dX[:, :, j], fdX, atol=1e-4)
        assert np.allclose(dC[:, :, j], fdC, atol=1e-4)
        assert np.allclose(dW[:, :, j], fdW, atol=1e-3)


def test_triangulation_recovers_a_point_from_noise_free_views():
    X = np.array([1.0, 2.0, 3.0])
    Cs = [np.array([0.0, 0, -10]), np.array([5.0, 0, -9]), np.array([-4.0, 3, -9])]
    Rs = []
    for C in Cs:
        z = (X - C) / np.linalg.norm(X - C)
        x = np.cross([0, 1.0, 0], z)
        x /= np.linalg.norm(x)
        Rs.append(np.array([x, np.cross(z, x), z]))
    pix = np.vstack([project(K, R, C, X) for R, C in zip(Rs, Cs, strict=True)])
    assert np.allclose(triangulate([K] * 3, Rs, Cs, pix), X, atol=1e-9)


def test_similarity_alignment_recovers_a_known_transform():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(10, 3))
    Q = Rotation.from_rotvec([0.3, -1.0, 0.4]).as_matrix()
    B = 0.7 * A @ Q.T + np.array([1.0, -2.0, 3.0])
    s, Q2, b = align_similarity(A, B)
    assert np.isclose(s, 0.7) and np.allclose(Q2, Q) and np.allclose(b, [1.0, -2.0, 3.0])
