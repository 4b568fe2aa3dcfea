"""The phase-3 reward of direct teaching (paper Eq. 9-10).

The fine-tuning reward compares the robot's posture with the taught one, either in the robot
latent space (the paper: ``e = ||rho_r(x^rj) - rho_r(x^rj_gt)||_2 + N(0, sigma^2)``, with
``sigma^2 = 1e-3`` the human teaching error) or in joint space (the predecessor TeachMe's
joint-angle error, ``e = ||x^rj - x^rj_gt||_2 + N(0, sigma^2)``, which the paper says forgets
more of the phase-2 skill). Both give ``r = exp(-e)``, with ``e`` floored at 0 so that the
reward stays in [0, 1] ("normalized between 0 and 1", Sec. IV-D) when the noise is negative.
"""

from __future__ import annotations

import math

import torch

TEACHING_REWARDS: tuple[str, ...] = ("latent", "joint", "unseen")


def teaching_error(
    pred: torch.Tensor,
    target: torch.Tensor,
    noise_var: float = 1e-3,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """``||pred - target||_2`` over the last dimension plus Gaussian noise of variance
    ``noise_var`` (0: none), ``[...]``; ``pred`` and ``target`` are latents or joint vectors."""
    err = torch.linalg.vector_norm(pred - target, dim=-1)
    if noise_var > 0:
        noise = torch.randn(err.shape, generator=generator, dtype=err.dtype)
        err = err + math.sqrt(noise_var) * noise.to(err.device)
    return err


def teaching_reward(
    pred: torch.Tensor,
    target: torch.Tensor,
    noise_var: float = 1e-3,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Eq. 10: ``exp(-max(e, 0))`` with ``e`` of :func:`teaching_error`, in [0, 1], ``[...]``.
    Differentiable in ``pred`` (the direct-gradient fine-tuning trains through it)."""
    return torch.exp(-teaching_error(pred, target, noise_var, generator).clamp_min(0.0))
