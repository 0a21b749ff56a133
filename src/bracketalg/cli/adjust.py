"""``bracketalg adjust SCENE OBS.json``: fit a constrained scene to images / 3D points;
``bracketalg adjust --simulate SCENE -o OBS.json``: synthetic observations and their truth."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bracketalg.adjust.multistart import adjust_multistart
from bracketalg.adjust.observations import read_observations, write_observations
from bracketalg.adjust.output import (
    adjusted_to_json,
    plot_wireframes,
    write_adjusted,
    write_obj,
    write_ply,
)
from bracketalg.adjust.simulate import simulate, write_truth
from bracketalg.adjust.solve import Loss, Method, Status, consequence_relations
from bracketalg.cli._options import (
    FRACTION,
    NONNEGATIVE_FLOAT,
    POSITIVE_FLOAT,
    SEED,
    executor_from_args,
    executor_parent,
    int_range,
    output_path,
)
from bracketalg.errors import InputError
from bracketalg.geometry.config import read_configuration

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "adjust",
        parents=[executor_parent()],
        help="fit a constrained 3D scene to images or 3D measurements (bundle adjustment)",
        description="Constrained model adjustment (Bondyfalat-Mourrain-Papadopoulo 2.1): "
        "the scene's constraints hold by construction (parameterization), as penalties, or "
        "not at all (free). With --simulate, write synthetic observations instead.",
    )
    p.add_argument("scene", help="configuration (.geo or .mpl)")
    p.add_argument("observations", nargs="?", help="bracketalg.observations/1 JSON file")
    p.add_argument("-o", "--output", metavar="FILE", type=output_path,
                   help="write bracketalg.adjusted/1 (with --simulate: the observations)")
    p.add_argument("--json", action="store_true", help="print the adjusted scene as JSON")
    p.add_argument("--method", choices=[m.value for m in Method],
                   default=Method.PARAMETERIZATION.value)
    p.add_argument("--consequences", action="store_true",
                   help="penalty: add the relations found by discovery")
    p.add_argument("--consequence-degree", type=int_range(1, 100), default=1, metavar="D",
                   help="degree of the discovered relations (default 1)")
    p.add_argument("--loss", choices=[x.value for x in Loss], default=Loss.LINEAR.value)
    p.add_argument("--f-scale", type=POSITIVE_FLOAT, default=2.0,
                   help="robust loss threshold, in sigmas (default 2)")
    p.add_argument("--penalty-sigma", type=POSITIVE_FLOAT, default=1e-5,
                   help="penalty: the constraints' residuals are divided by it (default 1e-5)")
    p.add_argument("--focal", action="store_true", help="adjust one focal length per camera")
    p.add_argument("--max-evaluations", type=int_range(1), default=400,
                   help="budget of residual evaluations (default 400)")
    p.add_argument("--png", metavar="FILE", type=output_path,
                   help="wireframe before/after (needs matplotlib)")
    p.add_argument("--ply", metavar="FILE", type=output_path, help="adjusted points as PLY")
    p.add_argument("--obj", metavar="FILE", type=output_path, help="planar faces as OBJ")
    p.add_argument("--seed", type=SEED, default=0,
                   help="seed of the constructive order, the frame and the generic guesses")
    p.add_argument("--starts", type=int_range(1, 1000), default=1, metavar="N",
                   help="multi-start: adjust from seeds SEED..SEED+N-1 (in parallel with "
                   "--executor) and keep the least cost (default 1)")
    sim = p.add_argument_group("simulation (--simulate)")
    sim.add_argument("--simulate", action="store_true",
                     help="write synthetic observations of SCENE to -o (and the truth)")
    sim.add_argument("--truth", metavar="FILE", type=output_path,
                     help="where the truth goes (default: OUTPUT with .truth.json)")
    sim.add_argument("--cameras", type=int_range(1, 1000), default=8)
    sim.add_argument("--noise", type=NONNEGATIVE_FLOAT, default=1.0, help="pixel noise (px)")
    sim.add_argument("--outliers", type=FRACTION, default=0.0, help="fraction of wrong matches")
    sim.add_argument("--rotation-deg", type=NONNEGATIVE_FLOAT, default=0.5,
                     help="perturbation of the initial rotations (degrees)")
    sim.add_argument("--translation", type=NONNEGATIVE_FLOAT, default=0.01,
                     help="perturbation of the initial centres (fraction of the distance)")
    sim.add_argument("--points3d-noise", type=NONNEGATIVE_FLOAT, default=None, metavar="F",
                     help="also write 3D points with noise F times the scene radius")
    sim.add_argument("--no-images", action="store_true", help="write no images")
    p.set_defaults(func=run)


def run(args) -> int:
    config = read_configuration(args.scene)
    if args.simulate:
        return _simulate(args, config)
    if args.observations is None:
        raise InputError("give the observations file (or --simulate)")
    kinds = config.normalized.kinds
    obs = read_observations(args.observations, points=kinds)
    nobs = sum(len(im.points) for im in obs.images)
    print(f"adjust: {len(obs.observed_points)} points, {nobs} image observations, "
          f"{len(obs.points3d)} 3D points; method {args.method}", file=sys.stderr)
    consequences = False
    if args.consequences and args.method == Method.PENALTY.value:
        print(f"adjust: discovering the consequences of degree <= {args.consequence_degree}",
              file=sys.stderr)
        consequences = consequence_relations(config, args.consequence_degree, args.seed)
        print(f"adjust: {len(consequences)} relations", file=sys.stderr)
    elif args.consequences:
        consequences = True  # refused by the library: they need the penalty method
    def said(k: int, start) -> None:
        if args.starts > 1:
            cost = "no realization" if start.cost is None else f"cost {start.cost:.6g}"
            print(f"adjust: start {k + 1}/{args.starts} (seed {start.seed}): {cost}",
                  file=sys.stderr)

    with executor_from_args(args) as executor:
        run_ = adjust_multistart(
            config, obs, args.starts, seed=args.seed, executor=executor, on_start=said,
            method=args.method, loss=args.loss, consequences=consequences,
            consequence_degree=args.consequence_degree, penalty_sigma=args.penalty_sigma,
            f_scale=args.f_scale, focal=args.focal, max_evaluations=args.max_evaluations,
        )
    result = run_.best
    if args.starts > 1:
        print(f"adjust: best of {args.starts} starts: seed {run_.seed} (cost "
              f"{result.cost:.6g})", file=sys.stderr)
    data = adjusted_to_json(config, result)
    if args.output:
        write_adjusted(args.output, config, result)
    if args.ply:
        write_ply(args.ply, result)
    if args.obj:
        write_obj(args.obj, config, result)
    if args.png:
        plot_wireframes(args.png, config, result)
    if args.json:
        print(json.dumps(data, indent=1))
        return _exit_status(result)
    print(f"method: {data['method']} (loss {data['loss']}), {data['status']}, "
          f"{data['iterations']} iterations, {data['seconds']:.3f} s")
    if data["rms_reprojection_px"] is not None:
        print(f"rms reprojection: {data['rms_reprojection_px']:.4f} px")
    if data["rms_3d"] is not None:
        print(f"rms 3D residual: {data['rms_3d']:.6g}")
    print(f"max constraint residual: {data['max_constraint_residual']:.3g}")
    if result.free_objects:
        free = ", ".join(f"{n} ({k})" for n, k in result.free_objects.items())
        print(f"free objects: {free}")
    print(f"gauge: {data['gauge']}")
    if result.consequences:
        print(f"consequences used: {result.consequences}")
    down = [r for r in data["residuals"] if r["weight"] < 0.5]
    if down:
        print(f"down-weighted observations: {len(down)} "
              f"({', '.join(r['camera'] + ':' + r['point'] for r in down[:8])}"
              f"{', ...' if len(down) > 8 else ''})")
    return _exit_status(result)


def _exit_status(result) -> int:
    """0 for a converged adjustment; 3 (no result to rely on) otherwise, with the reason."""
    if result.status is Status.CONVERGED:
        return 0
    print(f"adjust: {result.status.value}; the scene written is not an adjusted model",
          file=sys.stderr)
    return 3


def _simulate(args, config) -> int:
    if not args.output:
        raise InputError("--simulate needs -o OBS.json")
    obs, truth = simulate(
        config, cameras=args.cameras, noise=args.noise, seed=args.seed,
        outliers=args.outliers, rotation_deg=args.rotation_deg, translation=args.translation,
        images=not args.no_images, points3d_noise=args.points3d_noise,
    )
    write_observations(args.output, obs)
    out = Path(args.output)
    truth_path = args.truth or str(out.with_name(out.stem + ".truth.json"))
    write_truth(truth_path, truth)
    nobs = sum(len(im.points) for im in obs.images)
    print(f"simulated {len(obs.cameras)} cameras, {nobs} image observations, "
          f"{len(obs.points3d)} 3D points -> {args.output} (truth: {truth_path})",
          file=sys.stderr)
    return 0
