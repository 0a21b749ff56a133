"""The gauge: coordinates of the first free points fixed by the configuration's symmetry group.

A configuration whose hypotheses and goals are all invariant under a transformation group
``G`` (every polynomial vanishes at ``g X`` iff it vanishes at ``X``, or is multiplied by a
non-zero factor) may be proved on a *slice*: the configurations whose first free points sit
at fixed coordinates.  In the plane, under direct similarities, two free points go to
``A = (0, 0)``, ``B = (1, 0)`` (the map ``z -> (z - a) / (b - a)`` in complex coordinates is
a real direct similarity for every ``a != b``): four free parameters fewer, which is what
makes the exact reductions of :mod:`bracketalg.geometry.checker` fit in their time limit.

The group is read off a table per constraint and goal kind (:func:`constraint_group`,
:func:`goal_group`, :func:`bracket_group`); :func:`invariance_group` takes the smallest over
a configuration, its objects and its goals, and :func:`choose_gauge` fixes free points
accordingly:

==============  ===============================================================  ===========
group           kinds                                                            gauge
==============  ===============================================================  ===========
projective      incidence (``on`` point/line/plane, collinear, coplanar,         as affine
                concurrent), bracket expressions homogeneous in every point
affine          parallel, midpoint, ``H`` (the line at infinity)                 A, B, C
similarity      perpendicular, equal distances, circles and spheres, ``I``/``J``  A, B
                brackets (angles, length ratios), orientation and angle signs
rigid           bracket expressions balanced in ``I``/``J`` only (a length)      A, B = (u, 0)
none            anything else (``Q`` forms, unbalanced expressions, unknown)     --
==============  ===============================================================  ===========

In space only the translations are used (``A = (0, 0, 0)``).  The proof of why a goal that
holds on the slice holds everywhere, and the condition each gauge adds (``A != B``, ``A B C``
not collinear), are in docs/geometry.md ("Gauge").
"""

from __future__ import annotations

import enum
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from bracketalg.geometry.brackets import (
    Bracket,
    BracketExpression,
    QForm,
    parse_bracket_expression,
)
from bracketalg.geometry.dof import Field
from bracketalg.geometry.model import Configuration, Constraint, Goal

__all__ = [
    "PLANE_VALUES",
    "SPACE_VALUES",
    "Gauge",
    "GaugeFix",
    "Group",
    "bracket_group",
    "choose_gauge",
    "constraint_group",
    "goal_group",
    "invariance_group",
    "no_gauge",
]


class Group(enum.IntEnum):
    """A transformation group; a larger value contains the smaller ones (projective maps
    contain the affine ones, which contain the direct similarities, which contain the direct
    rigid motions)."""

    NONE = 0
    RIGID = 1
    SIMILARITY = 2
    AFFINE = 3
    PROJECTIVE = 4

    def __str__(self) -> str:
        return {0: "none", 1: "rigid motion", 2: "direct similarity", 3: "affine map",
                4: "projective map"}[int(self)]


_INCIDENCE = {("point", "line"), ("point", "plane"), ("line", "plane")}


def constraint_group(config: Configuration, c: Constraint) -> Group:
    """The largest group under which the constraint ``c`` of ``config`` is invariant.

    Parameters
    ----------
    config : Configuration
        The configuration (for the kinds of the arguments).
    c : Constraint
        A hypothesis (or an equality goal of a constraint kind).

    Returns
    -------
    Group
        Incidence: projective; parallel, midpoint: affine; perpendicular, equal distances,
        circles, centres: direct similarity; an unknown kind: none.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B C D\\nperpendicular A B C D")
    >>> str(constraint_group(cfg, cfg.constraints[0]))
    'direct similarity'
    """
    kinds = tuple(config.kinds.get(a, "") for a in c.args)
    if c.kind == "on":
        return Group.PROJECTIVE if kinds in _INCIDENCE else Group.SIMILARITY
    if c.kind in ("collinear", "coplanar", "concurrent", "not_collinear"):
        return Group.PROJECTIVE
    if c.kind in ("parallel", "not_parallel"):
        return Group.AFFINE if all(k in ("point", "line", "plane") for k in kinds) else Group.NONE
    if c.kind == "midpoint":
        return Group.AFFINE
    if c.kind in ("perpendicular", "equal_distance", "concyclic", "center"):
        return Group.SIMILARITY
    return Group.NONE


