"""``bracketalg scan FILE``: planes, edges, objects and relations of a laser range scan;
``bracketalg scan simulate SCENE.json -o SCAN.npz``: a simulated scan of polyhedra."""

from __future__ import annotations

import json
import sys

from bracketalg.cli._options import float_range, output_path
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InputError
from bracketalg.scan.io import read_scan
from bracketalg.scan.model import SegmentMethod
from bracketalg.scan.output import scene_json, write_geo, write_observations, write_scene
from bracketalg.scan.pipeline import ScanParams, analyze
from bracketalg.scan.simulate import read_polyhedra, write_simulation

__all__ = [
    "register",
    "run",
]


_PROGRESS = 100_000  # returns above which stages report on stderr


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "scan",
        help="planes, edges, objects and relations of a range scan (or: scan simulate)",
        description="Analyse a laser range scan (.npz range image or grid, .npy/.xyz/.ply "
        "cloud) into planes, inner edges, vertices, objects and chi-square tested relations. "
        "'bracketalg scan simulate SCENE.json -o SCAN.npz' ray-casts a polyhedra scene.",
    )
    p.add_argument("file", help="scan file, or 'simulate' followed by a polyhedra scene")
    p.add_argument("scene", nargs="?", help="(simulate) the bracketalg.polyhedra/1 scene")
    p.add_argument("-o", "--output", metavar="FILE", type=output_path,
                   help="scene JSON (bracketalg.scene/1); with simulate: the scan .npz")
    p.add_argument("--geo", metavar="FILE", type=output_path,
                   help="write the 3D configuration (.geo)")
    p.add_argument("--observations", metavar="FILE", type=output_path,
                   help="write the vertices as bracketalg.observations/1 (for adjust)")
    p.add_argument("--png", metavar="FILE", type=output_path,
                   help="segmented range image and 3D wireframe")
    p.add_argument("--json", action="store_true", help="print the scene JSON")
    p.add_argument("--method", choices=[m.value for m in SegmentMethod], default="hierarchical",
                   help="segmentation (default: the report's hierarchical clustering)")
    p.add_argument("--alpha", type=float_range(0.0, 1.0, lo_open=True, hi_open=True),
                   default=1e-4,
                   help="significance level of the relation tests (default 1e-4)")
    p.add_argument("--timeout", type=float_range(0.0, 86400.0), metavar="S",
                   help="give up after S seconds (at most 86400)")
    p.set_defaults(func=run)


def _simulate(args) -> int:
    if not args.scene or not args.output:
        raise InputError("scan simulate needs a scene file and -o SCAN.npz")
    scan_path, truth_path = write_simulation(read_polyhedra(args.scene), args.output)
    print(f"wrote {scan_path} and {truth_path}")
    return 0


def run(args) -> int:
    if args.file == "simulate":
        return _simulate(args)
    if args.scene:
        raise InputError(f"unexpected argument {args.scene!r} (only 'simulate' takes a scene)")
    scan = read_scan(args.file)
    loud = scan.count > _PROGRESS

    def progress(msg: str) -> None:
        if loud:
            print(f"scan: {msg}", file=sys.stderr)

    params = ScanParams(method=SegmentMethod(args.method), alpha=args.alpha)
    deadline = Deadline(args.timeout) if args.timeout else NEVER
    scene = analyze(scan, params, progress, deadline)
    if args.output:
        write_scene(scene, args.output)
    if args.geo:
        write_geo(scene, args.geo)
    if args.observations:
        write_observations(scene, args.observations)
    if args.png:
        from bracketalg.scan.pictures import plot_scene  # matplotlib is optional

        plot_scene(scan, scene, args.png)
    if args.json:
        print(json.dumps(scene_json(scene), indent=1))
        return 0
    print(f"{scan.source}: {scene.points} returns, noise {scene.sigma * 1000:.2f} mm")
    for pl in scene.planes:
        n = pl.normal
        print(f"  {pl.name:>4} n = ({n[0]:+.4f} {n[1]:+.4f} {n[2]:+.4f}) d = {pl.offset:+.4f}"
              f"  {pl.inliers} returns, rms {pl.rms * 1000:.2f} mm")
    for e in scene.edges:
        a, b = e.endpoints
        print(f"  {e.name:>4} {e.planes[0]}/{e.planes[1]} {'convex' if e.convex else 'concave'}"
              f"  length {float(((b - a) ** 2).sum() ** 0.5):.3f} m")
    for o in scene.objects:
        print(f"  {o.name:>4} {' '.join(o.planes)}")
    for r in scene.relations:
        print(f"  {r.kind.value} {' '.join(r.objects)}  chi2 {r.statistic:.3g} (dof {r.dof})")
    print(f"{len(scene.planes)} planes, {len(scene.edges)} edges, {len(scene.vertices)} "
          f"vertices, {len(scene.objects)} objects, {len(scene.relations)} relations")
    return 0
