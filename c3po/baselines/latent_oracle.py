"""The latent oracle: the best pose reachable through a run's frozen robot decoder.

For every frame it maximises the phase-2 reward (paper Eq. 6-7) over the robot latent ``z``,
with the joints ``q = clamp(psi_r(z))`` decoded by the phase-1 robot VAE and clamped to the
limits, by batched multi-start Adam (cosine-decayed step). As the joint oracle does, it starts
from the mean latent, random codes and the solvers' answers encoded by the robot encoder
(``rho_r`` of the closed-form command where the robot has one, and of warm-started IK along
the frames), and then from its neighbouring frames' best codes. Random starts alone stop in poor
basins of a decoder that covers the arm workspace (docs/walls.md, "The robot latent on real
motion"). It is the ceiling of any policy that acts through that latent space, as the joint
oracle is the ceiling of any joint-space method: the gap between the two is the cost of the
latent bottleneck.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import torch

from c3po.baselines.base import Method
from c3po.baselines.oracle import neighbours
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
        starts: random optimisations per frame; start 0 is the mean latent, the others are drawn
            from ``N(mean, std^2)`` of the robot training latents.
        iters: Adam steps per chunk; ``lr`` is the first step size (in units of the latent std).
        chunk: frames optimised together.
        solver_starts: also start from the encoded closed-form (where the robot has one) and
            warm-started IK commands of the same frames.
        neighbour_rounds: rounds in which each frame also starts from its neighbours' best
            codes (frames in temporal order), keeping per frame the better answer.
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
        solver_starts: bool = True,
        neighbour_rounds: int = 2,
    ) -> None:
        super().__init__(robot)
        self.decoder = models.robot.eval()
        for p in self.decoder.parameters():
            p.requires_grad_(False)
        self.mean = models.robot_latent_mean.float()
        self.std = models.robot_latent_std.float()
        self.starts, self.iters, self.lr, self.chunk, self.seed = starts, iters, lr, chunk, seed
        self.neighbour_rounds = int(neighbour_rounds)
        self._rewards: list[torch.Tensor] = []
        self._solvers: list[Method] = []
        if solver_starts:
            from c3po.baselines.analytic import AnalyticSolver, has_closed_form
            from c3po.baselines.ik import MinkIK

            if has_closed_form(robot):
                self._solvers.append(AnalyticSolver.for_robot(robot))
            self._solvers.append(MinkIK(robot, iterations=3))

    def reset(self) -> None:
        self._rewards = []

    def joints(self, u: torch.Tensor) -> torch.Tensor:
        """Joint targets for standardised latents ``u`` (``z = mean + std * u``)."""
        return self.robot.clamp(self.decoder.decode(self.mean + self.std * u))

    def encode(self, q: torch.Tensor) -> torch.Tensor:
        """Standardised latents of joint vectors ``q [T, n]`` (the encoder means)."""
        with torch.no_grad():
            return (self.decoder.latent(q) - self.mean) / self.std

    def _search(self, target: torch.Tensor, u0: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Adam from every start ``u0 [B, S, d]`` for the frames ``target [B, 6, 3]``; per frame
        the best (joints ``[B, n]``, reward ``[B]``, standardised latent ``[B, d]``)."""
        b, s = u0.shape[:2]
        u = u0.clone().requires_grad_(True)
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
            return q[rows, best], reward[rows, best], u.detach()[rows, best]

    def _search_all(self, target: torch.Tensor, u0: torch.Tensor) -> tuple[torch.Tensor, ...]:
        parts = [
            self._search(target[i : i + self.chunk], u0[i : i + self.chunk])
            for i in range(0, len(target), self.chunk)
        ]
        return tuple(torch.cat(p) for p in zip(*parts, strict=True))

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        target = arm_keypoints(skeletons)
        t, d = len(target), self.mean.shape[0]
        if t == 0:
            return torch.zeros(0, self.robot.n)
        u0 = torch.randn(t, self.starts, d, generator=torch.Generator().manual_seed(self.seed))
        u0[:, 0] = 0.0
        for solver in self._solvers:
            solver.reset()
            u0 = torch.cat((u0, self.encode(solver(skeletons))[:, None]), dim=1)
        with torch_threads(1), torch.enable_grad():
            q, reward, u = self._search_all(target, u0)
            for k in range(self.neighbour_rounds):
                # Frames come in temporal order: a neighbour's code is often in the right basin
                # (round k looks 2**k frames back and ahead, as the joint oracle does).
                before, after = neighbours(u, 2**k)
                q2, r2, u2 = self._search_all(target, torch.stack((u, before, after), dim=1))
                better = r2 > reward
                q, reward = torch.where(better[:, None], q2, q), torch.maximum(reward, r2)
                u = torch.where(better[:, None], u2, u)
        self._rewards.append(reward)
        return q

    def info(self) -> dict[str, Any]:
        if not self._rewards:
            return {}
        reward = torch.cat(self._rewards)
        return {
            "fitted_reward": float(reward.mean()),
            "solver_starts": [solver.name for solver in self._solvers],
        }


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
