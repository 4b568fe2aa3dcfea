"""``c3po stream``: live retargeting, skeleton JSON lines on stdin -> joint JSON lines on stdout."""

from __future__ import annotations

import argparse

DESCRIPTION = (
    "Retarget a live skeleton stream. Each stdin line is one JSON frame of 25 Kinect "
    'camera-space joints in NTU order: [[x,y,z], ...] (25 of them), {"joints": [[x,y,z], '
    "...]} or 75 numbers. Each valid frame is answered at once by one stdout line "
    '{"t": k, "line": n, "q": {joint: value}} (k: the answered frame, from 0; n: its input '
    "line; radians, NAO/Pepper hands: fraction open), aligned, retargeted, low-passed and "
    "clamped as `c3po retarget` does. A malformed line is reported on stderr with its line "
    "number and skipped. A frame the tracker lost ([], null, NaN, all zeros, no torso) is "
    'answered with the last command again, marked "held": true, and counted (--strict: '
    "stops the stream with exit 2). The end of input ends the stream (exit 0) with a "
    "one-line summary on stderr (frames, bad lines, held frames, per-frame latency). "
    "docs/retarget.md has the details."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po stream`` to the subcommand parsers."""
    from c3po.commands.retarget import add_method_arguments

    p = subparsers.add_parser(
        "stream",
        help="live retargeting: skeleton JSON lines on stdin -> joint angles on stdout",
        description=DESCRIPTION,
    )
    add_method_arguments(p)
    p.add_argument("--latency", action="store_true",
                   help='add "ms", the time from reading a line to answering it, to each '
                   "output line")  # fmt: skip
    p.add_argument("--threads", type=int, default=1, metavar="N",
                   help="torch threads (default 1: one frame at a time gains nothing from more, "
                   "and on a busy CPU they wait on each other, ms become tens of ms)")  # fmt: skip
    p.add_argument("--strict", action="store_true",
                   help="stop at the first malformed line or frame without a usable skeleton "
                   "(exit 2) instead of skipping it or holding the last command")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no summary line on stderr at the end")
    from c3po.data.landmarks import LAYOUT_NAMES

    p.add_argument("--layout", default=None, choices=LAYOUT_NAMES, metavar="|".join(LAYOUT_NAMES),
                   help="the points of each line: kinect25 (default, the 25 joints), "
                   "mediapipe33, coco17 or smpl24, as [[x,y,z(,visibility)], ...], a flat list, "
                   '{"joints": ...} or a MediaPipe frame {"pose_world_landmarks": [{"x", "y", '
                   '"z", "visibility"}, ...]}; mapped to the Kinect joints as docs/data.md '
                   "tabulates")  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``c3po stream``: answer stdin until it ends."""
    import sys

    import torch

    from c3po.commands.retarget import resolve_robot
    from c3po.deploy.retarget import check_low_pass, load_method, policy_source
    from c3po.deploy.stream import LiveRetargeter, run_stream
    from c3po.utils.errors import C3POError

    check_low_pass(args.lowpass)
    if args.threads < 1:
        raise C3POError(f"--threads: must be at least 1, got {args.threads}")
    torch.set_num_threads(args.threads)
    robot = resolve_robot(args.robot, args.run)
    name, method = load_method(args.method, robot, args.run)
    source = policy_source(method, args.run)
    if source is not None and "file" in source and not args.quiet:
        from c3po.policies.pretrained import describe

        print(f"stream: {robot.name} ({name}): {describe(source)}", file=sys.stderr, flush=True)
    stats = run_stream(
        LiveRetargeter(method, robot, args.lowpass), latency=args.latency, strict=args.strict,
        layout=args.layout,
    )  # fmt: skip
    if not args.quiet:
        s = stats.summary()
        lat = (
            f"latency mean {s['latency_ms_mean']:.2f} ms, p95 {s['latency_ms_p95']:.2f} ms, "
            f"max {s['latency_ms_max']:.2f} ms"
            if stats.frames
            else "no latency measured"
        )
        print(
            f"stream: {robot.name} ({name}): {stats.frames} frames answered, "
            f"{len(stats.bad)} bad line(s), {len(stats.held)} held (tracking lost); {lat}",
            file=sys.stderr,
        )
    return 0
