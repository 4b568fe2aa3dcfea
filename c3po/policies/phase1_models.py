"""The phase-1 models as later phases and deployment use them: the two frozen VAEs (paper
Sec. IV-B) and the robot latent's statistics, read from a ``phase1.pt``, a run folder or the
inference state of a shipped policy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from c3po.policies.networks import VAE, robot_vae, skeleton_vae, vae_from_state

if TYPE_CHECKING:
    from c3po.robots import Robot


@dataclass
class Phase1Models:
    """The trained networks as later phases use them."""

    skeleton: VAE
    robot: VAE
    sample: bool  # run-time codes are samples (True) or encoder means (False)
    robot_latent_mean: torch.Tensor  # [7] over the robot training frames
    robot_latent_std: torch.Tensor  # [7]


def untrained_models(robot: Robot, seed: int = 0, sample: bool = False) -> Phase1Models:
    """Untrained phase-1 networks of the right shapes for ``robot`` (seeded, the global RNG
    untouched), with the robot latent's statistics over random in-limit poses: for tests and
    benchmarks, whose results do not depend on the weights."""
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        skel, rob = skeleton_vae(), robot_vae(robot.n)
    with torch.no_grad():
        z = rob.latent(robot.random_q(256, generator=torch.Generator().manual_seed(seed)))
    return Phase1Models(skel, rob, sample, z.mean(0), z.std(0))


def load_phase1(path: str | Path, robot: Robot | None = None) -> Phase1Models:
    """The networks of a ``phase1.pt`` (or of a run folder), checked against ``robot`` if given."""
    from c3po.policies.checkpoint import load_checkpoint

    path = Path(path)
    if path.is_dir():
        path = path / "phase1.pt"
    ckpt = load_checkpoint(
        path,
        kind="phase1",
        robot=None if robot is None else robot.name,
        joint_names=None if robot is None else robot.joint_names,
    )
    return phase1_models(ckpt.state)


def phase1_models(state: dict[str, Any]) -> Phase1Models:
    """The frozen networks of a phase-1 state (a ``phase1.pt``'s, or the inference state of a
    shipped policy): both VAEs in eval mode, the latent mode and the robot latent's stats."""
    s = state
    skel = vae_from_state(s["skeleton_vae"]["spec"], s["skeleton_vae"]["state_dict"]).eval()
    rob = vae_from_state(s["robot_vae"]["spec"], s["robot_vae"]["state_dict"]).eval()
    return Phase1Models(
        skel, rob, s.get("latent") == "sample", s["robot_latent_mean"], s["robot_latent_std"]
    )
