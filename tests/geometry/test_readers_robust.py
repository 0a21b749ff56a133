"""The configuration readers (``.geo``, ``.mpl``) and the AlphaGeometry problem reader survive
any bytes (issue 16): a configuration, or an InputError naming the file.

The readers are being moved (``bracketalg.alphageometry``) while this is written; the cases
that need the reader changes listed in docs/robustness.md are marked xfail until they merge.
"""

from __future__ import annotations

import pytest
from hypothesis import given

from bracketalg.alphageometry import read_problems
from bracketalg.errors import InputError
from bracketalg.geometry.config import read_configuration
from tests._robust import EXAMPLES, PNG, READER_SETTINGS, any_bytes, check_reader

GEO = (EXAMPLES / "triangle_medians.geo").read_bytes()
MPL = (EXAMPLES / "arcades_example1.mpl").read_bytes()
AG = (b"median\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c ? para m n a b\n"
      b"wrong\na b c = triangle a b c; m = midpoint m b c ? perp a m b c\n")


def _text_only(data: bytes) -> bool:
    try:
        return "\0" not in data.decode("utf-8")
    except UnicodeDecodeError:
        return False


@READER_SETTINGS
@given(data=any_bytes(GEO).filter(_text_only))
def test_geo_text_gives_a_configuration_or_a_located_error(tmp_path, data):
    check_reader(read_configuration, tmp_path / "c.geo", data)


@READER_SETTINGS
@given(data=any_bytes(MPL).filter(_text_only))
def test_mpl_text_gives_a_configuration_or_a_located_error(tmp_path, data):
    check_reader(read_configuration, tmp_path / "c.mpl", data)


@READER_SETTINGS
@given(data=any_bytes(AG).filter(_text_only))
def test_alphageometry_text_gives_problems_or_a_located_error(tmp_path, data):
    check_reader(lambda p: read_problems(p, strict=False), tmp_path / "p.txt", data)


@pytest.mark.parametrize("name, data", [
    ("c.geo", PNG), ("c.geo", GEO.replace(b"centroid", b"centro\xefde")),
    ("c.mpl", PNG), ("c.mpl", MPL + b"# \xe9\n"),
], ids=["geo-png", "geo-latin1", "mpl-png", "mpl-latin1"])
def test_configuration_bytes_that_are_not_utf8(tmp_path, name, data):
    f = tmp_path / name
    f.write_bytes(data)
    with pytest.raises(InputError, match="not UTF-8 text") as info:
        read_configuration(f)
    assert info.value.location is not None and info.value.location.file == str(f)


def test_problem_bytes_that_are_not_utf8(tmp_path):
    f = tmp_path / "p.txt"
    f.write_bytes(AG.replace(b"median", b"m\xe9diane"))
    with pytest.raises(InputError, match="not UTF-8 text") as info:
        read_problems(f)
    assert (info.value.location.line, info.value.location.column) == (1, 2)


def test_an_empty_mpl_file_has_no_objects(tmp_path):
    f = tmp_path / "e.mpl"
    f.write_text("# nothing here\n")
    with pytest.raises(InputError, match="no objects"):
        read_configuration(f)


def test_an_empty_problem_file_has_no_problems(tmp_path):
    f = tmp_path / "e.txt"
    f.write_text("\n# nothing\n")
    with pytest.raises(InputError, match="no problems"):
        read_problems(f)
