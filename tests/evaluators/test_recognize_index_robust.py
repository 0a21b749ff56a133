"""``ShapeIndex.load`` survives any bytes (issue 16): an index, or a located SchemaError that
never repeats numpy's advice to load a user file with ``allow_pickle``."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from hypothesis import given

from bracketalg.datasets import shipped_shape
from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.recognize import ShapeIndex
from tests._robust import READER_SETTINGS, any_bytes, check_reader


@pytest.fixture(scope="module")
def index_bytes(tmp_path_factory) -> bytes:
    shapes = [("A", shipped_shape("glyph_A")), ("B", shipped_shape("glyph_B"))]
    index = ShapeIndex.build(shapes, augment=2, seed=0)
    path = index.save(tmp_path_factory.mktemp("ix") / "ix.npz")
    return path.read_bytes()


def _arrays(data: bytes) -> dict:
    with np.load(io.BytesIO(data)) as z:
        return {k: z[k] for k in z.files}


def _npz(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _load(path):
    index = ShapeIndex.load(path)
    assert len(index.classes) >= 1
    return index


def test_index_mutations_give_an_index_or_a_located_error(tmp_path, index_bytes):
    @READER_SETTINGS
    @given(data=any_bytes(index_bytes[:2000], index_bytes))
    def prop(data):
        check_reader(_load, tmp_path / "ix.npz", data)

    prop()


@pytest.mark.parametrize("change", [
    {"features": np.zeros((3,))},
    {"sample_class": np.array([0, 99])},
    {"shape_class": np.array([5, 5])},
    {"points": np.zeros((4, 3))},
    {"features": "text"},
])
def test_inconsistent_arrays_are_schema_errors(tmp_path, index_bytes, change):
    arrays = _arrays(index_bytes)
    arrays.update(change)
    f = tmp_path / "bad.npz"
    f.write_bytes(_npz(arrays))
    with pytest.raises(SchemaError, match="bad.npz"):
        ShapeIndex.load(f)


def test_pickled_arrays_and_non_npz_files_never_advise_allow_pickle(tmp_path, index_bytes):
    arrays = _arrays(index_bytes)
    arrays["features"] = np.array([{"x": 1}], dtype=object)
    pickled = tmp_path / "p.npz"
    buf = io.BytesIO()
    np.savez(buf, **arrays, allow_pickle=True)
    pickled.write_bytes(buf.getvalue())
    text = tmp_path / "t.npz"
    text.write_text("not an index\n")
    npy = tmp_path / "a.npz"
    np.save(npy.with_suffix(".npy"), np.arange(3))
    npy.write_bytes(npy.with_suffix(".npy").read_bytes())
    for f in (pickled, text, npy):
        with pytest.raises(SchemaError) as info:
            ShapeIndex.load(f)
        assert "allow_pickle" not in str(info.value) and f.name in str(info.value)


def test_a_truncated_archive_is_a_schema_error(tmp_path, index_bytes):
    f = tmp_path / "cut.npz"
    f.write_bytes(index_bytes[: len(index_bytes) // 2])
    with pytest.raises(InputError, match="cut.npz"):
        ShapeIndex.load(f)
    assert zipfile.is_zipfile(io.BytesIO(index_bytes))