def bracket_group(expr: BracketExpression) -> Group:
    """The largest group under which ``expr = 0`` is invariant (see the module's table).

    A direct similarity ``z -> a z + b`` multiplies ``|X Y Z|`` by ``|a|^2``, ``|X Y I|`` by
    ``a`` and ``|X Y J|`` by ``conj(a)`` (it fixes the circular points), and keeps the last
    coordinate of finite points (``H``): a monomial with ``k`` brackets, ``n_I`` letters ``I``
    and ``n_J`` letters ``J`` gets ``a^(k - n_J) conj(a)^(k - n_I)``.  The expression is
    invariant when every monomial gets the same factor; under rigid motions (``|a| = 1``)
    when ``n_I - n_J`` is the same.  Without ``I``, ``J``: affine maps multiply each monomial
    by ``det^k`` (same ``k``), projective ones also rescale each point (homogeneous in every
    point) and move ``H``.  ``Q`` (the metric on coordinates) depends on the origin: none.

    Examples
    --------
    >>> str(bracket_group(parse_bracket_expression("|A B C| |D E F| - |A B D| |C E F|")))
    'projective map'
    >>> str(bracket_group(parse_bracket_expression("|A B I| |A B J| - |C D I| |C D J|")))
    'direct similarity'
    >>> str(bracket_group(parse_bracket_expression("|A B I| |A B J| - 1")))
    'rigid motion'
    """
    if not expr.terms:
        return Group.PROJECTIVE
    shapes = set()
    for m in expr.monomials:
        if any(isinstance(f, QForm) for f in m.factors):
            return Group.NONE
        k = sum(isinstance(f, Bracket) for f in m.factors)
        letters = Counter(x for f in m.factors for x in f.support)
        shapes.add((k, letters["I"], letters["J"], letters["H"],
                    tuple(sorted((x, n) for x, n in letters.items() if x not in "HIJ"))))
    circular = any(s[1] or s[2] for s in shapes)
    factors = {(k - nj, k - ni) for k, ni, nj, *_ in shapes}
    if len(factors) > 1:
        return Group.RIGID if len({ni - nj for _, ni, nj, *_ in shapes}) == 1 else Group.NONE
    if circular:
        return Group.SIMILARITY
    if len({s[4] for s in shapes}) == 1 and not any(s[3] for s in shapes):
        return Group.PROJECTIVE
    return Group.AFFINE


#: sign goals: orientations and angle types are kept by direct similarities (positive factors)
_SIGN_KINDS = frozenset({"same_orientation", "opposite_orientation", "acute", "obtuse",
                         "same_arc", "opposite_arc", "sameside", "oppositeside", "sameclock",
                         "between"})


def goal_group(config: Configuration, goal: Goal) -> Group:
    """The largest group under which ``goal`` of ``config`` is invariant (its truth value;
    for a sign goal its sign: the factor of :func:`bracket_group` is positive).

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B C\\nprove collinear A B C")
    >>> str(goal_group(cfg, cfg.goals[0]))
    'projective map'
    """
    if goal.kind in ("bracket", "nonnegative"):
        group = bracket_group(parse_bracket_expression(goal.text, goal.location))
        if goal.kind == "nonnegative":  # a sign: det^k or a^m conj(a)^m only, positive
            return min(group, Group.SIMILARITY)
        return group
    if goal.kind in _SIGN_KINDS:
        return Group.SIMILARITY
    return constraint_group(config, Constraint(goal.kind, goal.args))


def invariance_group(config: Configuration, goals: Iterable[Goal] | None = None) -> Group:
    """The largest group of the table under which every hypothesis, object and goal of
    ``config`` is invariant (its own goals when ``goals`` is None).

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B M\\nmidpoint M A B\\nprove collinear A M B")
    >>> str(invariance_group(cfg))
    'affine map'
    """
    group = Group.PROJECTIVE
    if any(o.kind in ("circle", "sphere") for o in config.objects):
        group = Group.SIMILARITY  # a circle is not an affine object
    for c in config.constraints:
        group = min(group, constraint_group(config, c))
    for g in config.goals if goals is None else goals:
        group = min(group, goal_group(config, g))
    return group


