"""3D pose (thesis chapter 5): every estimate is checked against the KNOWN random rotation,
translation and scale applied to a shape, with part of the surface missing; symmetric objects
against their symmetry groups (a superquadric's four half turns, a torus' axis)."""

from __future__ import annotations

import numpy as np
import pytest
from skimage import measure

from bracketalg.datasets import MissingDependencyError, cgal_mesh
from bracketalg.errors import InputError
from bracketalg.evaluators import estimate_pose, fit_implicit
from bracketalg.evaluators.pose3d import (
    Pose3D,
    estimate_pose_3d,
    form_covariant,
    prepare_surface_model,
    rotation_angle,
)

SEED = 20


def random_rotation(rng) -> np.ndarray:
    """Uniform random rotation (unit quaternion)."""
    w, x, y, z = (q := rng.normal(size=4)) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def superquadric(n, rng, axes=(3.0, 2.0, 1.5), e=4.0):
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u / (np.sum(np.abs(u) ** e, axis=1) ** (1 / e))[:, None] * axes


def torus(n, rng, R=2.0, r=0.7):
    a, b = rng.uniform(0, 2 * np.pi, (2, n))
    return np.c_[(R + r * np.cos(b)) * np.cos(a), (R + r * np.cos(b)) * np.sin(a), r * np.sin(b)]


def blob_mesh_vertices():
    """Vertices of a triangle mesh (marching cubes) of an asymmetric closed surface."""
    g = np.linspace(-2, 2, 48)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    F = (X / 1.6) ** 2 + (Y / 1.1) ** 2 + (Z / 0.9) ** 2 + 0.4 * X * Y * Z + 0.3 * X**2 * Y \
        + 0.2 * Z**3 - 1
    verts, _faces, _n, _v = measure.marching_cubes(F, 0.0, spacing=(g[1] - g[0],) * 3)
    return verts - 2.0


def cut_cap(points, fraction, rng):
    """Remove the ``fraction`` of the points farthest along a random direction."""
    d = rng.normal(size=3)
    proj = points @ (d / np.linalg.norm(d))
    return points[proj < np.quantile(proj, 1 - fraction)]


@pytest.fixture(scope="module")
def blob():
    rng = np.random.default_rng(SEED)
    verts = blob_mesh_vertices()
    pick = rng.permutation(len(verts))
    return verts[pick[:2000]], verts[pick[2000:4000]]  # model and data share no vertex


@pytest.mark.parametrize("degree", [2, 4])
def test_mesh_pose_with_a_tenth_of_the_surface_missing(blob, degree):
    rng = np.random.default_rng(SEED + degree)
    model_pts, other = blob
    model = prepare_surface_model(model_pts, degree)
    for _ in range(4):
        R, t = random_rotation(rng), rng.normal(size=3) * 5
        data = cut_cap(other, 0.10, rng) @ R.T + t
        pose = estimate_pose_3d(model, data, degree=degree)
        assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1.0
        assert np.linalg.norm(pose.translation - t) < 0.02
        assert pose.reliable and pose.margin > 0.5 and pose.equivalent == ()
        assert pose.symmetry_axis is None


def test_similarity_and_polynomial_only(blob):
    rng = np.random.default_rng(SEED)
    model_pts, other = blob
    R, t, s = random_rotation(rng), np.array([1.0, -2.0, 0.5]), 1.7
    pose = estimate_pose_3d(model_pts, s * cut_cap(other, 0.1, rng) @ R.T + t, "similarity")
    assert abs(pose.scale - s) < 0.01 * s
    assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1.0
    # exactly transformed polynomials (a 3L fit scales like the distance): closed form only
    f = fit_implicit(model_pts, 4, c=0.1)
    g = f.transformed(s * R, t) * s
    pose = estimate_pose_3d(f, g, "similarity")
    assert not pose.refined
    assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1e-6
    assert np.allclose(pose.translation, t, atol=1e-6) and abs(pose.scale - s) < 1e-9


def test_superquadric_reports_its_four_equivalent_poses():
    """The box-like superquadric with three different axes is symmetric under the half turns
    about its axes (and nothing else): the pose and its equivalents are the true rotation
    composed with each of the four, once."""
    rng = np.random.default_rng(SEED + 1)
    model = prepare_surface_model(superquadric(2000, rng), 4)
    group = [np.diag(d) for d in ([1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1])]
    for _ in range(3):
        R = random_rotation(rng)
        data = cut_cap(superquadric(2000, rng), 0.1, rng) @ R.T + rng.normal(size=3)
        pose = estimate_pose_3d(model, data)
        found = (pose.rotation, *pose.equivalent)
        assert len(found) == 4 and pose.reliable
        matched = sorted(int(np.argmin([rotation_angle(Q.T @ R @ S) for S in group]))
                         for Q in found)
        assert matched == [0, 1, 2, 3]
        assert min(np.degrees(rotation_angle(pose.rotation.T @ R @ S)) for S in group) < 1.0


