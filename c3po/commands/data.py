"""``c3po data``: synthesise, prepare and look at NTU RGB+D skeleton data (docs/data.md)."""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("data", help="synthesise, prepare and show skeleton data")
    sub = p.add_subparsers(dest="data_command", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    synth = sub.add_parser("synth", help="write synthetic NTU-format .skeleton files")
    synth.add_argument("--out", required=True, help="output folder")
    synth.add_argument("--scenes-per-class", type=int, default=120, help="scenes per class (120)")
    synth.add_argument("--seed", type=int, default=0)
    synth.add_argument("--clean", action="store_true", help="also write clean/<stem>.npy")
    synth.add_argument("--json", action="store_true", help="print one JSON object at the end")
    synth.set_defaults(func=run_synth)

    from c3po.data.refine import MIN_FRAMES, NOISE_THRESHOLD_CM

    prep = sub.add_parser("prepare", help="parse, refine, align and split into one .npz")
    prep.add_argument("--raw", required=True, help="folder of .skeleton files (and clean/)")
    prep.add_argument("--out", required=True, help="prepared dataset file (.npz)")
    prep.add_argument(
        "--exclude", action="append", default=[], help="exclusion list file (repeatable)"
    )
    prep.add_argument("--seed", type=int, default=0, help="seed of the train/test split")
    prep.add_argument(
        "--strict", action="store_true", help="stop at the first malformed file (exit 2)"
    )
    prep.add_argument(
        "--noise-threshold",
        type=float,
        default=NOISE_THRESHOLD_CM,
        help=f"noise score above which a file is dropped, cm ({NOISE_THRESHOLD_CM:g})",
    )
    prep.add_argument(
        "--min-frames", type=int, default=MIN_FRAMES, help=f"shortest kept scene ({MIN_FRAMES})"
    )
    prep.add_argument(
        "--main-actor",
        action="store_true",
        help="recover multi-body files with the NTU main-actor heuristic",
    )
    prep.add_argument("--json", action="store_true", help="print one JSON object at the end")
    prep.set_defaults(func=run_prepare)

    show = sub.add_parser("show", help="draw a recording as a 3-D stick figure (.png or .gif)")
    show.add_argument(
        "file", help="the recording: .skeleton, .npy, .csv, .json or .c3d (as c3po retarget reads)"
    )
    from c3po.commands.retarget import add_layout_argument

    add_layout_argument(show)
    show.add_argument("--out", required=True, help="image to write: .png (one frame) or .gif")
    show.add_argument("--frame", type=int, default=None, help="0-based frame for a .png")
    show.add_argument("--aligned", action="store_true", help="draw in the torso frame")
    show.add_argument("--stride", type=int, default=2, help="GIF: every n-th frame (2)")
    show.add_argument("--max-frames", type=int, default=150, help="GIF: at most this many (150)")
    show.set_defaults(func=run_show)


def run_synth(args: argparse.Namespace) -> int:
    from pathlib import Path

    from c3po.commands.output import emit_json
    from c3po.data.synth import generate_dataset
    from c3po.utils.errors import C3POError

    if args.scenes_per_class < 1:
        raise C3POError("--scenes-per-class must be at least 1")
    if args.seed < 0:
        raise C3POError(f"--seed must be a non-negative integer, got {args.seed}")
    summary = generate_dataset(
        Path(args.out), scenes_per_class=args.scenes_per_class, seed=args.seed, clean=args.clean
    )
    n = sum(summary["files"].values())  # this run's files, not older ones in the folder
    print(f"wrote {n} .skeleton files to {args.out}" + (" (with clean/)" if args.clean else ""))
    others = len(list(Path(args.out).glob("*.skeleton"))) - n
    if others > 0:
        print(
            f"warning: {args.out} also holds {others} other .skeleton file(s), left as they "
            "were; c3po data prepare reads them too",
            file=sys.stderr,
        )
    if args.json:
        emit_json({"out": str(args.out), "files": n, **(summary or {})})
    return 0


def run_prepare(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.data.prepare import prepare, sidecar_path
    from c3po.utils.errors import C3POError

    if args.min_frames < 2:
        raise C3POError("--min-frames must be at least 2")
    if args.seed < 0:
        raise C3POError(f"--seed must be a non-negative integer, got {args.seed}")
    if not args.noise_threshold > 0:
        raise C3POError("--noise-threshold must be positive")
    report = prepare(
        args.raw,
        args.out,
        exclude=args.exclude,
        seed=args.seed,
        strict=args.strict,
        noise_threshold=args.noise_threshold,
        main_actor=args.main_actor,
        min_frames=args.min_frames,
        progress=True,
    )
    print(report.table())
    rate = report.frames_read / max(report.seconds, 1e-9)
    print(
        f"wrote {args.out} ({report.files} files, {report.frames_read:,} frames, {rate:,.0f} frames/s)"
    )
    if report.rejected["malformed"]:
        print(
            f"skipped {report.rejected['malformed']} malformed file(s); see "
            f"{sidecar_path(args.out, 'rejected.txt')} (or use --strict)",
            file=sys.stderr,
        )
    if args.json:
        emit_json(report.to_json())
    return 0


def run_show(args: argparse.Namespace) -> int:
    from c3po.data.show import render
    from c3po.utils.errors import C3POError

    for option, value in (("--stride", args.stride), ("--max-frames", args.max_frames)):
        if value < 1:
            raise C3POError(f"{option} must be at least 1, got {value}")
    n = render(
        args.file,
        args.out,
        frame=args.frame,
        aligned=args.aligned,
        stride=args.stride,
        max_frames=args.max_frames,
        layout=args.layout,
    )
    print(f"wrote {args.out} ({n} frame{'s' if n != 1 else ''})")
    return 0