@dataclass(frozen=True)
class GaugeFix:
    """One gauged point: ``values[j]`` is the fixed value of its ``j``-th coordinate, None
    for one that stays a free parameter."""

    name: str
    values: tuple[int | None, ...]

    def __str__(self) -> str:
        shown = ", ".join("*" if v is None else str(v) for v in self.values)
        return f"{self.name} = ({shown})"


@dataclass(frozen=True)
class Gauge:
    """The fixed coordinates of a proof: which points, which values, under which group, and
    the non-degeneracy it assumes.  ``group`` is the group *used* (the similarity gauge also
    serves a projective configuration); ``invariance`` the largest one of the table."""

    group: Group
    fixes: tuple[GaugeFix, ...] = ()
    invariance: Group = Group.NONE
    reason: str = ""  # why there is no gauge (or a smaller one than the table allows)

    @property
    def points(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fixes)

    @property
    def values(self) -> dict[str, tuple[int | None, ...]]:
        return {f.name: f.values for f in self.fixes}

    @property
    def conditions(self) -> tuple[str, ...]:
        """The non-degeneracy the gauge assumes (what the slice's orbit misses)."""
        p = self.points
        if self.group in (Group.AFFINE, Group.PROJECTIVE) and len(p) >= 3:
            return (f"gauge: {p[0]}, {p[1]}, {p[2]} are not collinear",)
        if len(p) >= 2:
            return (f"gauge: {p[0]} != {p[1]}",)
        return ()

    def describe(self) -> str:
        """The gauge in words, for a verdict's note."""
        if not self.fixes:
            return f"no gauge ({self.reason})" if self.reason else "no gauge"
        return (f"gauge ({self.group}): {', '.join(map(str, self.fixes))}; "
                f"{'; '.join(self.conditions) or 'no condition'}")

    def admits(self, config: Configuration, goal: Goal) -> bool:
        """Whether ``goal`` may be decided on this gauge's slice (it is invariant under the
        group used)."""
        return not self.fixes or goal_group(config, goal) >= self.group

    def to_json(self) -> dict:
        return {
            "group": str(self.group),
            "invariance": str(self.invariance),
            "fixed": {f.name: [v for v in f.values] for f in self.fixes},
            "conditions": list(self.conditions),
            "reason": self.reason,
        }

    def normalize(self, values: Mapping[str, tuple], kinds: Mapping[str, str], field: Field
                  ) -> dict[str, tuple] | None:
        """``values`` (an instance: name -> coordinates in ``field``; ``kinds``: name ->
        object kind) mapped by the group element that puts the gauged points at their
        values; None when no such element exists there (the points coincide, ``b - a`` is
        isotropic, a line or plane goes through the origin, no square root for a rigid
        motion).  The gauged coordinates that stay free keep the image's values.

        Examples
        --------
        >>> g = Gauge(Group.SIMILARITY, (GaugeFix("A", (0, 0)), GaugeFix("B", (1, 0))))
        >>> out = g.normalize({"A": (1, 1), "B": (1, 3), "C": (3, 1)}, dict.fromkeys("ABC",
        ...                   "point"), Field(None))
        >>> [tuple(map(str, out[n])) for n in "ABC"]
        [('0', '0'), ('1', '0'), ('0', '-1')]
        """
        if not self.fixes:
            return dict(values)
        fx = [tuple(field(x) for x in values[f.name]) for f in self.fixes]
        dim = len(fx[0])
        zero = field(0)
        targets = [[field(0 if v is None else v) for v in f.values] for f in self.fixes]
        if dim == 3 or len(self.fixes) == 1:  # a translation
            shift = [t - a for t, a in zip(targets[0], fx[0], strict=True)]
            mat = [[field(int(i == j)) for j in range(dim)] for i in range(dim)]
            return _apply(values, kinds, mat, shift, field)
        a, b = fx[0], fx[1]
        if self.group in (Group.AFFINE, Group.PROJECTIVE):
            c = fx[2]
            src = [[b[0] - a[0], c[0] - a[0]], [b[1] - a[1], c[1] - a[1]]]
            dst = [[targets[1][0] - targets[0][0], targets[2][0] - targets[0][0]],
                   [targets[1][1] - targets[0][1], targets[2][1] - targets[0][1]]]
            det = src[0][0] * src[1][1] - src[0][1] * src[1][0]
            if det == zero:
                return None
            inv = [[src[1][1] / det, -src[0][1] / det], [-src[1][0] / det, src[0][0] / det]]
            mat = [[dst[i][0] * inv[0][j] + dst[i][1] * inv[1][j] for j in range(2)]
                   for i in range(2)]
        else:
            w = (b[0] - a[0], b[1] - a[1])
            norm = w[0] * w[0] + w[1] * w[1]
            if norm == zero:
                return None
            if self.group == Group.RIGID:  # the rotation taking w to (|w|, 0): needs |w|
                root = field.sqrt(norm)
                if root is None or root == zero:
                    return None
                mat = [[w[0] / root, w[1] / root], [-w[1] / root, w[0] / root]]
            else:  # multiplication by (t_b - t_a) / w in complex coordinates
                d = (targets[1][0] - targets[0][0], targets[1][1] - targets[0][1])
                re = (d[0] * w[0] + d[1] * w[1]) / norm
                im = (d[1] * w[0] - d[0] * w[1]) / norm
                mat = [[re, -im], [im, re]]
        image_a = [mat[i][0] * a[0] + mat[i][1] * a[1] for i in range(2)]
        shift = [targets[0][i] - image_a[i] for i in range(2)]
        return _apply(values, kinds, mat, shift, field)


