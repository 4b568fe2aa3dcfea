"""Noise robustness: Kinect-like jitter added to the input, reward against the clean skeleton.

The sweep (docs/baselines.md, "Noise robustness") feeds every method the raw skeleton plus
extra per-joint Gaussian noise of growing ``sigma`` and scores the poses the robot reaches
against the noise-free skeleton of the synthetic data.
"""

from __future__ import annotations

from typing import Any

import torch

from c3po.data.skeleton import JOINT
from c3po.evaluate.methods import build_method, get_method
from c3po.evaluate.protocol import DEFAULT_NOISE_FRAMES, DEFAULT_SIGMAS_M, check_sim
from c3po.evaluate.scoring import per_frame_reward, rollout
from c3po.evaluate.session import Session
from c3po.utils.errors import C3POError

NOISE_MODEL = "Gaussian per joint in the torso frame; 1.5x at elbows, 2x wrists/hands"

# Per-joint standard deviation relative to ``sigma``.
_NOISE_SCALE = {
    JOINT["WristLeft"]: 2.0, JOINT["WristRight"]: 2.0,
    JOINT["HandLeft"]: 2.0, JOINT["HandRight"]: 2.0,
    JOINT["HandTipLeft"]: 2.0, JOINT["HandTipRight"]: 2.0,
    JOINT["ThumbLeft"]: 2.0, JOINT["ThumbRight"]: 2.0,
    JOINT["ElbowLeft"]: 1.5, JOINT["ElbowRight"]: 1.5,
}  # fmt: skip


def kinect_noise(skeletons: torch.Tensor, sigma: float, seed: int = 0) -> torch.Tensor:
    """Skeletons ``[T, 25, 3]`` with Kinect-like per-joint Gaussian jitter of ``sigma`` metres.

    Isotropic, independent per frame and joint, ``sigma`` at the trunk and shoulders, 1.5x at
    the elbows, 2x at wrists and hands (Kinect v2 is least precise at the distal joints). It is
    added in the torso frame of the aligned skeleton; being isotropic it has the same
    distribution as camera-space noise, except that the torso frame itself is not re-estimated.
    """
    if sigma <= 0:
        return skeletons.clone()
    scale = torch.ones(skeletons.shape[-2])
    for j, s in _NOISE_SCALE.items():
        scale[j] = s
    gen = torch.Generator().manual_seed(seed)
    noise = torch.randn(skeletons.shape, generator=gen, dtype=skeletons.dtype)
    return skeletons + sigma * scale[:, None].to(skeletons) * noise


def noise_sweep(
    names: list[str],
    session: Session,
    sigmas_m: list[float] | tuple[float, ...] = DEFAULT_SIGMAS_M,
    frames: int = DEFAULT_NOISE_FRAMES,
    sim: str = "servo",
    low_pass: float | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Reward against the clean skeleton (reached poses) per method as extra noise grows.

    Each level ``k`` draws its noise with seed ``1000 + k`` on the first ``frames`` protocol
    frames; every method is rebuilt per level, so no state carries over. Returns a JSON-ready
    dict: ``sigmas_m``, ``frames`` (used), ``frames_requested``, ``sim``, ``reward_clean`` and
    ``reward_clean_std`` (per method, one value per level) and ``noise_model``.
    """
    from c3po.utils.progress import progress as progress_display

    check_sim(sim)
    if frames < 1:
        raise C3POError(f"--noise-frames: must be at least 1, got {frames}")
    base = session.stream.head(frames)
    if base.clean is None:
        raise C3POError("noise sweep: the data has no clean skeleton to score against")
    for name in names:
        get_method(name).check(session.run)
    robot = session.robot
    curves: dict[str, list[float]] = {name: [] for name in names}
    stds: dict[str, list[float]] = {name: [] for name in names}
    steps = [(k, sigma, name) for k, sigma in enumerate(sigmas_m) for name in names]
    labels = [f"noise σ={100 * sigma:g} cm: {name}" for _, sigma, name in steps] + ["noise: done"]
    with progress_display(
        total=len(steps), desc=labels[0], unit="run", enabled=progress, lines=len(steps),
        delay=0.0,
    ) as bar:  # fmt: skip
        for i, (k, sigma, name) in enumerate(steps):
            noisy = kinect_noise(base.raw, sigma, seed=1000 + k)
            method = build_method(name, robot, session.run)
            _, _, reached, _, _ = rollout(method, robot, noisy, sim, low_pass, latency_frames=0)
            reward = per_frame_reward(robot, base.clean, reached).double()
            curves[name].append(float(reward.mean()))
            stds[name].append(float(reward.std(correction=0)))
            bar.set_description(labels[i + 1])
            bar.update(1)
    return {
        "sigmas_m": list(sigmas_m),
        "frames": len(base),
        "frames_requested": frames,
        "sim": sim,
        "reward_clean": curves,
        "reward_clean_std": stds,
        "noise_model": NOISE_MODEL,
    }
