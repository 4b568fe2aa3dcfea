"""``c3po data``: synthesise, import, film, prepare and look at skeleton data (docs/data.md)."""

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

    work = sub.add_parser(
        "workspace",
        help="draw arm motion over the whole workspace of a human arm into a mocap set (.npz)",
        description="Random smooth arm paths of synthetic performers (heights 1.45-1.95 m): "
        "each wrist between random waypoints over the reachable sphere about its shoulder, "
        "the elbow between the directions a human elbow takes. Written as a mocap set, which "
        "`c3po data kinect` films and `c3po data prepare --raw` reads (docs/data.md, "
        '"The training mix").',
    )
    work.add_argument("--out", required=True, help="the set to write (.npz)")
    work.add_argument("--clips", type=int, default=120, help="clips, 90-180 frames each (120)")
    work.add_argument("--seed", type=int, default=0)
    work.add_argument("--json", action="store_true", help="print one JSON object at the end")
    work.set_defaults(func=run_workspace)

    from c3po.data.refine import MIN_FRAMES, NOISE_THRESHOLD_CM

    imp = sub.add_parser(
        "import",
        help="read a folder of motion capture (BVH, ASF/AMC, ...) into one compact set (.npz)",
        description="Read every recording under SRC (BVH, ASF/AMC, C3D, MediaPipe, .npy/.csv: "
        "any file `c3po retarget` takes), map it to the 25 Kinect joints at 30 Hz and store the "
        "clean joints, each clip's class and subject (labels.csv, HDM05/NTU/CMU names, folders: "
        "docs/data.md) in one file that `c3po data prepare --raw` and `c3po data kinect` read.",
    )
    imp.add_argument("src", help="folder of recordings (searched recursively) or one file")
    imp.add_argument("--out", required=True, help="the set to write (.npz)")
    imp.add_argument("--classes", default=None, metavar="A,B,...",
                     help="keep only clips of these classes")  # fmt: skip
    imp.add_argument("--subject-regex", default=None, metavar="REGEX",
                     help="the subject from each file name: the regex's first group")  # fmt: skip
    imp.add_argument("--max-seconds", type=float, default=None, metavar="S",
                     help="keep at most the first S seconds of each clip")  # fmt: skip
    from c3po.commands.retarget import add_mocap_arguments

    add_mocap_arguments(imp, asf=False)
    imp.add_argument("--licence", default="", help="the data's licence, kept in the set")
    imp.add_argument("--attribution", default="", help="the attribution the licence asks for")
    imp.add_argument("--json", action="store_true", help="print one JSON object at the end")
    imp.set_defaults(func=run_import)

    kin = sub.add_parser(
        "kinect",
        help="film clean motion through a virtual Kinect: .skeleton files with clean/ truth",
        description="Apply the synthetic set's Kinect v2 sensor model (NTU capture setups, three "
        "cameras, jitter, occlusion errors, tracking states) to the clean clips of a mocap set or "
        "folder of recordings; write one .skeleton file per clip and camera, clean/<stem>.npy "
        "and labels.csv, ready for `c3po data prepare` (docs/data.md).",
    )
    kin.add_argument("source", help="mocap set (.npz, `c3po data import`) or folder of recordings")
    kin.add_argument("--out", required=True, help="output folder")
    kin.add_argument("--seed", type=int, default=0)
    kin.add_argument("--cameras", default="1,2,3", metavar="1,2,3",
                     help="NTU cameras filming each clip (default all three)")  # fmt: skip
    kin.add_argument("--json", action="store_true", help="print one JSON object at the end")
    kin.set_defaults(func=run_kinect)

    merge = sub.add_parser(
        "merge",
        help="merge prepared datasets (train on several sources: synthetic and real)",
        description="One prepared dataset of several: every input's training split in the "
        "training split, every test split in the test split, each input's own split kept "
        "(docs/data.md). 'default' names the embedded synthetic set.",
    )
    merge.add_argument("inputs", nargs="+", metavar="DATA.npz|default")
    merge.add_argument("--out", required=True, help="the merged dataset (.npz)")
    merge.add_argument("--repeat", default=None, metavar="N1,N2,...",
                       help="how many times each input's training split appears (its share; "
                       "default 1 each)")  # fmt: skip
    merge.add_argument("--json", action="store_true", help="print one JSON object at the end")
    merge.set_defaults(func=run_merge)

    prep = sub.add_parser("prepare", help="parse, refine, align and split into one .npz")
    prep.add_argument("--raw", required=True,
                      help="folder of recordings (NTU .skeleton files with clean/, or any "
                      "recordings, labelled by labels.csv, their names or folders), or a mocap "
                      "set .npz")  # fmt: skip
    prep.add_argument("--classes", default="auto", metavar="auto|ntu|all|A,B,...",
                      help="classes to keep: auto (the paper's six of NTU recordings, all of "
                      "others; default), ntu, all, or a list")  # fmt: skip
    prep.add_argument("--split", default="scene", choices=("scene", "subject"),
                      help="hold out scenes per class (default, as the paper) or whole "
                      "subjects")  # fmt: skip
    prep.add_argument("--test-subjects", default=None, metavar="A,B,...",
                      help="the subjects to hold out (implies --split subject; default: drawn "
                      "with --seed)")  # fmt: skip
    prep.add_argument("--test-fraction", type=float, default=None, metavar="F",
                      help="share of scenes held out (default 0.1); 1: an evaluation-only "
                      "file")  # fmt: skip
    prep.add_argument("--subject-regex", default=None, metavar="REGEX",
                      help="the subject from each file name: the regex's first group")  # fmt: skip
    from c3po.commands.retarget import add_layout_argument

    add_layout_argument(prep, ".npy / .csv recordings: ")
    add_mocap_arguments(prep, asf=False)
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
    add_layout_argument(show)
    from c3po.commands.retarget import add_format_argument

    add_format_argument(show)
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
    from c3po.data.refine import TEST_FRACTION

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
        classes=args.classes,
        split=args.split,
        test_subjects=_names(args.test_subjects),
        subject_regex=args.subject_regex,
        test_fraction=TEST_FRACTION if args.test_fraction is None else args.test_fraction,
        layout=args.layout,
        units=args.units,
        joint_map=args.joint_map,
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


