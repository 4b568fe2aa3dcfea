"""Building a shipped policy file from a finished run folder, and the command that does it.

``python -m c3po.train.pretrained build RUN_DIR [--out FILE] [--frames N]`` writes the
inference-only file of a finished ``c3po train`` run folder (default: the package's
``c3po/policies/pretrained/<robot>.pt``, the file ``c3po retarget`` and ``c3po stream`` use
without ``--run``); ``list`` prints the shipped policies and their figures. The files are read
by :mod:`c3po.policies.pretrained`; docs/retarget.md, "Pretrained policies".
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from c3po.policies.pretrained import KIND, path_of
from c3po.utils.errors import C3POError, InputFileError

if TYPE_CHECKING:
    from c3po.robots import Robot

#: Held-out frames the builder scores the policy on for the file's ``check`` figures.
CHECK_FRAMES = 300
#: The largest file the builder writes (the package ships one per robot).
MAX_BYTES = 5_000_000


def check_figures(method: Any, robot: Robot, recipe: Any, frames: int = CHECK_FRAMES) -> dict:
    """The policy's figures on the first ``frames`` held-out frames of the recipe's data,
    played as the training run's evaluation plays them (``phase2.env.sim``,
    ``phase2.eval.lowpass``; no contacts): reached raw / clean, commanded raw."""
    from c3po.evaluate import evaluate, protocol_stream

    data = recipe.get("data")
    p2 = recipe.get("phase2", {})
    sim = p2.get("env", {}).get("sim", "servo")
    low_pass = p2.get("eval", {}).get("lowpass")
    stream = protocol_stream(data, frames)
    result = evaluate(
        method, robot, stream, sim=sim, low_pass=low_pass, contacts=False, latency_frames=0
    )
    clean = result["reward"]["clean"]
    return {
        "frames": len(stream),
        "data": data,
        "sim": sim,
        "low_pass": low_pass,
        "reached_raw": result["reward"]["raw"]["mean"],
        "reached_clean": None if clean is None else clean["mean"],
        "commanded_raw": result["commanded"]["reward"]["raw"]["mean"],
    }


def _summary(run_dir: Path) -> dict[str, Any]:
    """The provenance figures of a run's summary.json (no per-evaluation history)."""
    import json

    file = run_dir / "summary.json"
    if not file.is_file():
        return {}
    try:
        summary = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    p1 = summary.get("phases", {}).get("1", {}) or {}
    p2 = summary.get("phases", {}).get("2", {}) or {}
    keep1 = ("skeleton_err_cm", "robot_err_deg", "denoise_noisy_cm", "denoise_filtered_cm")
    keep2 = ("reward_clean", "reward_raw", "reward_filtered", "reward_std", "commanded_raw",
             "eval_frames")  # fmt: skip
    p3 = summary.get("phases", {}).get("3", {}) or {}
    figures = {k: p2[k] for k in keep2 if k in p2}
    phase3 = {}
    if p3:  # the deployed policy is the fine-tuned one: its phase-2 evaluation
        after = p3.get("after", {})
        figures.update({f"reward_{t}": after[f"eval_reward_{t}"] for t in
                        ("clean", "raw", "filtered") if f"eval_reward_{t}" in after})  # fmt: skip
        if "eval_commanded_raw" in after:
            figures["commanded_raw"] = after["eval_commanded_raw"]
        else:
            figures.pop("commanded_raw", None)
        phase3 = {"reward": p3.get("reward"), "before": p3.get("before"), "after": after}
    return {
        "algorithm": p2.get("algorithm"),
        "figures": figures,
        "phase1": {k: p1[k] for k in keep1 if k in p1},
        "phase3": phase3,
        "comparison": summary.get("comparison", {}),
        "seconds": summary.get("seconds"),
    }


