"""``c3po export``: a run's phase-2 policy as an ONNX file for the robot's computer."""

from __future__ import annotations

import argparse

DESCRIPTION = (
    "Write a run's deployed policy (aligned skeleton -> joint targets, with the actor's history "
    "and measured joint state as explicit inputs and outputs when it has them) as one ONNX file "
    "with a dynamic batch size and its robot, joint names and actor options in the model's "
    "metadata; then run the file with onnxruntime against the torch path on random frames and "
    "fail above 1e-4 rad. Needs the 'export' extra (onnx, onnxscript, onnxruntime). "
    "docs/export.md shows how to run the file."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po export`` to the subcommand parsers."""
    p = subparsers.add_parser(
        "export", help="export a trained policy as ONNX", description=DESCRIPTION
    )
    p.add_argument("--run", required=True, metavar="DIR",
                   help="run folder with phase1.pt and phase2.pt")  # fmt: skip
    p.add_argument("--out", required=True, metavar="FILE", help="the ONNX file to write (.onnx)")
    p.add_argument("--robot", default=None, metavar="NAME|PATH",
                   help="robot (default: the run's robot)")  # fmt: skip
    p.add_argument("--opset", type=int, default=None,
                   help="ONNX opset (default 18, c3po.deploy.export.DEFAULT_OPSET)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``c3po export``: write the file, check it, print a summary (and the JSON object)."""
    from pathlib import Path

    from c3po.commands.output import emit_json
    from c3po.commands.retarget import resolve_robot
    from c3po.deploy.export import DEFAULT_OPSET, check_onnx, export_onnx, load_step, metadata
    from c3po.evaluate.methods import get_method
    from c3po.evaluate.runs import read_run
    from c3po.utils.errors import C3POError

    opset = DEFAULT_OPSET if args.opset is None else args.opset
    out = Path(args.out)
    if out.suffix != ".onnx":
        raise C3POError(f"--out: {out}: expected a .onnx file name")
    if out.is_dir():
        raise C3POError(f"--out: {out}: is a folder")
    info = read_run(args.run)
    if not info.path.is_dir():
        raise C3POError(f"--run: {info.path}: expected a run folder (phase1.pt and phase2.pt)")
    get_method("policy").check(info)
    if info.phase1 is None:
        raise C3POError(f"--run: {info.path}: no phase1.pt (the policy needs its encoder)")
    robot = resolve_robot(args.robot, args.run)
    try:
        step = load_step(info.path, robot)
    except ValueError as exc:
        raise C3POError(f"--run: {info.path}: {exc}") from exc
    export_onnx(step, out, robot, opset=opset)
    diff = check_onnx(step, out)
    meta = metadata(step, robot, opset)
    io = step.io
    print(
        f"{out}: {robot.name} policy ({io.actor_input} -> {io.action}, history {io.history}, "
        f"closed loop {'yes' if io.closed_loop else 'no'}); inputs {', '.join(step.input_names)}; "
        f"outputs {', '.join(step.output_names)}; opset {opset}; "
        f"onnxruntime vs torch max abs diff {diff:.3g} rad"
    )
    if args.json:
        emit_json(
            {
                "out": str(out),
                "bytes": out.stat().st_size,
                "robot": robot.name,
                "joint_names": list(robot.joint_names),
                "inputs": step.input_names,
                "outputs": step.output_names,
                "io": {
                    "actor_input": io.actor_input,
                    "action": io.action,
                    "history": io.history,
                    "closed_loop": io.closed_loop,
                },
                "frame_dim": step.frame_dim,
                "opset": opset,
                "max_abs_diff": diff,
                "metadata": meta,
            }
        )
    return 0
