"""``bracketalg recognize build|query|plot``: shape recognition by absolute affine invariants."""

from __future__ import annotations

import json
from pathlib import Path

from bracketalg.cli._options import (
    FRACTION,
    SEED,
    executor_from_args,
    executor_parent,
    int_range,
    output_path,
)
from bracketalg.datasets import read_contour
from bracketalg.errors import InputError
from bracketalg.evaluators.fitting import METHODS
from bracketalg.evaluators.recognize import (
    CLASSIFIERS,
    DEFAULT_CATALOGS,
    DEFAULT_DROP,
    DEFAULT_REFINE,
    DEFAULT_SHORTLIST,
    GROUPS,
    ShapeIndex,
    affine_queries,
    confusion_matrix,
    dataset_shapes,
    directory_files,
)
from bracketalg.progress import Progress

__all__ = [
    "DATASETS",
    "register",
    "run",
]


DATASETS = ("glyphs", "horse", "animal-mnist")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "recognize", help="shape recognition in invariant space",
        description="Index labelled contours by absolute affine invariants of fitted implicit "
        "polynomials (Civi's thesis, section 3.3) and classify new contours.")
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    b = sub.add_parser("build", parents=[executor_parent()],
                       help="build an index from a directory of CSV contours or a bundled "
                       "dataset")
    src = b.add_mutually_exclusive_group(required=True)
    src.add_argument("directory", nargs="?", help="DIR/*.csv (class = file name) or "
                     "DIR/CLASS/*.csv (class = sub-directory)")
    src.add_argument("--dataset", choices=DATASETS)
    b.add_argument("-o", "--output", required=True, type=output_path,
                   help="index file to write (.npz)")
    b.add_argument("--catalog", action="append", default=None,
                   help=f"affine catalog(s) to use (repeatable; default {DEFAULT_CATALOGS})")
    b.add_argument("--method", choices=METHODS, default="3l-whitened")
    b.add_argument("--augment", type=int_range(0, 10_000), default=30,
                   help="random affine images per shape (default 30)")
    b.add_argument("--drop", type=FRACTION, default=DEFAULT_DROP,
                   help="augmented images lose a random arc of up to this fraction "
                   f"(default {DEFAULT_DROP})")
    b.add_argument("--seed", type=SEED, default=0)
    b.add_argument("--no-close", action="store_true",
                   help="do not close open contours by their chord before fitting")
    b.add_argument("--group", choices=GROUPS, default="affine",
                   help="default group of the registration stage (default affine)")
    b.add_argument("--shortlist", type=int_range(0), default=DEFAULT_SHORTLIST,
                   help="default number of shapes verified by registration per query "
                   f"(default {DEFAULT_SHORTLIST}; 0: invariants only)")
    b.add_argument("--refine", type=int_range(1), default=DEFAULT_REFINE,
                   help="default number of shortlisted shapes refined by ICP (default "
                   f"{DEFAULT_REFINE})")
    b.add_argument("--fonts", help="glyphs: comma-separated font names")
    b.add_argument("-q", "--quiet", action="store_true", help="no progress on standard error")
    b.add_argument("--per-class", type=int_range(1), default=10,
                   help="animal-mnist: images per class")
    b.set_defaults(func=run)

    q = sub.add_parser("query", help="classify a contour (CSV)")
    q.add_argument("index")
    q.add_argument("points", help="CSV contour, one x,y per line")
    q.add_argument("--classifier", choices=CLASSIFIERS, default="ellipsoid")
    q.add_argument("-k", type=int_range(1), default=1,
                   help="neighbours for knn; registration: distances averaged per class")
    q.add_argument("--group", choices=GROUPS, help="registration group (default: the index's)")
    q.add_argument("--shortlist", type=int_range(0),
                   help="shapes passed to registration (default: the index's; 0: none)")
    q.add_argument("--refine", type=int_range(0),
                   help="shortlisted shapes refined by ICP (default: the index's)")
    q.add_argument("--top", type=int_range(1), default=5, help="classes listed (default 5)")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=run)

    g = sub.add_parser("plot", help="draw the invariant space, the fits, a confusion matrix or "
                       "a query's registration")
    g.add_argument("index")
    g.add_argument("-o", "--output", required=True, type=output_path, help="PNG file")
    g.add_argument("--kind", choices=("scatter", "zero-sets", "confusion", "registration"),
                   default="scatter")
    g.add_argument("--points", help="registration: the query contour (CSV)")
    g.add_argument("--features", default="0,1", help="scatter: two feature columns")
    g.add_argument("--classes", help="comma-separated classes to draw (default: the first 12)")
    g.add_argument("--classifier", choices=CLASSIFIERS, default="ellipsoid")
    g.add_argument("--queries", type=int_range(1, 10_000), default=5,
                   help="confusion: random affine queries per shape (default 5)")
    g.add_argument("--missing", type=FRACTION, default=0.0,
                   help="confusion: fraction of each query's boundary removed (default 0)")
    g.add_argument("--seed", type=SEED, default=1)
    g.add_argument("-q", "--quiet", action="store_true", help="no progress on standard error")
    g.set_defaults(func=run)


