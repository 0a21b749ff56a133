"""Typed values passed between the stages of :mod:`bracketalg.scan`.

A :class:`RangeScan` is what the readers and the simulator produce; the pipeline turns it into
:class:`Plane`, :class:`Edge`, :class:`Vertex`, :class:`ScanObject` and :class:`Relation`
values gathered in a :class:`ScanScene`.  Plane equations are ``normal · x + offset = 0``
with a unit normal pointing towards the sensor (the origin).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "RangeScan",
    "Plane",
    "Edge",
    "Vertex",
    "ScanObject",
    "Relation",
    "RelationKind",
    "SegmentMethod",
    "ScanScene",
]


class SegmentMethod(enum.Enum):
    """How points are grouped into planar regions."""

    HIERARCHICAL = "hierarchical"  # the report: clustering of the normals + grid connectivity
    REGION = "region"  # region growing on normal agreement alone
    RANSAC = "ransac"  # iterated RANSAC (the usual baseline)


class RelationKind(enum.Enum):
    """Relations the χ² tests decide."""

    PARALLEL = "parallel"  # two planes or two edges
    PERPENDICULAR = "perpendicular"  # two planes
    COPLANAR = "coplanar"  # two planes that are one
    COLLINEAR = "collinear"  # two edges on one line


@dataclass
class RangeScan:
    """Measured points, organised on the scanner's grid when ``organised``.

    ``points`` is H × W × 3 (an unorganised cloud is N × 1 × 3), NaN where there is no
    return; ``valid`` is the H × W mask of returns.  ``elevation``/``azimuth`` are the grid
    angles (radians) when known.  ``source`` names the file for messages.
    """

    points: np.ndarray
    organised: bool = True
    elevation: np.ndarray | None = None
    azimuth: np.ndarray | None = None
    source: str = "<memory>"
    truth_plane: np.ndarray | None = None  # simulator only: index of the true plane, -1 none

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=np.float64)
        self.valid = np.isfinite(self.points).all(axis=2)

    @property
    def shape(self) -> tuple[int, int]:
        return self.points.shape[0], self.points.shape[1]

    @property
    def count(self) -> int:
        """Number of returns."""
        return int(self.valid.sum())


@dataclass
class Plane:
    """A fitted plane ``normal · x + offset = 0``; ``covariance`` of (normal, offset), 4 × 4."""

    name: str
    normal: np.ndarray
    offset: float
    inliers: int
    rms: float
    covariance: np.ndarray
    centroid: np.ndarray
    label: int = -1  # label in the segmentation image

    @property
    def params(self) -> np.ndarray:
        return np.concatenate([self.normal, [self.offset]])


@dataclass
class Edge:
    """Inner edge: the intersection of two planes, clipped to their shared boundary."""

    name: str
    planes: tuple[str, str]
    point: np.ndarray
    direction: np.ndarray
    endpoints: tuple[np.ndarray, np.ndarray]
    convex: bool
    support: int  # boundary points within tolerance of the line (the report's check)
    rms: float  # rms distance of those points to the line


@dataclass
class Vertex:
    """Where three planes pairwise joined by edges meet; ``covariance`` is 3 × 3."""

    name: str
    planes: tuple[str, str, str]
    point: np.ndarray
    covariance: np.ndarray


@dataclass
class ScanObject:
    """A set of planes linked by the report's rules; ``links`` says which rule joined what."""

    name: str
    planes: list[str]
    edges: list[str]
    links: list[tuple[str, str, str]] = field(default_factory=list)  # (plane, plane, rule)


@dataclass
class Relation:
    """A relation accepted by a χ² test: ``statistic`` ≤ ``threshold`` with ``dof``."""

    kind: RelationKind
    objects: tuple[str, str]
    statistic: float
    dof: int
    threshold: float


@dataclass
class ScanScene:
    """Everything the pipeline found in one scan."""

    source: str
    points: int
    planes: list[Plane]
    edges: list[Edge]
    vertices: list[Vertex]
    objects: list[ScanObject]
    relations: list[Relation]
    labels: np.ndarray  # H × W plane index into ``planes`` (-1: none)
    sigma: float  # estimated range noise (m)
    alpha: float  # significance level of the relation tests
    method: SegmentMethod
    seconds: dict[str, float] = field(default_factory=dict)
    merged: list[tuple[str, list[int]]] = field(default_factory=list)  # split faces linked
    core: np.ndarray | None = None  # H × W: the readings the plane fits used

    def plane(self, name: str) -> Plane:
        for p in self.planes:
            if p.name == name:
                return p
        raise KeyError(name)
