"""Metrics shared by every retargeting method (docs/baselines.md).

All functions are pure: they take tensors (or a MuJoCo model for contacts) and return tensors or
plain floats, so the same code scores the learned policy, the analytic solver, IK and the oracle.
Keypoints are ``[..., 6, 3]`` in the torso frame, ordered LS, LE, LW, RS, RE, RW.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import torch

from c3po.data.skeleton import CONTROL_DT
from c3po.objectives.reward import SEGMENTS, phase2_reward, segment_angles


def reward_stats(reward: torch.Tensor) -> dict[str, float]:
    """Mean and population standard deviation (the paper's r-bar and sigma) of per-frame rewards."""
    r = reward.double().flatten()
    if r.numel() == 0:
        return {"mean": float("nan"), "std": float("nan")}
    return {"mean": float(r.mean()), "std": float(r.std(correction=0))}


def frame_rewards(skeleton_kp: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """Per-frame phase-2 reward ``[T]`` of robot keypoints against skeleton arm keypoints."""
    return phase2_reward(skeleton_kp, robot_kp)


def angle_errors_deg(skeleton_kp: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """Per-segment direction error in degrees ``[..., 4]`` (order of ``SEGMENTS``)."""
    return torch.rad2deg(segment_angles(skeleton_kp, robot_kp))


def angle_error_summary(skeleton_kp: torch.Tensor, robot_kp: torch.Tensor) -> dict[str, float]:
    """Mean per-segment angle error in degrees, keyed by segment name, plus their ``mean``."""
    err = angle_errors_deg(skeleton_kp, robot_kp).double().reshape(-1, len(SEGMENTS))
    out = {name: float(err[:, i].mean()) for i, name in enumerate(SEGMENTS)}
    out["mean"] = float(err.mean())
    return out


def limit_violations(q: torch.Tensor, limits: torch.Tensor, tol: float = 1e-6) -> dict[str, float]:
    """Joint-limit violations of joint vectors ``q [T, n]`` against ``limits [n, 2]``.

    Returns the fraction of frames with any joint outside its range by more than ``tol`` rad,
    the number of (frame, joint) violations and the largest excess in radians.
    """
    lo, hi = limits[:, 0].to(q), limits[:, 1].to(q)
    excess = torch.clamp(lo - q, min=0.0) + torch.clamp(q - hi, min=0.0)
    bad = excess > tol
    return {
        "frames_frac": float(bad.any(-1).double().mean()) if q.shape[0] else 0.0,
        "count": int(bad.sum()),
        "max_rad": float(excess.max()) if excess.numel() else 0.0,
    }


def second_difference_mask(segments: torch.Tensor | None, length: int) -> torch.Tensor:
    """Mask ``[length - 2]`` of second-difference triples that lie inside one segment (scene)."""
    if length < 3:
        return torch.zeros(0, dtype=torch.bool)
    if segments is None:
        return torch.ones(length - 2, dtype=torch.bool)
    s = torch.as_tensor(segments)
    return (s[:-2] == s[1:-1]) & (s[1:-1] == s[2:])


def smoothness(
    q: torch.Tensor, dt: float = CONTROL_DT, segments: torch.Tensor | None = None
) -> dict[str, float]:
    """Smoothness of a joint trajectory ``q [T, n]`` sampled every ``dt`` seconds.

    ``acc_sq`` is the mean squared second difference divided by ``dt**2`` (a joint acceleration,
    so the figure is in rad^2/s^4); ``acc_rms`` is its square root in rad/s^2. Triples that
    straddle a change of ``segments`` (e.g. a scene boundary) are left out, since a jump
    between two unrelated recordings says nothing about a method's smoothness.
    """
    mask = second_difference_mask(segments, q.shape[0])
    if not bool(mask.any()):
        return {"acc_sq": float("nan"), "acc_rms": float("nan")}
    acc = (q[2:] - 2.0 * q[1:-1] + q[:-2]).double() / (dt * dt)
    acc_sq = float((acc[mask] ** 2).mean())
    return {"acc_sq": acc_sq, "acc_rms": math.sqrt(acc_sq)}


class ContactCounter:
    """Counts self-collision contacts of a robot model, one joint vector at a time.

    A contact counts when both geoms belong to robot bodies (not the world body) after
    ``mj_forward`` at the pose. MuJoCo already excludes parent-child pairs and geoms whose
    ``contype``/``conaffinity`` do not match, so the count follows the model's collision setup.
    A model compiled with contacts disabled (the fast servo model) is copied with them enabled.
    """

    def __init__(self, model: Any, qpos_index: Sequence[int]) -> None:
        import copy

        import mujoco
        import numpy as np

        self._mujoco = mujoco
        if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT:
            # The servo model may skip contacts for speed; counting needs them back on.
            model = copy.copy(model)
            model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.model = model
        self.data = mujoco.MjData(model)
        self.qpos_index = np.asarray(list(qpos_index), dtype=np.int64)
        self._geom_body = np.asarray(model.geom_bodyid)

    def count(self, q: Sequence[float]) -> int:
        """Number of robot-robot contacts at joint vector ``q``."""
        self.data.qpos[self.qpos_index] = q
        self._mujoco.mj_forward(self.model, self.data)
        n = 0
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            if self._geom_body[c.geom1] != 0 and self._geom_body[c.geom2] != 0:
                n += 1
        return n

    def summary(self, q: torch.Tensor) -> dict[str, float]:
        """Fraction of frames of ``q [T, n]`` in self-contact and mean contacts per frame."""
        qs = q.detach().double().cpu().numpy()
        counts = [self.count(row) for row in qs]
        total = len(counts)
        if total == 0:
            return {"frames_frac": 0.0, "mean_contacts": 0.0}
        return {
            "frames_frac": sum(c > 0 for c in counts) / total,
            "mean_contacts": sum(counts) / total,
        }


def low_pass(q: torch.Tensor, alpha: float = 0.9) -> torch.Tensor:
    """First-order filter of joint commands ``q [T, n]``: ``y_t = alpha y_{t-1} + (1 - alpha) q_t``.

    The authors' evaluation smoothed commands with 0.9/0.1; ``y_0 = q_0``.
    """
    if q.shape[0] == 0:
        return q.clone()
    out = torch.empty_like(q)
    out[0] = q[0]
    for t in range(1, q.shape[0]):
        out[t] = alpha * out[t - 1] + (1.0 - alpha) * q[t]
    return out