def run(args) -> int:
    return {"build": _build, "query": _query, "plot": _plot}[args.action](args)


def _build(args) -> int:
    if args.dataset:
        fonts = None if not args.fonts else [f.strip() for f in args.fonts.split(",")]
        Progress("recognize", quiet=args.quiet).write(f"reading the {args.dataset} dataset")
        shapes, names = dataset_shapes(args.dataset, fonts=fonts, per_class=args.per_class), None
    else:
        files = directory_files(args.directory)
        shapes = [(label, read_contour(f)) for label, f in files]
        names = [str(f) for _, f in files]
    bar = Progress("fitting shapes", total=len(shapes), unit="shape", quiet=args.quiet)
    with bar, executor_from_args(args) as executor:
        index = ShapeIndex.build(shapes, args.catalog or DEFAULT_CATALOGS, method=args.method,
                                 augment=args.augment, drop=args.drop, seed=args.seed,
                                 close=not args.no_close, group=args.group,
                                 shortlist=args.shortlist, refine=args.refine,
                                 executor=executor, names=names,
                                 progress=lambda done, total: bar.update(1))
    path = index.save(args.output)
    print(f"indexed {len(index.points)} shapes in {len(index.classes)} classes "
          f"({len(index.features)} samples, {index.features.shape[1]} features) -> {path}")
    return 0


def _query(args) -> int:
    index = ShapeIndex.load(args.index)
    decision = index.classify(read_contour(args.points), args.classifier, args.k,
                              shortlist=args.shortlist, refine=args.refine, group=args.group)
    ranked = sorted(decision.scores.items(), key=lambda kv: kv[1])[: max(args.top, 1)]
    if args.json:
        out = decision.to_json_dict()
        out.update(classifier=args.classifier, index=str(args.index),
                   scores=dict(ranked))
        print(json.dumps(out, indent=1))
    else:
        stage = (args.classifier if decision.stage == "invariants"
                 else f"registration after {args.classifier}")
        print(f"{decision.label}  (score {decision.score:.4g}, margin {decision.margin:.4g}, "
              f"{stage})")
        for name, score in ranked:
            print(f"  {score:12.4g}  {name}")
    return 0


def _plot(args) -> int:
    from bracketalg.evaluators import plots

    index = ShapeIndex.load(args.index)
    classes = None if not args.classes else [c.strip() for c in args.classes.split(",")]
    if args.kind == "scatter":
        try:
            cols = tuple(int(c) for c in args.features.split(","))
        except ValueError:
            raise InputError(f"--features takes two integers, got {args.features!r}") from None
        if len(cols) != 2:
            raise InputError(f"--features takes two integers, got {args.features!r}")
        path = plots.plot_invariant_space(index, args.output, cols, classes)
    elif args.kind == "zero-sets":
        shapes = None
        if classes is not None:
            unknown = [c for c in classes if c not in index.classes]
            if unknown:
                raise InputError(f"classes not in the index: {unknown}")
            wanted = {index.classes.index(c) for c in classes}
            shapes = [k for k, c in enumerate(index.shape_class) if c in wanted]
        path = plots.plot_zero_sets(index, args.output, shapes)
    elif args.kind == "registration":
        if not args.points:
            raise InputError("--kind registration needs --points QUERY.csv")
        pts = read_contour(args.points)
        decision = index.classify(pts, args.classifier)
        path = plots.plot_registration(index, pts, decision, args.output)
    else:
        queries = affine_queries(index, args.queries, seed=args.seed, drop=args.missing)
        with Progress("classifying", total=len(queries), unit="query",
                      quiet=args.quiet) as bar:
            M = confusion_matrix(index, queries, args.classifier,
                                 progress=lambda done, total: bar.update(1))
        path = plots.plot_confusion(
            M, index.classes, args.output,
            f"random affine images, {args.missing:.0%} missing, {args.classifier}")
    print(f"wrote {Path(path)}")
    return 0
