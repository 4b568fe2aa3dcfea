"""Small, hand-made inputs for the phase-2 environment tests (no dataset, no training)."""

from __future__ import annotations

import torch

from c3po.data.skeleton import ARM_KEYPOINTS
from c3po.policies.phase1_models import Phase1Models, untrained_models


def toy_frames(
    scenes: int = 6, frames_per_scene: int = 12, seed: int = 0, shuffle_rows: bool = False
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(frames [F, 25, 3], scene ids [F], frame index [F]) of smooth random skeletons.

    Scene ids are 10, 20, ... (not 0..S-1); ``shuffle_rows`` permutes the rows, so only the
    frame index tells the temporal order.
    """
    g = torch.Generator().manual_seed(seed)
    base = 0.3 * torch.randn(scenes, 1, 25, 3, generator=g)
    drift = 0.02 * torch.randn(scenes, 1, 25, 3, generator=g)
    t = torch.arange(frames_per_scene, dtype=torch.float32).reshape(1, -1, 1, 1)
    frames = (base + drift * t).reshape(-1, 25, 3)
    scene = (10 * (1 + torch.arange(scenes))).repeat_interleave(frames_per_scene)
    index = torch.arange(frames_per_scene).repeat(scenes)
    if shuffle_rows:
        perm = torch.randperm(len(frames), generator=g)
        frames, scene, index = frames[perm], scene[perm], index[perm]
    return frames, scene, index


def toy_models(robot, seed: int = 0, sample: bool = False) -> Phase1Models:
    """Untrained phase-1 networks of the right shapes (seeded), with latent statistics."""
    return untrained_models(robot, seed, sample)


def untrained_phase1_state(robot, seed: int = 0) -> dict:
    """The state of a ``phase1.pt`` with untrained VAEs (the global RNG seeded with ``seed``
    first) and unit latent statistics: a run folder's phase 1 without training."""
    from c3po.policies.networks import robot_vae, skeleton_vae

    torch.manual_seed(seed)
    skel, rob = skeleton_vae(), robot_vae(robot.n)
    return {
        "skeleton_vae": {"spec": skel.spec.to_dict(), "state_dict": skel.state_dict()},
        "robot_vae": {"spec": rob.spec.to_dict(), "state_dict": rob.state_dict()},
        "latent": "mean",
        "robot_latent_mean": torch.zeros(rob.latent_dim),
        "robot_latent_std": torch.ones(rob.latent_dim),
    }


def skeleton_with_arms(arm_points: torch.Tensor) -> torch.Tensor:
    """A skeleton ``[..., 25, 3]``: zeros, with the six arm joints at ``arm_points [..., 6, 3]``."""
    out = torch.zeros(*arm_points.shape[:-2], 25, 3)
    out[..., list(ARM_KEYPOINTS), :] = arm_points
    return out
