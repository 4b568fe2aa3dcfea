"""The oracle: per frame, the joint vector within limits that maximises the phase-2 reward.

It is the ceiling any method can reach on a frame against the same skeleton (docs/baselines.md). The
search is :func:`c3po.reference.fitting.fit_directions` (batched multi-start Adam inside the
limits) over all frames at once. The oracle sees whichever skeleton it is scored against
(the evaluation hands it the raw, clean or filtered frames), so it is not a causal method;
its speed is reported for completeness only.

Convergence is reported, not assumed: ``spread`` is the standard deviation of the reward over
the random starts of each frame (0: every start found the same optimum), and ``reseed_gap``
compares the best reward with that of an independent search (other random starts, the same
deterministic starts) on a subsample. A gap near zero means more starts would not find better
poses.
"""

from __future__ import annotations

from typing import Any

import torch

from c3po.baselines.base import Method
from c3po.objectives.reward import arm_keypoints, arm_skeleton, phase2_reward, segment_angles
from c3po.utils.threads import torch_threads


def arm_joint_masks(
    robot: Any, samples: int = 8, seed: int = 0
) -> tuple[torch.Tensor, torch.Tensor]:
    """Boolean masks ``[n]`` of the joints that move the left and the right arm keypoints.

    Found from the kinematics (gradients at random poses), so it works for any robot folder.
    When no joint moves both arms, the two arms' reward terms depend on disjoint joints, which
    lets the oracle choose the best start for each arm separately.
    """
    gen = torch.Generator().manual_seed(seed)
    with torch.enable_grad():
        return _masks(robot, samples, gen)


def _masks(robot: Any, samples: int, gen: torch.Generator):
    q = robot.random_q(samples, generator=gen).requires_grad_(True)
    kp = robot.keypoints(q)
    masks = []
    for side in (slice(0, 3), slice(3, 6)):
        (grad,) = torch.autograd.grad(
            kp[:, side].pow(2).sum() + kp[:, side].sum(), q, retain_graph=True
        )
        masks.append(grad.abs().sum(0) > 1e-9)
    return masks[0], masks[1]


