"""``bracketalg.cli._options``: the one place where option values are checked (issue 16)."""

from __future__ import annotations

import argparse
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bracketalg.cli import main
from bracketalg.cli._options import (
    FRACTION,
    NONNEGATIVE_FLOAT,
    float_range,
    int_range,
    output_path,
    scheduler_address,
)


@given(st.integers(-10**6, 10**6), st.integers(-50, 50), st.integers(0, 100))
def test_int_range_accepts_exactly_the_range(value, lo, width):
    convert = int_range(lo, lo + width)
    if lo <= value <= lo + width:
        assert convert(str(value)) == value
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            convert(str(value))


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "1e999", "", "one", "0x10"])
def test_floats_must_be_finite_numbers(text):
    with pytest.raises(argparse.ArgumentTypeError):
        NONNEGATIVE_FLOAT(text)


@given(st.floats(allow_nan=False, allow_infinity=False, width=32))
def test_fraction_is_the_half_open_unit_interval(x):
    if 0.0 <= x < 1.0:
        assert FRACTION(repr(x)) == x
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            FRACTION(repr(x))


def test_open_lower_end():
    assert float_range(0.0, lo_open=True)("0.5") == 0.5
    with pytest.raises(argparse.ArgumentTypeError, match="above 0"):
        float_range(0.0, lo_open=True)("0")


def test_output_path_refuses_folders_missing_parents_and_unwritable_places(tmp_path):
    assert output_path(str(tmp_path / "ok.json")) == str(tmp_path / "ok.json")
    with pytest.raises(argparse.ArgumentTypeError, match="is a folder"):
        output_path(str(tmp_path))
    with pytest.raises(argparse.ArgumentTypeError, match="does not exist"):
        output_path(str(tmp_path / "missing" / "x.json"))
    (tmp_path / "file").write_text("")
    with pytest.raises(argparse.ArgumentTypeError, match="is not a folder"):
        output_path(str(tmp_path / "file" / "x.json"))
    if os.geteuid() != 0:  # root may write anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        with pytest.raises(argparse.ArgumentTypeError, match="not writable"):
            output_path(str(locked / "x.json"))


@pytest.mark.parametrize("text, ok", [
    ("tcp://127.0.0.1:8786", True), ("localhost:8786", True), ("[::1]:8786", True),
    ("localhost", False), ("tcp://host:0", False), ("tcp://host:99999", False), ("", False),
])
def test_scheduler_address(text, ok):
    if ok:
        assert scheduler_address(text) == text
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            scheduler_address(text)


# every numeric option of every command, with a value out of its documented range
OUT_OF_RANGE = [
    ["prove", "examples/triangle_medians.geo", "--trials", "0"],
    ["prove", "examples/triangle_medians.geo", "--trials", "-1"],
    ["prove", "examples/triangle_medians.geo", "--seed", "-3"],
    ["bench-prove", "x.txt", "--workers", "0"],
    ["bench-prove", "x.txt", "--timeout", "-1"],
    ["bench-prove", "x.txt", "--timeout", "nan"],
    ["bench-prove", "x.txt", "--timeout", "1e308"],
    ["catalog", "--form", "binary", "--max-degree", "2", "--degree", "0"],
    ["catalog", "--form", "binary", "--degree", "2", "--max-degree", "-4"],
    ["catalog", "--form", "binary", "--degree", "2", "--max-degree", "2", "--workers", "0"],
    ["catalog", "--form", "binary", "--degree", "2", "--max-degree", "2", "--max-tableaux", "0"],
    ["catalog", "--form", "binary", "--degree", "2", "--max-degree", "2",
     "--max-monomials", "0"],
    ["discover", "examples/triangle_medians.geo", "--degree", "0"],
    ["discover", "examples/triangle_medians.geo", "--degree", "2", "--workers", "-2"],
    ["discover", "examples/triangle_medians.geo", "--degree", "2", "--scheduler", "nowhere"],
    ["fit", "p.csv", "--degree", "0"],
    ["fit", "p.csv", "--c", "0"],
    ["fit", "p.csv", "--c", "1.5"],
    ["fit", "p.csv", "--ridge", "-1"],
    ["pose", "a.csv", "b.csv", "--degree", "-2"],
    ["recognize", "build", "d", "-o", "i.npz", "--workers", "0"],
    ["recognize", "build", "d", "-o", "i.npz", "--refine", "0"],
    ["recognize", "build", "d", "-o", "i.npz", "--shortlist", "-1"],
    ["recognize", "build", "d", "-o", "i.npz", "--drop", "1"],
    ["recognize", "build", "d", "-o", "i.npz", "--augment", "-1"],
    ["recognize", "query", "i.npz", "q.csv", "-k", "0"],
    ["recognize", "query", "i.npz", "q.csv", "--top", "0"],
    ["recognize", "query", "i.npz", "q.csv", "--shortlist", "-1"],
    ["recognize", "query", "i.npz", "q.csv", "--refine", "-1"],
    ["recognize", "plot", "i.npz", "-o", "x.png", "--queries", "0"],
    ["recognize", "plot", "i.npz", "-o", "x.png", "--missing", "1.5"],
]


@pytest.mark.parametrize("argv", OUT_OF_RANGE, ids=lambda a: " ".join(a[:1] + a[-2:]))
def test_every_numeric_option_is_range_checked(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    option = argv[-2]
    assert err[0].startswith(f"bracketalg {argv[0]}") and f"argument {option}" in err[0]
    assert "Traceback" not in "\n".join(err)
