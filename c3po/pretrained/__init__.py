"""Pretrained phase-2 policies shipped with the package: one ``<robot>.pt`` per robot.

Each file is a c3po checkpoint of kind ``"policy"`` (:mod:`c3po.checkpoint`: robot name, joint
order, the resolved recipe and package versions of the run it came from) whose state is the
inference state of :func:`c3po.phase2.policy_state`: the skeleton and robot VAEs with the robot
latent's statistics, the actor's weights, sizes and options and its observation statistics.
No critic, optimiser or rng: what ``c3po retarget``, ``c3po stream`` and ``c3po eval`` need to
run the policy, and nothing to resume training from. ``extra`` holds the provenance: the run's
summary figures (``summary``) and the figures of the same policy on the first
:data:`CHECK_FRAMES` held-out frames (``check``), which the tests reproduce from the file.

:func:`load_pretrained` reads a file through the same state format and loader as
:func:`c3po.phase2.load_policy` reads a run folder; :func:`build` writes one from a run folder
(``python -m c3po.pretrained build RUN_DIR``). docs/retarget.md, "Pretrained policies", gives
the training commands and the figures.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from c3po.errors import C3POError, InputFileError

if TYPE_CHECKING:
    from c3po.phase2 import PolicyMethod
    from c3po.robots import Robot

#: The folder of the shipped files (package data).
PACKAGE_DIR = Path(__file__).resolve().parent
#: The checkpoint kind of a pretrained policy file.
KIND = "policy"
#: Held-out frames the builder scores the policy on for the file's ``check`` figures.
CHECK_FRAMES = 300
#: The largest file the builder writes (the package ships one per robot).
MAX_BYTES = 5_000_000


def path_of(robot: str) -> Path:
    """The shipped file of the robot named ``robot`` (whether or not it exists)."""
    return PACKAGE_DIR / f"{robot}.pt"


def available() -> list[str]:
    """The robot names a pretrained policy ships for, sorted."""
    return sorted(p.stem for p in PACKAGE_DIR.glob("*.pt"))


def _robot(robot: Robot | str) -> Robot:
    if isinstance(robot, str):
        from c3po.robots import load_robot

        return load_robot(robot)
    return robot


def load_pretrained(robot: Robot | str, path: str | os.PathLike | None = None) -> PolicyMethod:
    """The pretrained policy of ``robot`` (a loaded robot or a name) as a retargeting method.

    ``path``: another pretrained file (default: the shipped ``<robot>.pt``). The file must be
    for this robot, name and joint order: a robot folder that reuses a name with other joints
    is a one-line error, not a policy driving the wrong joints. The returned method carries
    :func:`provenance` as its ``pretrained`` attribute.
    """
    from c3po.checkpoint import load_checkpoint
    from c3po.phase2 import policy_from_state

    robot = _robot(robot)
    file = Path(path) if path is not None else path_of(robot.name)
    if path is None and not file.is_file():
        have = ", ".join(available()) or "none"
        raise C3POError(
            f"no pretrained policy ships for robot {robot.name!r} (have: {have}); give --run DIR "
            "(a run trained with c3po train)"
        )
    ckpt = load_checkpoint(file, kind=KIND)
    if ckpt.robot != robot.name or ckpt.joint_names != list(robot.joint_names):
        what = "robot" if ckpt.robot != robot.name else "joints"
        raise C3POError(
            f"{file}: the pretrained policy is for {ckpt.robot!r} with joints "
            f"{','.join(ckpt.joint_names)}; this robot {robot.name!r} has other {what} "
            f"({','.join(robot.joint_names)}): give --run DIR (a policy trained for it) or "
            "--method ik"
        )
    method = policy_from_state(ckpt.state, robot)
    method.pretrained = _provenance(file, ckpt)
    return method


def provenance(robot: str) -> dict[str, Any]:
    """Where the shipped policy of ``robot`` comes from: the file, the recipe, seed and budget
    it was trained with, and its figures (summary of the run, and the check frames')."""
    from c3po.checkpoint import load_checkpoint

    file = path_of(robot)
    return _provenance(file, load_checkpoint(file, kind=KIND, robot=robot))


def _provenance(file: Path, ckpt: Any) -> dict[str, Any]:
    recipe = ckpt.recipe or {}
    extra = ckpt.extra or {}
    return {
        "file": str(file),
        "robot": ckpt.robot,
        "recipe": recipe.get("name"),
        "seed": recipe.get("seed"),
        "budget": recipe.get("budget"),
        "data": recipe.get("data") or "embedded synthetic",
        "algorithm": extra.get("summary", {}).get("algorithm"),
        "figures": extra.get("summary", {}).get("figures", {}),
        "check": extra.get("check", {}),
    }


def describe(info: dict[str, Any]) -> str:
    """One line naming a pretrained policy's file and provenance (for the commands' output)."""
    figures = info.get("figures", {})
    shown = ", ".join(
        f"{label} {figures[key]:.3f}"
        for key, label in (
            ("reward_clean", "reached clean"),
            ("reward_raw", "reached raw"),
            ("commanded_raw", "commanded raw"),
        )  # fmt: skip
        if isinstance(figures.get(key), (int, float))
    )
    return (
        f"pretrained policy {info['file']} (recipe {info['recipe']}, seed {info['seed']}, "
        f"{info['budget']} budget, {info['data']} data; held-out {shown})"
    )


# --------------------------------------------------------------------------------------------
# Building a file from a run folder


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
    only the inference state is kept (:func:`c3po.phase2.policy_state`); the policy, loaded
    back from that state, is scored on the first ``frames`` held-out frames (the file's
    ``check`` figures). ``out``: default the shipped ``<robot>.pt`` of this package.
    """
    from c3po.checkpoint import load_checkpoint, save_checkpoint
    from c3po.evaluate.runs import read_run
    from c3po.phase2 import latest_policy_phase, policy_from_state, policy_state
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