def side_scores(target_kp: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """Reward terms of the left and right arm ``[..., 2]`` (each the sum of two segments)."""
    per_segment = torch.exp(-2.0 * segment_angles(target_kp, robot_kp))
    return torch.stack((per_segment[..., :2].sum(-1), per_segment[..., 2:].sum(-1)), -1)


def neighbours(x: torch.Tensor, shift: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The rows of ``x [T, ...]`` ``shift`` frames before and after each row (the first and
    the last row past the ends; ``shift`` capped at ``T - 1``)."""
    t = x.shape[0]
    shift = min(shift, max(t - 1, 1))
    before = torch.cat((x[:1].expand(shift, *x.shape[1:]), x[:-shift]))[:t]
    after = torch.cat((x[shift:], x[-1:].expand(shift, *x.shape[1:])))[:t]
    return before, after


class Oracle(Method):
    """Per-frame maximum of the phase-2 reward (see the module docstring).

    The search per frame: ``fit_directions`` from ``starts`` starts (the rest pose, or ``init``,
    and uniform random poses), each start a candidate of its own, plus the closed-form solution where the
    robot has one (NAO, Pepper), plus (``continuation``) the answer of the warm-started IK run
    along the same frames, a start that follows the motion continuously and so lands in basins
    random starts miss; for each arm separately the best candidate is kept. Then, for
    ``neighbour_rounds`` rounds, each frame also tries the answers of the frames before and
    after it (frames come in temporal order, so a neighbour's optimum is often in the right
    basin), followed by a polish (projected Adam on the angles with a step decaying to ~zero,
    since a constant step ends near, not at, the optimum); each round keeps, per arm, the
    better of old and new. Every candidate is inside the limits, so the result is too.

    Args:
        robot: a loaded :class:`c3po.robots.Robot`.
        starts: starts per frame: the rest pose (or ``init``) and ``starts - 1`` uniform ones.
        iters: Adam iterations of the search (``fit_directions``, learning rate 0.1).
        polish_iters: iterations of each polish; 0 disables polishing.
        polish_lr: first step size of the polish (radians; it decays geometrically to 1e-4 of it).
        neighbour_rounds: rounds of seeding each frame with its neighbours' answers, each
            followed by a polish (at least one).
        chunk: frames optimised together (bounds memory).
        reseed_frames: frames of each call re-solved with other seeds to measure convergence.
        closed_form: also try the closed-form solution when the robot has one.
        continuation: also start from warm-started IK along the frames (when no ``init``).
        seed: seed of the random starts.
    """

    name = "oracle"
    sequential = False

    def __init__(
        self,
        robot: Any,
        starts: int = 8,
        iters: int = 200,
        polish_iters: int = 100,
        polish_lr: float = 0.005,
        neighbour_rounds: int = 4,
        chunk: int = 1024,
        reseed_frames: int = 64,
        closed_form: bool = True,
        continuation: bool = True,
        seed: int = 0,
    ) -> None:
        super().__init__(robot)
        self.starts = max(1, int(starts))
        self.iters = int(iters)
        self.polish_iters = int(polish_iters)
        self.polish_lr = float(polish_lr)
        self.neighbour_rounds = max(1, int(neighbour_rounds))
        self.chunk = int(chunk)
        self.reseed_frames = int(reseed_frames)
        self.seed = int(seed)
        self.left, self.right = arm_joint_masks(robot)
        self.per_arm = not bool((self.left & self.right).any())  # else: whole-vector choice
        self._closed_form = None
        if closed_form:
            from c3po.baselines.analytic import AnalyticSolver, has_closed_form

            if has_closed_form(robot):
                self._closed_form = AnalyticSolver.for_robot(robot)
        self._continuation = None
        if continuation:
            from c3po.baselines.ik import MinkIK

            self._continuation = MinkIK(robot, iterations=3)
        self.reset()

    def reset(self) -> None:
        self._reward: list[torch.Tensor] = []
        self._spread: list[torch.Tensor] = []
        self._gaps: list[torch.Tensor] = []

    def _combine(self, target: torch.Tensor, candidates: torch.Tensor) -> torch.Tensor:
        """Per frame and arm, the best of ``candidates [C, B, n]``: ``[B, n]``."""
        with torch.no_grad():
            c, b, n = candidates.shape
            kp = self.robot.keypoints(candidates.reshape(c * b, n)).reshape(c, b, 6, 3)
            scores = side_scores(target.expand(c, b, 6, 3), kp)  # [C, B, 2]
            if not self.per_arm:
                scores = scores.sum(-1, keepdim=True).expand(c, b, 2)
            best = scores.argmax(0)  # [B, 2]
            rows = torch.arange(b)
            out = candidates[best[:, 1], rows].clone()
            out[:, self.left] = candidates[best[:, 0], rows][:, self.left]
            return out

    def _fit_chunk(
        self, target: torch.Tensor, init: torch.Tensor | None, seed: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        # Callers may evaluate under no_grad. The tensors are small and many, so one thread is
        # faster than several (and several are much slower on a busy machine).
        with torch_threads(1), torch.enable_grad():
            return self._search(target, init, seed)

    def _search(
        self, target: torch.Tensor, init: torch.Tensor | None, seed: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        from c3po.reference.fitting import fit_directions

        b, n, count = target.shape[0], self.robot.n, self.starts
        first = self.robot.rest.expand(b, n) if init is None else self.robot.clamp(init.float())
        gen = torch.Generator().manual_seed(seed)
        starts = first.expand(count, b, n).clone()
        free = self.left | self.right
        noise = self.robot.random_q(count - 1, b, generator=gen)
        starts[1:, :, free] = noise[:, :, free]
        # One start per row: every start is then a candidate of its own, for each arm.
        res = fit_directions(
            self.robot, target.repeat(count, 1, 1), 1, self.iters, starts.reshape(-1, n), seed
        )
        found = res.q.reshape(count, b, n)
        with torch.no_grad():
            rewards = phase2_reward(
                target.expand(count, b, 6, 3), self.robot.keypoints(found)
            )  # [S, B]
        spread = rewards.std(0, correction=0) if count > 1 else torch.zeros(b)
        candidates = [found]
        if init is not None:
            candidates.append(self.robot.clamp(init.float())[None])
        if self._closed_form is not None:
            self._closed_form.reset()
            candidates.append(self._closed_form(arm_skeleton(target))[None])
        q = self._combine(target, torch.cat(candidates))
        for k in range(self.neighbour_rounds):
            # Frames come in temporal order: a neighbour's optimum is often in the right basin.
            # Round k looks 2**k frames back and ahead, so a good basin spreads quickly.
            before, after = neighbours(q, 2**k)
            seeded = self._combine(target, torch.stack((q, before, after)))
            q = self._combine(target, torch.stack((q, self._polish(target, seeded))))
        return q, spread

    def _polish(self, target: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """Projected Adam on the joint angles themselves, step size decaying to zero.

        The search's sigmoid parametrisation with a constant step stops near the optimum;
        this converges onto it (and onto a limit, where the optimum often lies).
        """
        if self.polish_iters <= 0:
            return q
        lo, hi = self.robot.limits[:, 0], self.robot.limits[:, 1]
        free = self.left | self.right
        fixed = q.detach().clone()
        x = q.detach().clone().requires_grad_(True)
        opt = torch.optim.Adam([x], lr=self.polish_lr)
        # Geometric decay to 1e-4 of the first step: the reward has a kink at a zero angle, so
        # gradient steps only settle onto it as the step itself vanishes.
        decay = 1e-4 ** (1.0 / self.polish_iters)
        sched = torch.optim.lr_scheduler.ExponentialLR(opt, decay)
        for _ in range(self.polish_iters):
            opt.zero_grad(set_to_none=True)
            joints = torch.where(free, x, fixed)
            (-phase2_reward(target, self.robot.keypoints(joints)).sum()).backward()
            opt.step()
            sched.step()
            with torch.no_grad():
                x.copy_(torch.minimum(torch.maximum(x, lo), hi))
        return torch.where(free, x.detach(), fixed)

    def fit(
        self, target_kp: torch.Tensor, init: torch.Tensor | None = None, seed: int | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Best ``q [B, n]``, reward ``[B]`` and start spread ``[B]`` for keypoints ``[B, 6, 3]``.

        With ``init [B, n]`` (e.g. another method's answer) the result is never worse than
        ``init`` itself: the oracle is a maximum, so every candidate counts.
        """
        seed = self.seed if seed is None else seed
        target_kp = torch.as_tensor(target_kp, dtype=torch.float32)
        qs, spreads = [], []
        for start in range(0, target_kp.shape[0], self.chunk):
            sub = slice(start, start + self.chunk)
            q, spread = self._fit_chunk(target_kp[sub], None if init is None else init[sub], seed)
            qs.append(q)
            spreads.append(spread)
        if not qs:
            return torch.zeros(0, self.robot.n), torch.zeros(0), torch.zeros(0)
        q = torch.cat(qs)
        with torch.no_grad():
            reward = phase2_reward(target_kp, self.robot.keypoints(q))
        return q, reward, torch.cat(spreads)

    def solve(self, skeletons: torch.Tensor, init: torch.Tensor | None = None) -> torch.Tensor:
        target = arm_keypoints(skeletons).float()
        if init is None and self._continuation is not None:
            self._continuation.reset()
            init = self._continuation(skeletons)
        q, reward, spread = self.fit(target, init)
        self._reward.append(reward)
        self._spread.append(spread)
        k = min(self.reseed_frames, target.shape[0])
        if k > 0:
            idx = torch.linspace(0, target.shape[0] - 1, k).round().long()
            sub_init = None if init is None else init[idx]
            _, other, _ = self.fit(target[idx], sub_init, seed=self.seed + 1000)
            self._gaps.append(reward[idx] - other)
        return q

    def info(self) -> dict[str, Any]:
        """Convergence of the last calls: reward spread over starts and the reseed gap."""
        if not self._reward:
            return {}
        reward = torch.cat(self._reward).double()
        spread = torch.cat(self._spread).double()
        out: dict[str, Any] = {
            "starts": self.starts,
            "iters": self.iters,
            "closed_form_start": self._closed_form is not None,
            "continuation_start": self._continuation is not None,
            "reward_mean": float(reward.mean()),
            "spread_mean": float(spread.mean()),
            "spread_max": float(spread.max()),
        }
        if self._gaps:
            gap = torch.cat(self._gaps).double()
            out["reseed_gap_mean"] = float(gap.abs().mean())
            out["reseed_gap_max"] = float(gap.abs().max())
            out["reseed_improved_frac"] = float((gap < -1e-3).double().mean())
        return out
