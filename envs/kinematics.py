"""Arm keypoints of many joint vectors through MuJoCo's own ``mj_kinematics``.

The environment needs the six arm keypoints of N robots at every step but no gradient through
them. :meth:`Robot.keypoints` (torch, differentiable) costs a fixed ~0.5-1 ms of small torch
operations whatever N; one ``mj_kinematics`` call per robot costs a few microseconds, so this
path is several times cheaper for the N (8-64) of the batched environment. Both give the same
points (the torch kinematics is defined as equal to ``mj_kinematics``; the tests check it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
import torch

if TYPE_CHECKING:
    from c3po.robots.robot import Robot


class MujocoKeypoints:
    """``q [N, n] -> [N, 6, 3]`` float32 arm keypoints (LS, LE, LW, RS, RE, RW), torso frame.

    Args:
        robot: the robot; its servo model (:meth:`Robot.mj_model`) holds only the command
            joints, so every other joint sits at its reference pose as in the torch kinematics.
        order: keypoint names in output order (the keys of ``robot.spec.keypoints``).
    """

    def __init__(self, robot: Robot, order: tuple[str, ...]) -> None:
        model = robot.mj_model()
        self._model = model
        self._data = mujoco.MjData(model)
        self._qpos_index = np.asarray(robot.qpos_index, dtype=np.int64)
        self._contiguous = np.array_equal(self._qpos_index, np.arange(model.nq))
        self._torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.spec.torso)
        sites, bodies = [], []  # (output slot, id)
        for slot, key in enumerate(order):
            name = robot.spec.keypoints[key]
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
            if sid >= 0:
                sites.append((slot, sid))
            else:
                bodies.append((slot, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)))
        self._site_slots = [s for s, _ in sites]
        self._site_ids = [i for _, i in sites]
        self._body_slots = [s for s, _ in bodies]
        self._body_ids = [i for _, i in bodies]
        self._count = len(order)

    def __call__(self, q: torch.Tensor | np.ndarray) -> torch.Tensor:
        qn = np.asarray(torch.as_tensor(q).detach().cpu(), dtype=np.float64)
        batch = qn.shape[:-1]
        qn = qn.reshape(-1, qn.shape[-1])
        model, data = self._model, self._data
        count = len(qn)
        xpos = np.empty((count, model.nbody, 3))
        xmat = np.empty((count, 9))
        site_xpos = np.empty((count, model.nsite, 3))
        for i in range(count):
            if self._contiguous:
                data.qpos[:] = qn[i]
            else:
                data.qpos[self._qpos_index] = qn[i]
            mujoco.mj_kinematics(model, data)
            xpos[i] = data.xpos
            site_xpos[i] = data.site_xpos
            xmat[i] = data.xmat[self._torso]
        points = np.empty((count, self._count, 3))
        points[:, self._site_slots] = site_xpos[:, self._site_ids]
        points[:, self._body_slots] = xpos[:, self._body_ids]
        rel = points - xpos[:, self._torso, None, :]
        local = rel @ xmat.reshape(count, 3, 3)  # row form of R^T (p - x)
        return torch.from_numpy(local.astype(np.float32)).reshape(*batch, self._count, 3)
