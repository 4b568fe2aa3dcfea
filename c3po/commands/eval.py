"""``c3po eval``: the SPEC 8 metrics of one method under the SPEC 6.6 protocol."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from c3po.baselines.base import Method
    from c3po.evaluate import EvalStream, RunInfo
    from c3po.robots import Robot

METHOD_CHOICES = ("policy", "analytic", "ik", "oracle")


def add_protocol_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by ``c3po eval`` and ``c3po compare``."""
    p.add_argument("--data", default=None, help="prepared dataset (.npz); default: the run's, "
                   "else the embedded synthetic set")  # fmt: skip
    p.add_argument("--frames", type=int, default=5000, help="first N test frames (default 5000)")
    p.add_argument("--low-pass", type=float, default=None, metavar="ALPHA",
                   help="filter commands y = ALPHA*y + (1-ALPHA)*q (the authors used 0.9)")  # fmt: skip
    p.add_argument("--kinematic", action="store_true",
                   help="perfect tracking instead of the servo simulator")  # fmt: skip
    p.add_argument("--oracle-target", choices=("raw", "clean", "filtered"), default="raw",
                   help="the skeleton the oracle maximises the reward against (default raw)")  # fmt: skip
    p.add_argument("--no-contacts", action="store_true", help="skip the self-collision count")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po eval`` to the subcommand parsers."""
    p = subparsers.add_parser(
        "eval", help="evaluate a policy run or a baseline method (SPEC 8 metrics)"
    )
    p.add_argument("--run", default=None, metavar="DIR",
                   help="a training run: its policy (without --method), its phase-1 filter "
                   "and its data")  # fmt: skip
    p.add_argument("--method", choices=METHOD_CHOICES, default=None,
                   help="method to evaluate (default with --run: policy)")  # fmt: skip
    p.add_argument("--robot", default=None, metavar="NAME|PATH",
                   help="robot (default: the run's robot)")  # fmt: skip
    add_protocol_arguments(p)
    p.set_defaults(func=run)


def resolve(args: argparse.Namespace) -> tuple[Robot, EvalStream, RunInfo | None]:
    """Robot, protocol stream (with the filtered skeleton when a run has phase 1) and run info."""
    from c3po.errors import C3POError
    from c3po.evaluate import protocol_stream, read_run, with_filtered
    from c3po.robots import load_robot

    info = read_run(args.run) if args.run else None
    robot_name = args.robot or (info.robot if info else None)
    if robot_name is None:
        raise C3POError("--robot: required (no --run with a recorded robot)")
    robot = load_robot(robot_name)
    data = args.data or (info.data if info else None)
    stream = protocol_stream(data, args.frames)
    if info is not None and info.phase1 is not None:
        stream = with_filtered(stream, info.phase1, robot)
    return robot, stream, info


def make(name: str, robot: Robot, info: RunInfo | None) -> Method:
    """The :class:`~c3po.baselines.base.Method` called ``name``."""
    from c3po.baselines import make_method
    from c3po.errors import C3POError
    from c3po.evaluate import policy_method

    if name == "policy":
        if info is None:
            raise C3POError("--method policy: needs --run DIR")
        return policy_method(info, robot)
    return make_method(name, robot)


def evaluate_one(
    name: str, robot: Robot, stream: EvalStream, info: RunInfo | None, args: argparse.Namespace
) -> dict[str, Any]:
    """The SPEC 8 metrics of method ``name`` with the protocol options of ``args``."""
    from c3po.evaluate import evaluate

    method = make(name, robot, info)
    return evaluate(
        method,
        robot,
        stream,
        mode="kinematic" if args.kinematic else "servo",
        low_pass=args.low_pass,
        method_input=args.oracle_target if name == "oracle" else "raw",
        contacts=not args.no_contacts,
        latency_frames=3 if name == "oracle" else 20,
    )


def run(args: argparse.Namespace) -> int:
    """``c3po eval``: print the report (and the JSON object with ``--json``)."""
    from c3po.cli import emit_json
    from c3po.errors import C3POError

    name = args.method or ("policy" if args.run else None)
    if name is None:
        raise C3POError("give --run DIR (a trained policy) or --method analytic|ik|oracle")
    robot, stream, info = resolve(args)
    result = evaluate_one(name, robot, stream, info, args)
    print(report(result))
    if args.json:
        emit_json(result)
    return 0


def format_stat(entry: dict[str, float] | None, absent: str = "absent") -> str:
    """``mean ± std`` of a reward entry, or ``absent`` where that skeleton is missing."""
    return absent if entry is None else f"{entry['mean']:.3f} ± {entry['std']:.3f}"


def report(result: dict) -> str:
    """Human-readable summary of one :func:`c3po.evaluate.evaluate` result."""
    lp = "off" if result["low_pass"] is None else f"alpha {result['low_pass']}"
    lines = [
        f"{result['method']} on {result['robot']}: {result['frames']} test frames, "
        f"{result['mode']}, low-pass {lp}",
    ]
    for label, block in (("reached", result), ("commanded", result["commanded"])):
        parts = [f"{t} {format_stat(block['reward'][t])}" for t in ("filtered", "raw", "clean")]
        lines.append(f"  reward ({label}):  " + "   ".join(parts))
    for target in ("clean", "raw"):
        ang = result["angle_err_deg"].get(target)
        if ang is not None:
            segs = ", ".join(f"{k} {v:.1f}" for k, v in ang.items())
            lines.append(f"  angle error vs {target} (deg): {segs}")
            break
    v = result["limit_violations"]
    lines.append(
        f"  limit violations: {v['frames_frac']:.1%} of frames (max {v['max_rad']:.3g} rad)"
    )
    c = result["self_collision"]
    if c is not None:
        lines.append(
            f"  self-collision: {c['frames_frac']:.1%} of frames, {c['mean_contacts']:.2f} contacts"
        )
    s = result["smoothness"]
    lines.append(f"  smoothness: rms joint acceleration {s['acc_rms']:.2f} rad/s^2")
    lines.append(f"  speed: {result['fps']:.0f} frames/s, {result['latency_ms']:.2f} ms per frame")
    if result.get("info"):
        figures = ", ".join(
            f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
            for k, v in result["info"].items()
        )
        lines.append(f"  {result['method']}: {figures}")
    return "\n".join(lines)
