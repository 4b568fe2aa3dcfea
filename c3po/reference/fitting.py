"""Direction fitting: the joint vector whose arm segments best match target keypoints.

Maximises the phase-2 reward ``c3po.objectives.phase2_reward(target_kp, robot.keypoints(q))``
(directions only, so body size does not matter) by batched multi-start Adam on an unconstrained
parametrisation ``q = lo + (hi - lo) * sigmoid(z)`` that always stays inside the limits. Used by
the oracle baseline and by the automatic reference keyframes.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch

from c3po.objectives import phase2_reward
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from c3po.robots.robot import Robot

_MARGIN = 1e-4  # keeps logit(init) finite for an init exactly on a limit


@dataclass
class FitResult:
    """Best joint vectors ``q [B, n]``, their reward ``[B]`` and the reward spread over starts
    ``[B]`` (standard deviation; near 0 means every start found the same optimum), plus every
    start's solution ``candidates [B, S, n]`` and reward ``candidate_rewards [B, S]``."""

    q: torch.Tensor
    reward: torch.Tensor
    spread: torch.Tensor
    candidates: torch.Tensor | None = None
    candidate_rewards: torch.Tensor | None = None


_SMALL_BATCH = 16384  # poses per iteration below which one intra-op thread is faster


@contextlib.contextmanager
def _threads_for(poses: int) -> Iterator[None]:
    """Use one torch thread for small batches: the fit is many tiny ops, and on a shared
    2-core machine intra-op threads spin against each other (10x slower measured here)."""
    with torch_threads(1 if poses < _SMALL_BATCH else None):
        yield


def fit_directions(
    robot: Robot,
    target_kp: torch.Tensor,
    starts: int = 8,
    iters: int = 200,
    init: torch.Tensor | None = None,
    seed: int = 0,
    lr: float = 0.1,
    keep_init_tol: float = 0.0,
) -> FitResult:
    """Fit ``q [B, n]`` to target keypoints ``[B, 6, 3]`` (torso frame) by multi-start Adam.

    The learning rate ``lr`` decays along a cosine to 1 % over ``iters`` steps.
    Start 0 is ``init`` (default: the rest pose); the others are uniform inside the limits.
    Head and hand joints do not move the arm keypoints and keep their ``init`` value. With
    ``keep_init_tol > 0`` the solution from start 0 is kept when its reward is within that
    tolerance of the best start (continuity along a sequence).
    """
    target = torch.as_tensor(target_kp, dtype=torch.float32).detach()
    with _threads_for(target.shape[0] * starts if target.ndim == 3 else 0):
        return _fit(robot, target, starts, iters, init, seed, lr, keep_init_tol)


def _fit(
    robot: Robot,
    target: torch.Tensor,
    starts: int,
    iters: int,
    init: torch.Tensor | None,
    seed: int,
    lr: float,
    keep_init_tol: float,
) -> FitResult:
    if target.ndim != 3 or target.shape[1:] != (6, 3):
        raise ValueError(f"target_kp: expected [B, 6, 3], got {tuple(target.shape)}")
    b, n = target.shape[0], robot.n
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    if init is None:
        init = robot.rest.expand(b, n)
    init = robot.clamp(torch.as_tensor(init, dtype=torch.float32).expand(b, n))
    gen = torch.Generator().manual_seed(seed)
    q0 = robot.random_q(b, starts, generator=gen)
    q0[:, 0] = init
    free = torch.zeros(n, dtype=torch.bool)
    free[robot.joints_in("arm", "wrist")] = True
    q0[:, :, ~free] = init[:, None, ~free]

    frac = ((q0 - lo) / (hi - lo)).clamp(_MARGIN, 1.0 - _MARGIN)
    z = torch.logit(frac).requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    tgt = target[:, None].expand(b, starts, 6, 3)

    def joints(zz: torch.Tensor) -> torch.Tensor:
        q = lo + (hi - lo) * torch.sigmoid(zz)
        return torch.where(free, q, q0) if (~free).any() else q

    for i in range(iters):
        # cosine decay: the reward has a cusp at a perfect match, a constant step would orbit it
        for group in opt.param_groups:
            group["lr"] = lr * (0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * i / max(iters, 1))))
        opt.zero_grad(set_to_none=True)
        reward = phase2_reward(tgt, robot.keypoints(joints(z)))
        (-reward.sum()).backward()
        opt.step()
    with torch.no_grad():
        q = joints(z)
        reward = phase2_reward(tgt, robot.keypoints(q))  # [B, S]
        best = reward.argmax(dim=1)
        if keep_init_tol > 0:
            keep = reward[:, 0] >= reward.max(dim=1).values - keep_init_tol
            best = torch.where(keep, torch.zeros_like(best), best)
        rows = torch.arange(b)
        spread = reward.std(dim=1) if starts > 1 else torch.zeros(b)
        return FitResult(
            q=q[rows, best].clone(), reward=reward[rows, best].clone(), spread=spread,
            candidates=q, candidate_rewards=reward,
        )  # fmt: skip