def build(
    run_dir: str | os.PathLike, out: str | os.PathLike | None = None, frames: int = CHECK_FRAMES
) -> Path:
    """Write the pretrained file of a finished run folder (its ``phase1.pt``, ``phase2.pt``
    or, after phase 3, ``phase3.pt``: the policy the run deploys, ``recipe.yaml`` and
    ``summary.json``); returns its path.

    The run's robot is loaded and checked against both checkpoints (name and joint order);
    only the inference state is kept (:func:`c3po.policies.deployed.policy_state`); the policy, loaded
    back from that state, is scored on the first ``frames`` held-out frames (the file's
    ``check`` figures). ``out``: default the shipped ``<robot>.pt`` of this package.
    """
    from c3po.evaluate.runs import read_run
    from c3po.policies.checkpoint import load_checkpoint, save_checkpoint
    from c3po.policies.deployed import latest_policy_phase, policy_from_state, policy_state
    from c3po.robots import load_robot

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise C3POError(f"{run_dir}: no such run folder")
    for name in ("phase2.pt", "phase1.pt"):
        if not (run_dir / name).is_file():
            raise C3POError(
                f"{run_dir}: no {name} (a finished phase-1 and phase-2 run is needed: "
                f"c3po train ROBOT run_dir={run_dir})"
            )
    info = read_run(run_dir)
    if info.robot is None:
        raise InputFileError(run_dir / "recipe.yaml", "names no robot (not a c3po train run)")
    robot = load_robot(info.robot)
    checks = {"robot": robot.name, "joint_names": robot.joint_names}
    phase = latest_policy_phase(run_dir)
    phase2 = load_checkpoint(run_dir / f"phase{phase}.pt", kind=f"phase{phase}", **checks)
    phase1 = load_checkpoint(run_dir / "phase1.pt", kind="phase1", **checks)
    recipe = phase2.recipe or {}
    state = policy_state(phase1.state, phase2.state)
    method = policy_from_state(state, robot)  # the deployed path, from the stripped state
    extra = {"summary": _summary(run_dir), "check": check_figures(method, robot, recipe, frames)}
    out = Path(out) if out is not None else path_of(robot.name)
    staged = save_checkpoint(  # size-checked before it replaces a file
        out.with_name(out.name + ".staged"), kind=KIND, robot=robot.name,
        joint_names=robot.joint_names, recipe=recipe, state=state, extra=extra,
    )  # fmt: skip
    size = staged.stat().st_size
    if size > MAX_BYTES:
        staged.unlink()
        raise C3POError(
            f"{run_dir}: the policy file would be {size / 1e6:.1f} MB, over the "
            f"{MAX_BYTES / 1e6:.0f} MB a shipped policy may take (a smaller "
            "phase2.model.hidden_size or num_layers)"
        )
    os.replace(staged, out)
    return out


# --------------------------------------------------------------------------------------------
# The command


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m c3po.train.pretrained",
        description="Pretrained phase-2 policies shipped with c3po (docs/retarget.md).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser(
        "build",
        help="write the inference-only policy file of a finished run folder",
        description="Keep what the deployed policy needs from RUN_DIR's phase1.pt and "
        "phase2.pt (the VAEs, the actor, its observation statistics; no critic or optimiser), "
        "with the run's recipe and summary figures, and the policy's figures on the first "
        "--frames held-out frames.",
    )
    b.add_argument("run_dir", metavar="RUN_DIR", help="a finished c3po train run folder")
    b.add_argument("--out", default=None, metavar="FILE.pt",
                   help="the file to write (default: the package's <robot>.pt)")  # fmt: skip
    b.add_argument("--frames", type=int, default=CHECK_FRAMES, metavar="N",
                   help=f"held-out frames of the check figures (default {CHECK_FRAMES})")  # fmt: skip
    sub.add_parser("list", help="the shipped policies, their provenance and figures")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command; a :class:`~c3po.utils.errors.C3POError` is one line on stderr, exit 2."""
    from c3po.utils.errors import C3POError

    args = _parser().parse_args(argv)
    try:
        if args.command == "build":
            return _build(args)
        return _list()
    except C3POError as exc:
        print(f"c3po.train.pretrained: error: {exc}", file=sys.stderr)
        return 2


def _build(args: argparse.Namespace) -> int:
    from c3po.utils.errors import C3POError

    if args.frames < 1:
        raise C3POError(f"--frames: must be at least 1, got {args.frames}")
    out = build(args.run_dir, args.out, args.frames)
    from c3po.policies.checkpoint import load_checkpoint

    check = load_checkpoint(out).extra["check"]
    clean = check["reached_clean"]
    print(
        f"{out}: {out.stat().st_size / 1e6:.2f} MB; on the first {check['frames']} held-out "
        f"frames: reached raw {check['reached_raw']:.4f}"
        + ("" if clean is None else f", clean {clean:.4f}")
        + f", commanded raw {check['commanded_raw']:.4f}"
    )
    return 0


def _list() -> int:
    from c3po.policies.pretrained import available, describe, provenance

    names = available()
    if not names:
        print("no pretrained policy ships with this installation")
    for name in names:
        print(f"{name}: {describe(provenance(name))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
