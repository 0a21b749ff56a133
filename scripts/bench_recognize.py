"""Benchmark shape recognition against OpenCV's Hu moments and ``cv2.matchShapes``.

(a) glyphs: identify the exact outline among all glyph outlines (26 capitals x the bundled
    fonts) from a query with a random rotation, 0.5-2x scale, translation, start point and
    0 / 5 / 10 % of the boundary missing;
(b) the same with random affine distortions (the thesis' ranges) and 5 % missing;
(c) Animal-MNIST: 1-nearest-class of rotated test silhouettes.

OpenCV is optional (``pip install opencv-python-headless``, or ``bracketalg[bench]``); without
it the peers are skipped.
Usage: ``python scripts/bench_recognize.py [--queries 100] [--augment 20] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from bracketalg.evaluators.recognize import (
    ShapeIndex,
    drop_arc,
    glyph_shapes,
    random_affine,
    random_similarity,
)

try:
    import cv2
except ImportError:  # optional peer
    cv2 = None


def hu_vector(pts: np.ndarray) -> np.ndarray:
    hu = cv2.HuMoments(cv2.moments(pts.astype(np.float32).reshape(-1, 1, 2))).ravel()
    return -np.sign(hu) * np.log10(np.abs(hu) + 1e-300)


def cv_contour(pts: np.ndarray) -> np.ndarray:
    return pts.astype(np.float32).reshape(-1, 1, 2)


CLASSIFIERS = (("ellipsoid", "ellipsoid", 1), ("mahalanobis", "mahalanobis", 1),
               ("knn", "knn", 1), ("knn5", "knn", 5))


def run_queries(index, database, labels, queries, classifiers=CLASSIFIERS, group="affine",
                shortlist=40, refine=8, verify_with=("ellipsoid", 1)):
    """Top-1 accuracy of the two-stage decision (``verified``: invariant shortlist of
    ``shortlist`` shapes by ``verify_with``, of which the ``refine`` best aligned by the
    rotation search are screened by ICP, then the registration distance over ``group``), of the
    invariant-space classifiers alone (name, classifier, k), of the shortlist's recall, and of
    the peers (nearest database shape); the time is that of the two-stage decision."""
    hits = {"verified": 0, "recall": 0} | {name: 0 for name, _, _ in classifiers}
    seconds, margins = [], []
    if cv2 is not None:
        hits.update(hu=0, matchShapes=0)
        hu_db = np.array([hu_vector(p) for p in database])
        cv_db = [cv_contour(p) for p in database]
    for label, pts in queries:
        t0 = time.perf_counter()
        feats = index.featurize(pts, check_simple=False)
        decision = index.verify(pts, feats, *verify_with, shortlist=shortlist, refine=refine,
                                group=group)
        seconds.append(time.perf_counter() - t0)  # one query: fits, features, both stages
        hits["verified"] += decision.label == label
        margins.append(decision.margin)
        cand = index.shortlist(feats, *verify_with, shortlist)
        hits["recall"] += label in {index.classes[int(index.shape_class[c])] for c in cand}
        scores = {name: index.scores(feats, c, k)[0] for name, c, k in classifiers}
        for name in scores:
            hits[name] += index.classes[int(np.argmin(scores[name]))] == label
        if cv2 is not None:
            hits["hu"] += labels[int(np.argmin(np.abs(hu_db - hu_vector(pts)).sum(1)))] == label
            q = cv_contour(pts)
            d = [cv2.matchShapes(q, c, cv2.CONTOURS_MATCH_I1, 0.0) for c in cv_db]
            hits["matchShapes"] += labels[int(np.argmin(d))] == label
    out = {k: round(v / len(queries), 3) for k, v in hits.items()}
    out["ms_per_query"] = round(1e3 * float(np.median(seconds)), 2)
    out["ms_per_query_p90"] = round(1e3 * float(np.quantile(seconds, 0.9)), 2)
    out["median_margin"] = round(float(np.median(margins)), 4)
    return out


def glyph_queries(shapes, n, rng, affine: bool, missing: float):
    names = list(shapes)
    out = []
    for _ in range(n):
        name = names[int(rng.integers(len(names)))]
        A, t = (random_affine if affine else random_similarity)(1, rng)
        pts = shapes[name] @ A[0].T + t[0]
        out.append((name, drop_arc(pts, missing, rng)))  # also a random start point
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--augment", type=int, default=20)
    ap.add_argument("--drop", type=float, default=0.12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fit-c", type=float, default=None, help="3L level-set offset")
    ap.add_argument("--skip-animal", action="store_true")
    ap.add_argument("--fonts", type=int, default=None, help="use only the first N fonts")
    ap.add_argument("--animal-train", type=int, default=30)
    ap.add_argument("--animal-test", type=int, default=10)
    ap.add_argument("--shortlist", type=int, default=40,
                    help="glyphs: shapes passed to registration per query (default 40)")
    ap.add_argument("--refine", type=int, default=8,
                    help="glyphs: of which screened by ICP (default 8)")
    ap.add_argument("--animal-shortlist", type=int, default=300,
                    help="Animal-MNIST: training shapes passed to registration (default 300)")
    ap.add_argument("--animal-refine", type=int, default=12,
                    help="Animal-MNIST: of which screened by ICP (default 12)")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    results: dict = {"seed": args.seed, "opencv": None if cv2 is None else cv2.__version__}

    from bracketalg.evaluators.recognize import GLYPH_FONTS

    fonts = GLYPH_FONTS[: args.fonts] if args.fonts else GLYPH_FONTS
    shapes = glyph_shapes(fonts, n_points=400)
    t0 = time.perf_counter()
    index = ShapeIndex.build(shapes, augment=args.augment, drop=args.drop, seed=args.seed,
                             c=args.fit_c)
    results["glyphs"] = {"outlines": len(shapes), "build_s": round(time.perf_counter() - t0, 1)}
    labels = list(shapes)
    database = [shapes[k] for k in labels]
    for missing in (0.0, 0.05, 0.10):
        q = glyph_queries(shapes, args.queries, rng, affine=False, missing=missing)
        # the query group is the similarity group: registration over it
        results["glyphs"][f"similarity_missing_{missing:.2f}"] = run_queries(
            index, database, labels, q, group="similarity", shortlist=args.shortlist,
            refine=args.refine)
        print("glyphs, similarity, missing", missing, results["glyphs"]
              [f"similarity_missing_{missing:.2f}"], flush=True)
    q = glyph_queries(shapes, args.queries, rng, affine=True, missing=0.05)
    results["glyphs"]["affine_missing_0.05"] = run_queries(
        index, database, labels, q, group="affine", shortlist=args.shortlist,
        refine=args.refine)
    print("glyphs, affine, missing 0.05", results["glyphs"]["affine_missing_0.05"], flush=True)

    try:
        from bracketalg import datasets

        if args.skip_animal:
            raise ImportError("--skip-animal")
        data = datasets.animal_mnist(per_class=args.animal_train + args.animal_test)
    except ImportError as exc:
        results["animal_mnist"] = f"skipped: {exc}"
    else:
        by_class: dict[str, list] = {}
        for name, pts in data:
            by_class.setdefault(name, []).append(pts)
        train = [(c, p) for c, ps in by_class.items() for p in ps[: args.animal_train]]
        test = [(c, p) for c, ps in by_class.items() for p in ps[args.animal_train:]]
        t0 = time.perf_counter()
        aindex = ShapeIndex.build(train, augment=max(args.augment // 4, 2), drop=0.0,
                                  seed=args.seed, c=args.fit_c)
        build_s = time.perf_counter() - t0
        queries = []
        for c, p in test:
            A, t = random_similarity(1, rng, scale=(1.0, 1.0))
            queries.append((c, p @ A[0].T + t[0]))
        # peers: nearest training silhouette
        res = run_queries(aindex, [p for _, p in train], [c for c, _ in train], queries,
                          group="similarity", shortlist=args.animal_shortlist,
                          refine=args.animal_refine, verify_with=("knn", 1))
        res.update(train=len(train), test=len(test), build_s=round(build_s, 1))
        results["animal_mnist"] = res
        print("animal-mnist, rotated", res, flush=True)
    if args.json:
        from bracketalg.fileio import atomic_write_json

        atomic_write_json(args.json, results)
    print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
