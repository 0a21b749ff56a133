"""Every command that reads a file, fed random bytes and mutations of the shipped files through
``bracketalg.cli.main`` (issue 16): a result, or exit 2 with a one-line error naming the file
-- never a traceback."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import pytest
from hypothesis import given, settings

from bracketalg.cli import main
from tests._robust import CATALOGS, EXAMPLES, PNG, any_bytes

CLI_SETTINGS = settings(max_examples=25, deadline=None, derandomize=True)
CSV = b"".join((EXAMPLES / "shapes" / "glyph_A.csv").read_bytes().splitlines(True)[:60])
CATALOG = (CATALOGS / "ternary2_affine.json").read_bytes()
GEO = (EXAMPLES / "triangle_medians.geo").read_bytes()
MPL = (EXAMPLES / "arcades_example1.mpl").read_bytes()


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err):
        rc = main(argv)
    return rc, err.getvalue()


def _check(tmp_path, name: str, data: bytes, argv: list[str]) -> None:
    f = tmp_path / name
    f.write_bytes(data)
    rc, err = _run([a.replace("{f}", str(f)) for a in argv])
    assert "Traceback" not in err
    assert rc in (0, 1, 2, 3)
    if rc == 2:
        first = err.splitlines()[0]
        assert first.startswith(f"bracketalg {argv[0]}") and "error:" in first
        assert f.name in err, err


@pytest.mark.parametrize("name, original, argv", [
    ("p.csv", CSV, ["fit", "{f}", "--degree", "2"]),
    ("c.json", CATALOG, ["codegen", "{f}", "-o", "{f}.py"]),
], ids=["fit", "codegen"])
def test_any_bytes_through_the_cli(tmp_path, name, original, argv):
    @CLI_SETTINGS
    @given(data=any_bytes(original))
    def prop(data):
        _check(tmp_path, name, data, argv)

    prop()


def _text(data: bytes) -> bool:
    try:
        return "\0" not in data.decode("utf-8")
    except UnicodeDecodeError:
        return False


@pytest.mark.parametrize("name, original, command", [
    ("c.geo", GEO, "order"), ("c.mpl", MPL, "order"), ("c.geo", GEO, "reductor"),
], ids=["order-geo", "order-mpl", "reductor-geo"])
def test_any_configuration_text_through_the_cli(tmp_path, name, original, command):
    @CLI_SETTINGS
    @given(data=any_bytes(original).filter(_text))
    def prop(data):
        _check(tmp_path, name, data, [command, "{f}"])

    prop()


@pytest.mark.parametrize("data", [PNG, GEO.replace(b"centroid", b"centro\xefde"), b"\xff\xfe"],
                         ids=["png", "latin1", "utf16-bom"])
def test_any_configuration_bytes_through_the_cli(tmp_path, data):
    _check(tmp_path, "c.geo", data, ["order", "{f}"])
