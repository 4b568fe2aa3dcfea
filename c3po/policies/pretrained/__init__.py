"""Pretrained phase-2 policies shipped with the package: one ``<robot>.pt`` per robot.

Each file is a c3po checkpoint of kind ``"policy"`` (:mod:`c3po.policies.checkpoint`: robot name, joint
order, the resolved recipe and package versions of the run it came from) whose state is the
inference state of :func:`c3po.policies.deployed.policy_state`: the skeleton and robot VAEs with the robot
latent's statistics, the actor's weights, sizes and options and its observation statistics.
No critic, optimiser or rng: what ``c3po retarget``, ``c3po stream`` and ``c3po eval`` need to
run the policy, and nothing to resume training from. ``extra`` holds the provenance: the run's
summary figures (``summary``) and the figures of the same policy on the first
:data:`CHECK_FRAMES` held-out frames (``check``), which the tests reproduce from the file.

:func:`load_pretrained` reads a file through the same state format and loader as
:func:`c3po.policies.deployed.load_policy` reads a run folder; :func:`c3po.train.pretrained.build`
writes one from a run folder (``python -m c3po.train.pretrained build RUN_DIR``). docs/retarget.md, "Pretrained policies", gives
the training commands and the figures.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from c3po.utils.errors import C3POError

if TYPE_CHECKING:
    from c3po.policies.deployed import PolicyMethod
    from c3po.robots import Robot

#: The folder of the shipped files (package data).
PACKAGE_DIR = Path(__file__).resolve().parent
#: The checkpoint kind of a pretrained policy file.
KIND = "policy"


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
    from c3po.policies.checkpoint import load_checkpoint
    from c3po.policies.deployed import policy_from_state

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
    from c3po.policies.checkpoint import load_checkpoint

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