def _apply(values: Mapping[str, tuple], kinds: Mapping[str, str], mat, shift, field: Field
           ) -> dict[str, tuple] | None:
    """The instance mapped by ``x -> M x + t``: points; lines (plane) and planes
    ``n.x + 1 = 0``; circles and spheres ``|x|^2 + d.x + e = 0`` (``M`` a similarity);
    space lines ``(x, y) = (p, q) + z (r, s)`` (``M`` the identity).  None when an image has
    no coordinates in these charts."""
    dim = len(shift)
    zero = field(0)
    det = mat[0][0] * mat[1][1] - mat[0][1] * mat[1][0] if dim == 2 else field(1)
    out: dict[str, tuple] = {}
    for name, raw in values.items():
        v = [field(x) for x in raw]
        kind = kinds[name]
        if kind == "point":
            out[name] = tuple(sum((mat[i][j] * v[j] for j in range(dim)), zero) + shift[i]
                              for i in range(dim))
            continue
        if kind in ("plane", "line") and (kind == "plane" or dim == 2):
            # n.x + 1 = 0 with x = M^-1 (x' - t): n' = M^-T n, then divided by 1 - n'.t
            if dim == 2:
                nn = [(mat[1][1] * v[0] - mat[1][0] * v[1]) / det,
                      (-mat[0][1] * v[0] + mat[0][0] * v[1]) / det]
            else:
                nn = v
            c = 1 - sum((nn[i] * shift[i] for i in range(dim)), zero)
            if c == zero:
                return None
            out[name] = tuple(x / c for x in nn)
        elif kind == "line":  # in space, moved by a translation
            p, q, r, s = v
            out[name] = (p + shift[0] - r * shift[2], q + shift[1] - s * shift[2], r, s)
        elif kind in ("circle", "sphere"):
            # |x|^2 + d.x + e with x = M^-1 (x' - t), times s^2 = det (M = s R):
            # d' = M d - 2 t, e' = |t|^2 - (M d).t + s^2 e
            md = [sum((mat[i][j] * v[j] for j in range(dim)), zero) for i in range(dim)]
            d = [md[i] - 2 * shift[i] for i in range(dim)]
            e = sum((shift[i] * shift[i] - md[i] * shift[i] for i in range(dim)), zero)
            out[name] = (*d, e + det * v[dim])
        else:
            return None
    return out


def no_gauge(reason: str, invariance: Group = Group.NONE) -> Gauge:
    """The empty gauge (every free coordinate a parameter), with why."""
    return Gauge(Group.NONE, (), invariance, reason)


#: the values of the gauged points, tried in turn (:func:`choose_gauge`'s ``variant``): with
#: lines or planes ``n.x + 1 = 0`` (which cannot pass through the origin) the origin must not
#: be a point that constructions reach from A, B (the perpendicular bisector of A = (1, 0),
#: B = (0, 1) passes through it: then the next values)
PLANE_VALUES = (((0, 0), (1, 0), (0, 1)), ((1, 0), (0, 1), (1, 1)), ((1, 0), (0, 2), (2, 1)),
                ((1, 1), (2, 3), (3, 1)))
