"""``read_points`` / ``read_contour`` survive any bytes (issue 16): points or a located error."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from bracketalg.datasets import read_contour, read_points
from bracketalg.errors import InputError
from tests._robust import EXAMPLES, READER_SETTINGS, any_bytes, check_reader

HORSE = b"".join((EXAMPLES / "shapes" / "horse.csv").read_bytes().splitlines(True)[:40])


@READER_SETTINGS
@given(data=any_bytes(HORSE, b"x,y,z\n1,2,3\n4,5,6\n"))
def test_read_points_gives_finite_points_or_a_located_error(tmp_path, data):
    pts = check_reader(read_points, tmp_path / "p.csv", data)
    if pts is not None:
        assert pts.ndim == 2 and pts.shape[1] in (2, 3) and len(pts) >= 1
        assert np.all(np.isfinite(pts))
        # oracle: every data line of the file is one row (comments, blank lines, header out)
        lines = [ln.split("#", 1)[0].strip() for ln in data.decode("utf-8-sig").splitlines()]
        body = [ln for ln in lines if ln]
        assert len(pts) in (len(body), len(body) - 1)


@pytest.mark.parametrize("text, where, message", [
    ("x,y\n1,2\n3,nan\n", "p.csv:3:3", "expected a finite number, found 'nan'"),
    ("x,y\n1,2\n3,inf\n", "p.csv:3:3", "expected a finite number"),
    ("# a comment\nx,y\n1,2\n3,oops\n", "p.csv:4:3", "expected a number, found 'oops'"),
    ("1,2\n3,4,5\n", "p.csv:2:1", "expected 2 coordinates as on the first line"),
])
def test_file_lines_are_1_based_and_count_the_header(tmp_path, text, where, message):
    f = tmp_path / "p.csv"
    f.write_text(text)
    with pytest.raises(InputError, match=message) as info:
        read_points(f)
    assert str(info.value).startswith(f"{tmp_path}/{where}:")


def test_read_contour_refuses_3d_points_naming_the_role(tmp_path):
    f = tmp_path / "m.csv"
    f.write_text("x,y,z\n0,0,0\n1,0,0\n0,1,0\n")
    assert read_points(f).shape == (3, 3)
    with pytest.raises(InputError, match=r"^model .*m\.csv: 2D contours only"):
        read_contour(f, "model")
