"""``c3po teach``: the simulated teacher writes phase 3's ground truth (docs/phase3.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

DESCRIPTION = (
    "Pose the robot, frame by frame, like a person teaching it directly would (paper Sec. "
    "IV-D): frames sampled per class from the prepared dataset's training split only, arms "
    "fitted to the arm directions (the phase-2 reward, Eq. 6-7), wrists turned to the hand "
    "and thumb, head to the neck-head direction, plus Gaussian teaching noise on every angle. "
    "Writes the ground-truth file that phase 3 fine-tunes on and that real recordings use "
    "too (format in docs/phase3.md), and reports the teacher's own quality."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po teach`` to the subcommand parsers."""
    p = subparsers.add_parser(
        "teach", help="write taught postures (phase 3's ground truth)", description=DESCRIPTION
    )
    p.add_argument("--robot", required=True, metavar="NAME|PATH", help="robot name or folder")
    p.add_argument("--out", required=True, metavar="FILE.npz", help="ground-truth file to write")
    p.add_argument("--frames-per-class", type=int, default=512, metavar="N",
                   help="training frames sampled per class (default 512, as the paper)")  # fmt: skip
    p.add_argument("--noise", type=float, default=0.01, metavar="RAD",
                   help="teaching noise: std of the Gaussian on each joint angle, rad "
                   "(default 0.01)")  # fmt: skip
    p.add_argument("--rest-weight", type=float, default=None, metavar="W",
                   help="rest-pose prior on the head joints, per rad^2, scaled up for the joints "
                   "the head direction barely shows, e.g. a yaw (default 0.1; 0: match the "
                   "direction alone)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="seed of sampling, fit and noise (0)")
    p.add_argument("--data", default=None, metavar="FILE.npz",
                   help="prepared dataset (default: the embedded synthetic set)")  # fmt: skip
    p.add_argument("--watch", choices=("auto", "clean", "raw"), default="auto",
                   help="skeleton the teacher matches: clean (noise-free, synthetic data), raw, "
                   "or auto: clean when the dataset has it (default)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress display on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``c3po teach``: teach, write the file, print the quality report."""
    from c3po.commands.output import emit_json
    from c3po.robots import load_robot
    from c3po.teach import TeacherConfig, save_ground_truth, teach, teacher_quality
    from c3po.train.phase1 import open_prepared
    from c3po.utils.errors import C3POError

    config = TeacherConfig(
        frames_per_class=args.frames_per_class,
        noise=args.noise,
        seed=args.seed,
        watch=args.watch,
        rest_weight=TeacherConfig.rest_weight if args.rest_weight is None else args.rest_weight,
    )
    config.check()
    if Path(args.out).is_dir():
        raise C3POError(f"{args.out}: is a folder, expected a file name")
    robot = load_robot(args.robot)
    prepared = open_prepared(args.data)
    gt = teach(robot, prepared, config, show_progress=not args.no_progress)
    path = save_ground_truth(args.out, gt)
    quality = teacher_quality(robot, gt, prepared)
    print(report(robot.name, path, gt.provenance, quality))
    if args.json:
        emit_json({"out": str(path), "robot": robot.name, **quality})
    return 0


def report(robot: str, path: object, provenance: dict, quality: dict) -> str:
    """The human-readable summary of one teaching run."""
    lines = [
        f"{path}: {quality['frames']} taught postures for {robot} "
        f"(watching the {provenance['watch']} skeleton, noise {provenance['noise']} rad, "
        f"seed {provenance['seed']})",
        f"  phase-2 reward (Eq. 6-7) vs raw skeleton: {quality['reward_raw']:.3f}"
        + (f", vs clean: {quality['reward_clean']:.3f}" if "reward_clean" in quality else ""),
    ]
    residual = [
        f"{k[:-4].replace('_', ' ')} {v:.1f}" for k, v in quality.items() if k.endswith("_deg")
    ]
    if residual:
        lines.append("  residual angle to the watched skeleton (deg): " + ", ".join(residual))
    for name, row in quality["per_class"].items():
        lines.append(f"  {name:<15} {row['frames']:>5} frames  reward raw {row['reward_raw']:.3f}")
    return "\n".join(lines)