def _names(text: str | None) -> list[str] | None:
    """A comma-separated option as a list (None stays None)."""
    return None if text is None else [t.strip() for t in text.split(",") if t.strip()]


def run_import(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.data.mocap_set import import_mocap
    from c3po.utils.errors import C3POError

    if not args.out.endswith(".npz"):
        raise C3POError(f"--out: {args.out}: expected a .npz file name (e.g. set.npz)")
    result = import_mocap(
        args.src, args.out, subject_regex=args.subject_regex, classes=_names(args.classes),
        max_seconds=args.max_seconds, units=args.units, joint_map=args.joint_map,
        licence=args.licence,
        attribution=args.attribution, progress=True,
    )  # fmt: skip
    per_class: dict[str, list[int]] = {}
    for clip in result:
        entry = per_class.setdefault(clip.cls, [0, 0])
        entry[0] += 1
        entry[1] += len(clip.joints)
    subjects = sorted({c.subject for c in result if c.subject})
    print(f"{'Class':<36}{'Clips':>7}{'Frames':>9}")
    for cls, (n, f) in sorted(per_class.items()):
        print(f"{cls:<36}{n:>7}{f:>9,}")
    print(f"{'All':<36}{len(result):>7}{result.frames:>9,}")
    print(f"subjects: {', '.join(subjects) or 'unknown'}")
    print(f"wrote {args.out} ({len(result)} clips, {result.frames:,} frames at 30 Hz)")
    if args.json:
        emit_json({"out": args.out, "clips": len(result), "frames": result.frames,
                   "classes": {k: {"clips": v[0], "frames": v[1]} for k, v in per_class.items()},
                   "subjects": subjects})  # fmt: skip
    return 0


def run_workspace(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.data.workspace import write_workspace_set
    from c3po.utils.errors import C3POError

    if not args.out.endswith(".npz"):
        raise C3POError(f"--out: {args.out}: expected a .npz file name (e.g. workspace.npz)")
    if args.clips < 1:
        raise C3POError(f"--clips must be a positive integer, got {args.clips}")
    if args.seed < 0:
        raise C3POError(f"--seed must be a non-negative integer, got {args.seed}")
    summary = write_workspace_set(args.out, args.clips, args.seed)
    print(f"wrote {args.out} ({summary['clips']} clips, {summary['frames']:,} frames at 30 Hz, "
          f"{summary['subjects']} performers)")  # fmt: skip
    if args.json:
        emit_json({"out": args.out, **summary})
    return 0


def run_merge(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.data.default import dataset_path
    from c3po.data.merge import merge_prepared
    from c3po.utils.errors import C3POError

    if not args.out.endswith(".npz"):
        raise C3POError(f"--out: {args.out}: expected a .npz file name (e.g. mix.npz)")
    repeat = None
    if args.repeat is not None:
        try:
            repeat = [int(r) for r in _names(args.repeat) or []]
        except ValueError:
            raise C3POError(
                f"--repeat: expected whole numbers such as 1,3, got {args.repeat!r}"
            ) from None
    summary = merge_prepared([dataset_path(p) for p in args.inputs], args.out, repeat)
    for entry in summary["inputs"]:
        print(f"{entry['name']:<28} x{entry['repeat']}  train {entry['train_frames']:>8,}  "
              f"test {entry['test_frames']:>7,}")  # fmt: skip
    print(f"wrote {args.out} (train {summary['train_frames']:,} frames, test "
          f"{summary['test_frames']:,}{', with clean skeletons' if summary['clean'] else ''})")  # fmt: skip
    if args.json:
        emit_json({"out": args.out, **summary})
    return 0


def run_kinect(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.data.virtual_kinect import write_kinect_folder
    from c3po.utils.errors import C3POError

    if args.seed < 0:
        raise C3POError(f"--seed must be a non-negative integer, got {args.seed}")
    try:
        cameras = [int(c) for c in _names(args.cameras) or []]
    except ValueError:
        raise C3POError(
            f"--cameras: expected numbers such as 1,2,3, got {args.cameras!r}"
        ) from None
    if not cameras:
        raise C3POError("--cameras: name at least one camera (1, 2, 3)")
    summary = write_kinect_folder(args.source, args.out, args.seed, cameras, progress=True)
    print(
        f"wrote {summary['files']} .skeleton files ({summary['clips']} clips x {len(cameras)} "
        f"camera(s), {summary['frames']:,} frames) with clean/ and labels.csv to {args.out}"
    )
    if args.json:
        emit_json({"out": args.out, **summary})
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
        fmt=args.fmt,
    )
    print(f"wrote {args.out} ({n} frame{'s' if n != 1 else ''})")
    return 0
