"""``bracketalg scan FILE...``: planes, edges, objects and relations of laser range scans
(several files in parallel on the executor of ``--executor``);
``bracketalg scan simulate SCENE.json -o SCAN.npz``: a simulated scan of polyhedra."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bracketalg.cli._options import (
    executor_choice,
    executor_from_args,
    executor_parent,
    float_range,
    output_path,
)
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InputError
from bracketalg.scan.batch import analyze_files
from bracketalg.scan.io import read_scan
from bracketalg.scan.model import ScanScene, SegmentMethod
from bracketalg.scan.output import scene_json, write_geo, write_observations, write_scene
from bracketalg.scan.pipeline import ScanParams, analyze
from bracketalg.scan.simulate import read_polyhedra, write_simulation

__all__ = [
    "register",
    "run",
]


_PROGRESS = 100_000  # returns above which the stages of a single scan report on stderr

STEM = "{stem}"
"""In an output name, the scan's file name without its suffix (several scans)."""

_OUTPUTS = ("output", "geo", "observations", "png")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "scan",
        parents=[executor_parent()],
        help="planes, edges, objects and relations of a range scan (or: scan simulate)",
        description="Analyse a laser range scan (.npz range image or grid, .npy/.xyz/.ply "
        "cloud) into planes, inner edges, vertices, objects and chi-square tested relations. "
        "Several files are analysed in parallel with --executor; their output names then "
        "hold {stem} (the file name without its suffix). "
        "'bracketalg scan simulate SCENE.json -o SCAN.npz' ray-casts a polyhedra scene.",
    )
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="scan file(s), or 'simulate' followed by a polyhedra scene")
    p.add_argument("-o", "--output", metavar="FILE", type=output_path,
                   help="scene JSON (bracketalg.scene/1); with simulate: the scan .npz")
    p.add_argument("--geo", metavar="FILE", type=output_path,
                   help="write the 3D configuration (.geo)")
    p.add_argument("--observations", metavar="FILE", type=output_path,
                   help="write the vertices as bracketalg.observations/1 (for adjust)")
    p.add_argument("--png", metavar="FILE", type=output_path,
                   help="segmented range image and 3D wireframe")
    p.add_argument("--json", action="store_true",
                   help="print the scene JSON (several scans: a list)")
    p.add_argument("--method", choices=[m.value for m in SegmentMethod], default="hierarchical",
                   help="segmentation (default: the report's hierarchical clustering)")
    p.add_argument("--alpha", type=float_range(0.0, 1.0, lo_open=True, hi_open=True),
                   default=1e-4,
                   help="significance level of the relation tests (default 1e-4)")
    p.add_argument("--timeout", type=float_range(0.0, 86400.0), metavar="S",
                   help="give up after S seconds per scan (at most 86400)")
    p.set_defaults(func=run)


def _simulate(args) -> int:
    if len(args.files) != 2 or not args.output:
        raise InputError("scan simulate needs one scene file and -o SCAN.npz")
    scan_path, truth_path = write_simulation(read_polyhedra(args.files[1]), args.output)
    print(f"wrote {scan_path} and {truth_path}")
    return 0


def _named(template: str, path: str) -> str:
    return template.replace(STEM, Path(path).stem)


def _check_templates(args) -> None:
    """Several scans: every output name must hold {stem}, and the names must differ."""
    stems = [Path(f).stem for f in args.files]
    if len(set(stems)) < len(stems):
        raise InputError("two scans have the same file name without suffix: their outputs "
                         "would overwrite each other")
    for name in _OUTPUTS:
        value = getattr(args, name)
        if value is not None and STEM not in value:
            raise InputError(f"--{name} {value}: with several "
                             f"scans the name must hold {STEM} (e.g. out/{STEM}.json)")


def _write(args, path: str, scene: ScanScene) -> None:
    """The files of one scan, as soon as it is analysed."""
    if args.output:
        write_scene(scene, _named(args.output, path))
    if args.geo:
        write_geo(scene, _named(args.geo, path))
    if args.observations:
        write_observations(scene, _named(args.observations, path))
    if args.png:
        from bracketalg.scan.pictures import plot_scene  # matplotlib is optional

        plot_scene(read_scan(path), scene, _named(args.png, path))


def run(args) -> int:
    if args.files[0] == "simulate":
        return _simulate(args)
    if len(args.files) > 1:
        _check_templates(args)
    params = ScanParams(method=SegmentMethod(args.method), alpha=args.alpha)

    def finished(i: int, scene: ScanScene) -> None:
        _write(args, args.files[i], scene)
        print(f"scan: {args.files[i]}: {len(scene.planes)} planes, {len(scene.edges)} "
                  f"edges, {len(scene.objects)} objects", file=sys.stderr)

    executor_choice(args)  # contradictory options are refused, even for one scan
    if len(args.files) == 1:  # one scan is one job: here, its stages reporting as they go
        scan = read_scan(args.files[0])
        deadline = Deadline(args.timeout) if args.timeout else NEVER
        scenes = [analyze(scan, params, _say if scan.count > _PROGRESS else None, deadline)]
        _write(args, args.files[0], scenes[0])
    else:
        with executor_from_args(args) as executor:
            scenes = analyze_files(args.files, params, executor, seconds=args.timeout or None,
                                   on_scene=finished)
    if args.json:
        data = [scene_json(scene) for scene in scenes]
        print(json.dumps(data[0] if len(data) == 1 else data, indent=1))
        return 0
    for scene in scenes:
        _print(scene)
    return 0


def _say(msg: str) -> None:
    print(f"scan: {msg}", file=sys.stderr)


def _print(scene: ScanScene) -> None:
    print(f"{scene.source}: {scene.points} returns, noise {scene.sigma * 1000:.2f} mm")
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