def test_torus_reports_its_axis():
    rng = np.random.default_rng(SEED + 2)
    model_pts = torus(2000, rng)
    model = prepare_surface_model(model_pts, 4)
    assert model.axis is not None and abs(model.axis[2]) > 0.999
    R, t = random_rotation(rng), rng.normal(size=3)
    data = cut_cap(torus(2000, rng), 0.1, rng) @ R.T + t
    pose = estimate_pose_3d(model, data)
    assert abs(pose.symmetry_axis @ (R @ [0.0, 0.0, 1.0])) > np.cos(np.radians(1.0))
    # the rotation about the axis is arbitrary, but the pose maps the model's centre (the
    # origin) onto the data's, and the model onto the data
    assert np.linalg.norm(pose.apply(np.zeros((1, 3)))[0] - t) < 0.02
    assert pose.residual < 0.01


def test_partial_overlap_with_foreign_points(blob):
    """Data that is a part of the model plus 15% points of something else."""
    rng = np.random.default_rng(SEED + 3)
    model_pts, other = blob
    R, t = random_rotation(rng), rng.normal(size=3)
    part = cut_cap(other, 0.25, rng)
    clutter = rng.uniform(-1, 1, size=(len(part) // 6, 3)) * [0.05, 1.0, 1.0] + [3.0, 0, 0]
    data = np.vstack([part, clutter]) @ R.T + t
    pose = estimate_pose_3d(model_pts, data)
    assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1.0


def test_dispatch_and_bad_input(blob):
    model_pts, other = blob
    assert isinstance(estimate_pose(model_pts, other, degree=2), Pose3D)
    with pytest.raises(InputError, match="3D pose supports"):
        estimate_pose(model_pts, other, group="affine")
    with pytest.raises(InputError, match="unknown 3D group"):
        estimate_pose_3d(model_pts, other, "nonuniform")
    f2, f4 = fit_implicit(model_pts, 2), fit_implicit(model_pts, 4)
    with pytest.raises(InputError, match="same degree"):
        estimate_pose_3d(f2, f4)
    with pytest.raises(InputError, match=r"\(N, 3\)"):
        estimate_pose_3d(model_pts, other[:, :2])


def test_form_covariant_rotates_with_the_surface():
    """M(f o R^T) = R M(f) R^T, for a random quartic (oracle: the composed polynomial)."""
    rng = np.random.default_rng(SEED)
    f = fit_implicit(superquadric(400, rng), 4)
    R = random_rotation(rng)
    g = f.transformed(R, np.zeros(3))
    assert np.allclose(form_covariant(g), R @ form_covariant(f) @ R.T, atol=1e-9)


def test_cgal_elephant_mesh():
    """CGAL's elephant (``apt-get install libcgal-demo``): the two halves of its vertices as
    model and data, 10% cut off, random rotations; not symmetric."""
    try:
        verts = cgal_mesh("elephant")
    except MissingDependencyError as exc:
        pytest.skip(str(exc))
    rng = np.random.default_rng(SEED + 4)
    pick = rng.permutation(len(verts))
    half = len(verts) // 2
    model = prepare_surface_model(verts[pick[:half]], 4)
    for _ in range(3):
        R, t = random_rotation(rng), rng.normal(size=3)
        pose = estimate_pose_3d(model, cut_cap(verts[pick[half:]], 0.1, rng) @ R.T + t)
        assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1.0
        assert pose.reliable and pose.equivalent == () and pose.symmetry_axis is None


def test_noisy_partial_mesh(blob):
    """Gaussian noise of 0.5% of the radius on the data, 10% missing."""
    rng = np.random.default_rng(SEED + 5)
    model_pts, other = blob
    size = np.sqrt(np.mean(np.sum((other - other.mean(axis=0)) ** 2, axis=1)))
    R, t = random_rotation(rng), rng.normal(size=3)
    part = cut_cap(other, 0.1, rng)
    data = (part + rng.normal(size=part.shape) * 0.005 * size) @ R.T + t
    pose = estimate_pose_3d(model_pts, data)
    assert np.degrees(rotation_angle(pose.rotation.T @ R)) < 1.0 and pose.reliable


def test_fitted_surfaces_only_degree_2_and_4(blob):
    """Pose between two fitted surfaces, no points (similarity).  A quadric is symmetric under
    the half turns about its axes: the four poses are reported and the true rotation is one of
    them, every one mapping the model's centre onto the data's (thesis (4.2)); a quartic of
    the asymmetric mesh gives the rotation itself.  Exactly transformed fits (a 3L fit scales
    like the distance) are recovered to 1e-4 degrees; fits of another sampling within 1 degree
    (quadric) and 5 degrees (quartic: the closed form without any refinement)."""
    from bracketalg.evaluators.fitting import quadric_center

    rng = np.random.default_rng(SEED + 6)
    model_pts, other = blob
    for degree, bound in ((2, 1.0), (4, 5.0)):
        f = fit_implicit(model_pts, degree, c=0.1)
        R, t, s = random_rotation(rng), rng.normal(size=3), 1.3
        for g, tol in ((f.transformed(s * R, t) * s, 1e-4),
                       (fit_implicit(s * other @ R.T + t, degree, c=0.1), bound)):
            pose = estimate_pose_3d(f, g, "similarity")
            found = (pose.rotation, *pose.equivalent)
            assert len(found) == (4 if degree == 2 else 1)
            assert min(np.degrees(rotation_angle(Q.T @ R)) for Q in found) < tol
            assert abs(pose.scale - s) < (1e-9 if tol < 1 else 0.02) * s
            if degree == 2:
                centre = quadric_center(f)
                assert np.linalg.norm(pose.apply(centre[None])[0] - (s * R @ centre + t)) < (
                    1e-6 if tol < 1 else 0.05)
