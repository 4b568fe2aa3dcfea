"""Differential inverse kinematics with mink for any robot folder (the IK baseline; docs/baselines.md).

Per frame the human arm is scaled to the robot's: the robot's elbow target is its own shoulder
plus the human upper-arm direction times the robot's upper-arm length, and the wrist target is
that elbow target plus the human forearm direction times the robot's forearm length (targets in
the torso frame, moved to the world through the torso body's pose). The four arm points are
position tasks (no orientation), a weak posture task pulls towards the robot's rest pose and
holds the joints no arm point depends on (head, wrist, hand), and mink's configuration limit
keeps every joint inside its range. Each frame starts from the previous frame's solution
(warm start) and runs a few QP iterations (daqp), which is what makes it fast.

:class:`ReseededIK` (``ik_reseeded``, NAO and Pepper) is the same IK with a way back: a
warm-started IK follows its previous solution, so once an arm has gone to a poor solution (over
the head, down to the floor) it can stay there; where the closed-form solver's pose puts an
arm's elbow and wrist nearer their targets by more than a margin, that arm restarts from it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from c3po.baselines.base import Method
from c3po.data.skeleton import KEYPOINT_NAMES
from c3po.objectives.reward import SEGMENT_KEYPOINTS, arm_keypoints, arm_vectors
from c3po.utils.errors import C3POError


def arm_scaled_targets(
    skeleton_kp: np.ndarray, robot_shoulders: np.ndarray, lengths: np.ndarray
) -> np.ndarray:
    """Robot-sized arm targets ``[6, 3]`` from skeleton arm keypoints ``[6, 3]`` (torso frame).

    ``robot_shoulders`` holds the robot's LS and RS ``[2, 3]``; ``lengths`` the robot's four
    segment lengths (upper left, lower left, upper right, lower right). A zero-length human
    segment keeps the robot segment pointing straight down rather than producing NaN.
    """
    out = np.empty((6, 3))
    for side in range(2):
        s, e, w = 3 * side, 3 * side + 1, 3 * side + 2
        out[s] = robot_shoulders[side]
        for joint, base, length in ((e, s, lengths[2 * side]), (w, e, lengths[2 * side + 1])):
            seg = skeleton_kp[joint] - skeleton_kp[base]
            norm = float(np.linalg.norm(seg))
            direction = seg / norm if norm > 1e-9 else np.array([0.0, 0.0, -1.0])
            out[joint] = out[base] + length * direction
    return out


class MinkIK(Method):
    """Warm-started differential IK on the four arm points (see the module docstring).

    Args:
        robot: a loaded :class:`c3po.robots.Robot`.
        iterations: QP solves per frame (warm-started from the previous frame).
        posture_cost: weight of the rest-pose task on the arm joints (the others get 100x).
        damping: Levenberg-Marquardt damping of the QP (regularises near singular arms).
        solver: qpsolvers backend.
    """

    name = "ik"
    sequential = True

    def __init__(
        self,
        robot: Any,
        iterations: int = 3,
        posture_cost: float = 1e-3,
        damping: float = 1e-4,
        solver: str = "daqp",
    ) -> None:
        import mink
        import mujoco

        super().__init__(robot)
        self._mink = mink
        self.iterations = int(iterations)
        self.solver = solver
        self.damping = damping
        model = robot.mj_model()
        self.model = model
        self.configuration = mink.Configuration(model)
        self.qpos_index = np.asarray(robot.qpos_index, dtype=np.int64)
        self.frames = [self._frame(robot, model, key, mujoco) for key in KEYPOINT_NAMES]
        self.torso = int(robot.torso_body)
        arm = set(robot.joints_in("arm")) if hasattr(robot, "joints_in") else set()
        cost = np.full(model.nv, posture_cost * 100.0)
        dof = np.asarray(robot.dof_index, dtype=np.int64)
        for i, d in enumerate(dof):
            cost[d] = posture_cost if (i in arm or not arm) else posture_cost * 100.0
        self.posture = mink.PostureTask(model, cost=cost)
        self.limits = [mink.ConfigurationLimit(model)]
        self.rest_qpos = model.qpos0.copy()
        rest = getattr(robot, "rest", None)
        if rest is not None:
            self.rest_qpos[self.qpos_index] = np.asarray(rest, dtype=np.float64)
        self.posture.set_target(self.rest_qpos)
        kp0 = robot.keypoints(torch.as_tensor(self.rest_qpos[self.qpos_index])).numpy()
        self.lengths = np.linalg.norm(arm_vectors(kp0), axis=-1)
        if (self.lengths < 1e-6).any():
            raise C3POError(f"ik: robot {robot.name!r} has a zero-length arm segment")
        # Position errors are measured in arm lengths, so the weights mean the same on any robot.
        position_cost = 1.0 / float(self.lengths.mean())
        self.tasks = [
            mink.FrameTask(name, kind, position_cost=position_cost, orientation_cost=0.0)
            for name, kind in (self.frames[tip] for _, tip in SEGMENT_KEYPOINTS)
        ]
        self._errors: list[np.ndarray] = []
        self.reset()

    @staticmethod
    def _frame(robot: Any, model: Any, key: str, mujoco: Any) -> tuple[str, str]:
        name = robot.spec.keypoints[key]
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0:
            return name, "site"
        return name, "body"

    def reset(self) -> None:
        self.configuration.update(self.rest_qpos.copy())
        self._errors = []

    def _torso_pose(self) -> tuple[np.ndarray, np.ndarray]:
        data = self.configuration.data
        return data.xpos[self.torso].copy(), data.xmat[self.torso].reshape(3, 3).copy()

    def _shoulders_torso(self, origin: np.ndarray, rot: np.ndarray) -> np.ndarray:
        out = []
        for idx in (0, 3):
            name, kind = self.frames[idx]
            pos = self.configuration.get_transform_frame_to_world(name, kind).translation()
            out.append(rot.T @ (pos - origin))
        return np.stack(out)

    def _arm_points_torso(self, origin: np.ndarray, rot: np.ndarray) -> np.ndarray:
        out = []
        for name, kind in self.frames:
            pos = self.configuration.get_transform_frame_to_world(name, kind).translation()
            out.append(rot.T @ (pos - origin))
        return np.stack(out)

    def solve_frame(self, skeleton_kp: np.ndarray) -> np.ndarray:
        """Joint vector ``[n]`` for one frame's skeleton arm keypoints ``[6, 3]``."""
        mink = self._mink
        se3 = mink.SE3
        origin, rot = self._torso_pose()
        for _ in range(self.iterations):
            shoulders = self._shoulders_torso(origin, rot)
            target = arm_scaled_targets(skeleton_kp, shoulders, self.lengths)
            for task, (_, tip) in zip(self.tasks, SEGMENT_KEYPOINTS, strict=True):
                task.set_target(se3.from_translation(origin + rot @ target[tip]))
            velocity = mink.solve_ik(
                self.configuration,
                [*self.tasks, self.posture],
                1.0,
                self.solver,
                damping=self.damping,
                limits=self.limits,
            )
            self.configuration.integrate_inplace(velocity, 1.0)
        self._errors.append(self.point_errors(skeleton_kp, origin, rot))
        return self.configuration.q[self.qpos_index].copy()

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        kp = arm_keypoints(skeletons).double().numpy()
        out = np.stack([self.solve_frame(frame) for frame in kp]) if len(kp) else np.zeros((0,))
        q = torch.as_tensor(out, dtype=torch.float32).reshape(len(kp), len(self.qpos_index))
        return self.robot.clamp(q)

    def point_errors(
        self, skeleton_kp: np.ndarray, origin: np.ndarray, rot: np.ndarray
    ) -> np.ndarray:
        """Distances ``[4]`` (metres: left elbow, left wrist, right elbow, right wrist) of the
        current configuration's arm points to the arm-scaled targets of ``skeleton_kp [6, 3]``,
        in the torso frame ``origin, rot``."""
        reached = self._arm_points_torso(origin, rot)
        target = arm_scaled_targets(skeleton_kp, reached[[0, 3]], self.lengths)
        return np.linalg.norm(reached[[1, 2, 4, 5]] - target[[1, 2, 4, 5]], axis=-1)

    def info(self) -> dict[str, Any]:
        """Position error of elbows and wrists to their arm-scaled targets (metres)."""
        if not self._errors:
            return {}
        err = np.stack(self._errors)
        return {
            "iterations": self.iterations,
            "tracking_err_m_mean": float(err.mean()),
            "tracking_err_m_p95": float(np.quantile(err, 0.95)),
        }


