"""The latent oracle: the best pose reachable through a run's frozen robot decoder.

For every frame it maximises the phase-2 reward (paper Eq. 6-7) over the 7-d robot latent ``z``,
with the joints ``q = clamp(psi_r(z))`` decoded by the phase-1 robot VAE and clamped to the
limits, by batched multi-start Adam (cosine-decayed step). It is the ceiling of any policy that
acts through that latent space, as the joint oracle is the ceiling of any joint-space method:
the gap between the two is the cost of the latent bottleneck.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import torch

from c3po.baselines.base import Method
from c3po.objectives import arm_keypoints, phase2_reward
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from c3po.policies.phase1_models import Phase1Models
    from c3po.robots import Robot


class LatentOracle(Method):
    """Per-frame maximum of the reward over the robot latent (non-causal: it sees the frame it
    is scored against).

    Args:
        robot: the loaded robot.
        models: the run's phase-1 networks (the robot decoder and its latent statistics).
        starts: optimisations per frame; start 0 is the mean latent, the others are drawn from
            ``N(mean, std^2)`` of the robot training latents.
        iters: Adam steps per chunk; ``lr`` is the first step size (in units of the latent std).
        chunk: frames optimised together.
    """

    name = "latent_oracle"

    def __init__(
        self,
        robot: Robot,
        models: Phase1Models,
        starts: int = 8,
        iters: int = 150,
        lr: float = 0.1,
        chunk: int = 512,
        seed: int = 0,
    ) -> None:
        super().__init__(robot)
        self.decoder = models.robot.eval()
        for p in self.decoder.parameters():
            p.requires_grad_(False)
        self.mean = models.robot_latent_mean.float()
        self.std = models.robot_latent_std.float()
        self.starts, self.iters, self.lr, self.chunk, self.seed = starts, iters, lr, chunk, seed
        self._rewards: list[torch.Tensor] = []

    def reset(self) -> None:
        self._rewards = []

    def joints(self, u: torch.Tensor) -> torch.Tensor:
        """Joint targets for standardised latents ``u`` (``z = mean + std * u``)."""
        return self.robot.clamp(self.decoder.decode(self.mean + self.std * u))

    def _fit(self, target: torch.Tensor, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        b, s, d = target.shape[0], self.starts, self.mean.shape[0]
        u0 = torch.randn(b, s, d, generator=gen)
        u0[:, 0] = 0.0
        u = u0.requires_grad_(True)
        opt = torch.optim.Adam([u], lr=self.lr)
        tgt = target[:, None].expand(b, s, 6, 3)
        for i in range(self.iters):
            for group in opt.param_groups:
                cos = 0.5 * (1.0 + math.cos(math.pi * i / max(self.iters, 1)))
                group["lr"] = self.lr * (0.01 + 0.99 * cos)
            opt.zero_grad(set_to_none=True)
            reward = phase2_reward(tgt, self.robot.keypoints(self.joints(u)))
            (-reward.sum()).backward()
            opt.step()
        with torch.no_grad():
            q = self.joints(u)
            reward = phase2_reward(tgt, self.robot.keypoints(q))
            best = reward.argmax(dim=1)
            rows = torch.arange(b)
            return q[rows, best], reward[rows, best]

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        target = arm_keypoints(skeletons)
        gen = torch.Generator().manual_seed(self.seed)
        out = []
        with torch_threads(1), torch.enable_grad():
            for start in range(0, len(target), self.chunk):
                q, reward = self._fit(target[start : start + self.chunk], gen)
                out.append(q)
                self._rewards.append(reward)
        return torch.cat(out) if out else torch.zeros(0, self.robot.n)

    def info(self) -> dict[str, Any]:
        if not self._rewards:
            return {}
        reward = torch.cat(self._rewards)
        return {"fitted_reward": float(reward.mean())}


class LatentPolicy(Method):
    """The floor of the latent space: every frame decodes the mean robot latent (``mean``) or
    a latent drawn from ``N(mean, std^2)`` of the robot training latents (``random``), without
    looking at the skeleton. A learned policy must beat both by a clear margin."""

    def __init__(self, robot: Robot, models: Phase1Models, kind: str = "mean", seed: int = 0):
        super().__init__(robot)
        if kind not in ("mean", "random"):
            raise ValueError(f"kind: expected mean or random, got {kind!r}")
        self.name = f"{kind}_latent"
        self.kind, self.seed = kind, seed
        self.decoder = models.robot.eval()
        self.mean = models.robot_latent_mean.float()
        self.std = models.robot_latent_std.float()

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        u = torch.zeros(len(skeletons), self.mean.shape[0])
        if self.kind == "random":
            u = torch.randn(u.shape, generator=torch.Generator().manual_seed(self.seed))
        with torch.no_grad():
            return self.robot.clamp(self.decoder.decode(self.mean + self.std * u))
