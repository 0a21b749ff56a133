"""``bracketalg.fileio.read_text``: the one reader of user text files (issue 16)."""

from __future__ import annotations

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bracketalg.errors import InputError
from bracketalg.fileio import read_text
from tests._robust import PNG, READER_SETTINGS, any_bytes


@READER_SETTINGS
@given(data=any_bytes("point A # café\nline l\n".encode()))
def test_read_text_is_the_utf8_decoding_or_a_located_error(tmp_path, data):
    path = tmp_path / "f.geo"
    path.write_bytes(data)
    try:
        expected = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        with pytest.raises(InputError) as info:
            read_text(path)
        loc = info.value.location
        # oracle: the line of the first bad byte, counted independently
        assert (loc.file, loc.line) == (str(path), data[: exc.start].count(b"\n") + 1)
        return
    if "\0" in expected:
        with pytest.raises(InputError, match="binary file"):
            read_text(path)
    else:
        assert read_text(path) == expected


@given(st.text(max_size=80).filter(lambda t: "\0" not in t))
def test_read_text_round_trips_any_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("t") / "t.csv"
    path.write_bytes(text.encode("utf-8"))
    assert read_text(path) == text


def test_latin1_accent_in_a_comment_is_located(tmp_path):
    path = tmp_path / "a.geo"
    path.write_bytes(b"dimension 2\npoint A B # caf\xe9\n")
    with pytest.raises(InputError) as info:
        read_text(path)
    assert str(info.value).startswith(f"{path}:2:16: not UTF-8 text (byte 0xe9)")


@pytest.mark.parametrize("make, message", [
    (lambda p: p.write_bytes(PNG), "not UTF-8 text (byte 0x89)"),
    (lambda p: p.mkdir(), "is a folder"),
    (lambda p: None, "cannot read"),
])
def test_binary_files_folders_and_missing_files(tmp_path, make, message):
    path = tmp_path / "x.csv"
    make(path)
    with pytest.raises(InputError, match=re.escape(message)):
        read_text(path)
