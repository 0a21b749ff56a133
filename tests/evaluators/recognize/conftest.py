"""Shared fixtures of the recognition tests: a few glyph outlines and an index of them."""

from __future__ import annotations

import pytest

from bracketalg.evaluators.recognize import ShapeIndex, glyph_shapes

SEED = 20261214


@pytest.fixture(scope="package")
def shapes():
    return glyph_shapes(fonts=("DejaVu Sans",), chars="AEKOSW", n_points=200)


@pytest.fixture(scope="package")
def index(shapes):
    return ShapeIndex.build(shapes, augment=12, drop=0.0, seed=SEED)
