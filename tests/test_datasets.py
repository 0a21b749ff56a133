"""Dataset loaders: contours checked against the images they come from."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg import datasets
from bracketalg.errors import InputError
from bracketalg.evaluators.fitting import _segment_intersections, contour_is_closed


def polygon_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_horse_contour_encloses_the_silhouette():
    from skimage.data import horse

    pts = datasets.horse_contour()
    assert contour_is_closed(pts) and _segment_intersections(pts, True) == 0
    pixels = int((~horse()).sum())
    # marching squares at 0.5 runs half a pixel inside the boundary pixels' centres
    assert abs(abs(polygon_area(pts)) - pixels) < 0.03 * pixels
    resampled = datasets.horse_contour(n_points=500)
    steps = np.linalg.norm(np.diff(resampled, axis=0), axis=1)
    # equal arc length; the chords are shorter at corners
    assert len(resampled) == 500 and steps.std() < 0.1 * steps.mean()


def test_glyph_outlines_match_the_text_path():
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath

    glyphs = datasets.glyph_contours("AO", fonts=("DejaVu Sans", "DejaVu Serif"), n_points=None)
    assert set(glyphs) == {(f, c) for f in ("DejaVu Sans", "DejaVu Serif") for c in "AO"}
    for (font, ch), pts in glyphs.items():
        assert _segment_intersections(pts, True) == 0
        path = TextPath((0, 0), ch, size=100, prop=FontProperties(family=font))
        box = path.get_extents()  # exact extents of the Bezier outline
        assert np.allclose(pts.min(axis=0), box.min, atol=0.5)
        assert np.allclose(pts.max(axis=0), box.max, atol=0.5)
    with pytest.raises(InputError):
        datasets.glyph_contours(["AB"])


def test_points_csv_roundtrip_and_errors(tmp_path):
    pts = np.array([[0.5, 1.0], [2.0, -3.25], [1e-3, 4.0]])
    path = datasets.write_points(tmp_path / "p.csv", pts, header="three points")
    assert np.allclose(datasets.read_points(path), pts)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n3, oops\n")
    with pytest.raises(InputError, match=r"bad.csv:3:4: expected a number, found 'oops'"):
        datasets.read_points(bad)
    bad.write_text("1,2\n3,4,5\n")
    with pytest.raises(InputError, match=r":2:1: expected 2 coordinates"):
        datasets.read_points(bad)


def test_shipped_shapes_are_the_generated_ones():
    horse = datasets.shipped_shape("horse")
    regenerated = datasets.resample_contour(datasets.horse_contour(), 400)
    assert np.allclose(horse, regenerated, atol=1e-3)
    with pytest.raises(InputError, match="available"):
        datasets.shipped_shape("unicorn")


def test_off_reader(tmp_path):
    path = tmp_path / "tet.off"
    path.write_text("OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n")
    verts, faces = datasets.read_off(path)
    assert verts.shape == (4, 3) and faces[3] == [1, 2, 3]
    path.write_text("OFF\n4 1 0\n0 0 0\n1 0 x\n")
    with pytest.raises(InputError, match=r"tet.off:4:5: expected a coordinate, found 'x'"):
        datasets.read_off(path)


def test_cgal_archive_reader(tmp_path):
    import io
    import tarfile

    archive = tmp_path / "data.tar.gz"
    body = b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    with tarfile.open(archive, "w:gz") as tar:
        info = tarfile.TarInfo("data/meshes/tri.off")
        info.size = len(body)
        tar.addfile(info, io.BytesIO(body))
    verts = datasets.cgal_mesh("tri", archive=archive)
    assert np.allclose(verts, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    with pytest.raises(InputError, match="available: tri"):
        datasets.cgal_mesh("cow", archive=archive)
    with pytest.raises(datasets.MissingDependencyError, match="apt-get install libcgal-demo"):
        datasets.cgal_mesh("cow", archive=tmp_path / "absent.tar.gz")


def test_optional_sources_say_what_to_install():
    try:
        pts = datasets.cgal_mesh("elephant")
    except datasets.MissingDependencyError as exc:
        assert "apt-get install libcgal-demo" in str(exc)
    else:
        assert pts.ndim == 2 and pts.shape[1] == 3
    try:
        shapes = datasets.animal_mnist(["horse", "cat"], per_class=2)
    except datasets.MissingDependencyError as exc:
        assert "pip install --no-deps animal-mnist" in str(exc)
    else:
        assert {name for name, _ in shapes} <= {"horse", "cat"} and len(shapes) >= 2
        for _, pts in shapes:
            assert pts.shape == (100, 2) and contour_is_closed(pts)