SPACE_VALUES = ((0, 0, 0), (1, 1, 1), (1, 2, 3))


def choose_gauge(
    config: Configuration,
    free: Sequence[str],
    goals: Iterable[Goal] | None = None,
    variant: int = 0,
) -> Gauge:
    """The gauge of ``config``: the group of :func:`invariance_group` and the free points
    ``free`` (in constructive order) it fixes.

    The points are chosen among ``free`` (points without any constraint on them in the
    order), named ones before auxiliary ones (a translation's unit pair, a frame), then the
    first in the order (the planner builds what depends on them next: the lines and
    circles through a triangle's first two vertices become constants), then the pair that
    occurs together in the most hypotheses; a third one for affine maps likewise.

    Parameters
    ----------
    config : Configuration
        The (normalized) configuration.
    free : sequence of str
        Its free objects, in constructive order.
    goals : iterable of Goal, optional
        The goals to decide (``config.goals`` when None).
    variant : int
        Which values to try (:data:`PLANE_VALUES`, :data:`SPACE_VALUES`; without lines and
        planes the origin comes first).  Past the last one: no gauge.

    Returns
    -------
    Gauge
        Which points, which coordinates, the group, the conditions.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B C H\\nperpendicular A H B C\\n"
    ...                 "perpendicular B H A C\\nprove perpendicular C H A B")
    >>> g = choose_gauge(cfg, ["A", "B", "C"])
    >>> str(g.group), [str(f) for f in g.fixes]
    ('direct similarity', ['A = (0, 0)', 'B = (1, 0)'])
    """
    group = invariance_group(config, goals)
    if group == Group.NONE:
        return no_gauge("a hypothesis or goal is not invariant under rigid motions")
    points = [n for n in free if config.kinds.get(n) == "point"]
    if not points:
        return no_gauge("no free point", group)
    dim = config.dimension
    lines = any(o.kind in ("line", "plane") for o in config.objects)
    values = SPACE_VALUES if dim == 3 else PLANE_VALUES
    k = variant + (1 if lines else 0)
    if k >= len(values):
        return no_gauge("no values of the gauge keep the instance in the charts", group)
    at = values[k]
    if dim == 3:
        return Gauge(group, (GaugeFix(points[0], at),), group,
                     "in space only the translations are fixed")
    count = Counter(a for c in config.constraints for a in set(c.args))
    pairs: Counter = Counter()
    for c in config.constraints:
        inside = sorted(set(c.args) & set(points))
        for i, x in enumerate(inside):
            for y in inside[i + 1:]:
                pairs[frozenset((x, y))] += 1
    rank = {n: k for k, n in enumerate(points)}
    named = {o.name for o in config.objects if not o.auxiliary}

    def score(pair) -> tuple:
        x, y = sorted(pair, key=rank.__getitem__)
        return ((x in named) + (y in named), -rank[x] - rank[y], pairs[frozenset(pair)],
                count[x] + count[y])

    if len(points) == 1:
        return Gauge(group, (GaugeFix(points[0], at[0]),), group,
                     "one free point: a translation only")
    best = max((frozenset((x, y)) for i, x in enumerate(points) for y in points[i + 1:]),
               key=score)
    a, b = sorted(best, key=rank.__getitem__)
    if group == Group.RIGID:
        return Gauge(group, (GaugeFix(a, at[0]), GaugeFix(b, (None, at[0][1]))), group)
    if group == Group.SIMILARITY or len(points) == 2:
        used = min(group, Group.SIMILARITY)
        return Gauge(used, (GaugeFix(a, at[0]), GaugeFix(b, at[1])), group)
    rest = [n for n in points if n not in (a, b)]
    c = max(rest, key=lambda z: (z in named, -rank[z], pairs[frozenset((a, z))]
                                 + pairs[frozenset((b, z))], count[z]))
    used = Group.AFFINE
    reason = "" if group == Group.AFFINE else "projective maps: the affine gauge (3 points)"
    return Gauge(used, (GaugeFix(a, at[0]), GaugeFix(b, at[1]), GaugeFix(c, at[2])), group,
                 reason)