class ReseededIK(MinkIK):
    """:class:`MinkIK` whose arms restart from the closed-form solver's pose where that pose is
    better (see the module docstring); NAO and Pepper, the robots with a closed form.

    Args:
        robot: a loaded :class:`c3po.robots.Robot` with a closed form.
        margin: how much nearer (elbow plus wrist distance to the targets, in mean arm-segment
            lengths) the closed form's arm must be for IK to take it.
        **kwargs: :class:`MinkIK`'s options.
    """

    name = "ik_reseeded"

    def __init__(self, robot: Any, margin: float = 0.6, **kwargs: Any) -> None:
        from c3po.baselines.analytic import ARM_JOINTS, AnalyticSolver

        super().__init__(robot, **kwargs)
        self.seed = AnalyticSolver.for_robot(robot)
        self.margin_m = float(margin) * float(self.lengths.mean())
        names = list(robot.joint_names)
        self.arms = [
            self.qpos_index[[names.index(prefix + joint) for joint in ARM_JOINTS]]
            for prefix in ("L", "R")
        ]
        self.restarts = 0

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "seed"):  # MinkIK's constructor resets before the seed exists
            self.seed.reset()
            self.restarts = 0

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        seeds = self.seed.solve(skeletons).double().numpy()
        kp = arm_keypoints(skeletons).double().numpy()
        out = np.empty((len(kp), len(self.qpos_index)))
        for t, frame in enumerate(kp):
            self.solve_frame(frame)
            ik_error = self._errors[-1].reshape(2, 2).sum(-1)  # this frame's, elbow + wrist
            qpos = self.configuration.q.copy()
            out[t] = qpos[self.qpos_index]
            if (ik_error <= self.margin_m).all():  # no pose can be nearer by the margin
                continue
            trial = qpos.copy()
            trial[self.qpos_index] = seeds[t]
            self.configuration.update(trial)
            seed_error = self.point_errors(frame, *self._torso_pose()).reshape(2, 2).sum(-1)
            for arm, better in zip(self.arms, seed_error < ik_error - self.margin_m, strict=True):
                if better:
                    qpos[arm] = trial[arm]
                    self.restarts += 1
            self.configuration.update(qpos)
            out[t] = qpos[self.qpos_index]
        q = torch.as_tensor(out, dtype=torch.float32).reshape(len(kp), len(self.qpos_index))
        return self.robot.clamp(q)

    def info(self) -> dict[str, Any]:
        """:meth:`MinkIK.info` and the number of arm restarts from the closed form."""
        return {**super().info(), "restarts": self.restarts}
