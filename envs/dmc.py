"""The retargeting task as a dm_control environment (one robot, one skeleton stream).

:class:`RetargetTask` is a ``dm_control`` task over the robot's servo model: the same skeleton
stream, servo, keypoints and reward (Eq. 6-7, raw or filtered, lag 0 or 1) as one row of the
batched :class:`~c3po.envs.retarget.RetargetEnv`; observation = skeleton frame + joint state
(+ arm keypoints); action = joint targets. :func:`make_dmc_env` builds
``dm_control.rl.control.Environment(physics, task, control_timestep=0.05)``, which
``dm_control.viewer.launch(env)`` shows and ``torchrl.envs.DMControlWrapper(env)`` wraps.

The servo shapes the actuator set-point at every physics substep (first-order approach,
rate-limited, with the robot's calibrated rate; see :mod:`c3po.robots.sim`), which a plain
dm_control ``Physics.step(n)`` cannot do since it holds ``ctrl`` for all ``n`` substeps.
:class:`ServoPhysics` is that ``Physics`` with a per-substep set-point schedule; the task hands
it the schedule in ``before_step``. It is built from the very ``MjModel`` the batched
simulator uses (:meth:`Robot.mj_model`): :meth:`Robot.physics` goes through an XML round trip
that rounds gains and limits (about 1e-6 relative), which would make the two drift apart.

To watch a policy (here: hold the current pose) on a machine with a display::

    from dm_control import viewer
    env = make_dmc_env(robot, split.x, split.scene, split.frame)
    viewer.launch(env, policy=lambda step: step.observation["q"])
"""

from __future__ import annotations

import collections
import copy
from collections.abc import Callable
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import torch
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from c3po.envs.kinematics import MujocoKeypoints
from c3po.envs.retarget import (
    KEYPOINT_NAMES,
    KEYPOINTS_KEY,
    Q_KEY,
    REWARD_LAGS,
    SKELETON_KEY,
    arm_reward,
    split_seed,
)
from c3po.envs.stream import SkeletonStream
from c3po.robots.sim import CONTROL_DT, RobotSim, _calibrated_alpha, _ServoCore

if TYPE_CHECKING:
    from c3po.policies.networks import VAE
    from c3po.robots.robot import Robot


class ServoPhysics(dm_mujoco.Physics):
    """A dm_control ``Physics`` that plays the next commanded plan over the control step.

    :meth:`command_setpoints` gives one actuator set-point per substep (the last one is held if
    the step has more substeps); :meth:`command_pose` places the joints kinematically (no
    dynamics; ``qvel = 0``). Without a plan, :meth:`step` is dm_control's own. After a planned
    step all derived quantities are up to date (``mj_forward``), for rendering and sensors.
    """

    _plan: tuple[str, np.ndarray] | None = None

    def command_setpoints(self, setpoints: np.ndarray) -> None:
        """Set-points ``[K, nu]`` for the substeps of the next :meth:`step`."""
        self._plan = ("setpoints", np.asarray(setpoints, dtype=np.float64))

    def command_pose(self, qpos: np.ndarray) -> None:
        """The full ``qpos`` the next :meth:`step` jumps to."""
        self._plan = ("pose", np.asarray(qpos, dtype=np.float64))

    def step(self, nstep: int = 1) -> None:
        plan, self._plan = self._plan, None
        if plan is None:
            super().step(nstep)
            return
        kind, values = plan
        model, data = self.model.ptr, self.data.ptr
        with self.check_invalid_state():
            if kind == "pose":
                data.qpos[:] = values
                data.qvel[:] = 0.0
                data.time += nstep * model.opt.timestep
            else:
                for k in range(nstep):
                    data.ctrl[:] = values[min(k, len(values) - 1)]
                    mujoco.mj_step(model, data)
            mujoco.mj_forward(model, data)


def servo_physics(robot: Robot) -> ServoPhysics:
    """A :class:`ServoPhysics` of the robot's servo model (a private copy of ``mj_model``)."""
    return ServoPhysics.from_model(wrapper.MjModel(copy.copy(robot.mj_model())))


class RetargetTask(base.Task):
    """Phase-2 retargeting of one skeleton stream by one robot (a dm_control task).

    Args:
        robot: the loaded robot.
        frames, scenes, frame_index: the skeleton frames (see :class:`SkeletonStream`).
        sim: ``"servo"`` or ``"kinematic"``, as in :class:`~c3po.robots.RobotSim`.
        reward_lag: 0 (score the reached pose against the frame the policy saw) or 1.
        shuffle: random scene order (True) or the order of first appearance.
        start_q: the pose every episode starts from (``[n]``); None draws the reset noise.
        skeleton_filter: maps a skeleton ``[25, 3]`` to the one the reward scores against
            (e.g. psi_s(rho_s(x)), see :func:`make_dmc_env`); None scores the raw skeleton.
        random: seed or ``numpy.random.RandomState`` of the scene order and reset noise
            (``DMControlWrapper.set_seed`` replaces it).
    """

    def __init__(
        self,
        robot: Robot,
        frames: torch.Tensor | np.ndarray,
        scenes: torch.Tensor | np.ndarray,
        frame_index: torch.Tensor | np.ndarray | None = None,
        *,
        sim: str = "servo",
        reward_lag: int = 0,
        shuffle: bool = True,
        start_q: torch.Tensor | None = None,
        skeleton_filter: Callable[[torch.Tensor], torch.Tensor] | None = None,
        random: int | np.random.RandomState | None = None,
    ) -> None:
        if sim not in ("servo", "kinematic"):
            raise ValueError(f"sim: expected 'servo' or 'kinematic', got {sim!r}")
        if reward_lag not in REWARD_LAGS:
            raise ValueError(f"reward_lag: expected 0 or 1, got {reward_lag!r}")
        super().__init__(random=random)
        self.robot = robot
        self.sim_mode = sim
        self.reward_lag = int(reward_lag)
        self.stream = SkeletonStream(frames, scenes, frame_index, num_streams=1, shuffle=shuffle)
        self.start_q = None if start_q is None else robot.clamp(torch.as_tensor(start_q).float())
        self.skeleton_filter = skeleton_filter
        self._keypoints = MujocoKeypoints(robot, KEYPOINT_NAMES)
        self._servo: _ServoCore | None = None
        if sim == "servo":
            self._servo = _ServoCore(robot)
            self._servo.alpha = _calibrated_alpha(robot)
        self._columns: np.ndarray | None = None
        self._setpoint = np.zeros(robot.n)
        self._seen = torch.zeros(self.stream.frames.shape[1:])
        self._reward = 0.0

    # --------------------------------------------------------------------------- helpers
    def _qpos_columns(self, physics: dm_mujoco.Physics) -> np.ndarray:
        if self._columns is None:
            model = physics.model.ptr
            self._columns = np.array([model.joint(n).qposadr[0] for n in self.robot.joint_names])
        return self._columns

    def joint_state(self, physics: dm_mujoco.Physics) -> torch.Tensor:
        """The measured command joints ``[n]`` float32."""
        return torch.from_numpy(
            physics.data.qpos[self._qpos_columns(physics)].astype(np.float32)
        ).clone()

    def _frame(self) -> torch.Tensor:
        frame, _ = self.stream.current()
        return frame[0]

    # ------------------------------------------------------------------------ dm_control
    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        stream_seed, noise_seed = (int(s) for s in self.random.randint(2**31 - 1, size=2))
        self.stream.seed(stream_seed)
        self.stream.reset()
        if self.start_q is not None:
            q0 = self.start_q
        else:
            q0 = RobotSim(self.robot, 1, "kinematic", noise_seed).reset_noise(1)[0]
        q64 = q0.double().numpy()
        if isinstance(physics, ServoPhysics):
            physics._plan = None
        physics.data.qpos[self._qpos_columns(physics)] = q64
        physics.data.qvel[:] = 0.0
        physics.data.ctrl[:] = q64
        self._setpoint = q64.copy()
        self._reward = 0.0

    def before_step(self, action: np.ndarray, physics: ServoPhysics) -> None:
        target = torch.as_tensor(np.asarray(action), dtype=torch.float32).reshape(self.robot.n)
        if not torch.isfinite(target).all():
            raise ValueError("action: non-finite values (NaN or inf) in the joint command")
        target = self.robot.clamp(target)
        self._seen = self._frame()
        if self._servo is not None:
            plan = self._servo.setpoints(self._setpoint[None], target.double().numpy()[None])[0]
            self._setpoint = plan[-1].copy()
            physics.command_setpoints(plan)
        else:
            qpos = physics.data.qpos.copy()
            qpos[self._qpos_columns(physics)] = target.double().numpy()
            physics.command_pose(qpos)

    def after_step(self, physics: dm_mujoco.Physics) -> None:
        self.stream.advance()
        scored = self._seen if self.reward_lag == 0 else self._frame()
        if self.skeleton_filter is not None:
            scored = self.skeleton_filter(scored)
        keypoints = self._keypoints(self.joint_state(physics))
        self._reward = float(arm_reward(scored, keypoints))

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        return self._reward

    def get_termination(self, physics: dm_mujoco.Physics) -> None:
        return None  # continuing task

    def get_observation(self, physics: dm_mujoco.Physics) -> collections.OrderedDict:
        q = self.joint_state(physics)
        return collections.OrderedDict(
            [
                (SKELETON_KEY, self._frame().numpy().copy()),
                (Q_KEY, q.numpy()),
                (KEYPOINTS_KEY, self._keypoints(q).numpy()),
            ]
        )

    def observation_spec(self, physics: dm_mujoco.Physics) -> collections.OrderedDict:
        joints = self.stream.frames.shape[1]
        return collections.OrderedDict(
            [
                (SKELETON_KEY, specs.Array((joints, 3), np.float32, name=SKELETON_KEY)),
                (Q_KEY, specs.Array((self.robot.n,), np.float32, name=Q_KEY)),
                (KEYPOINTS_KEY, specs.Array((6, 3), np.float32, name=KEYPOINTS_KEY)),
            ]
        )

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.BoundedArray:
        lim = self.robot.limits.numpy()
        return specs.BoundedArray(
            (self.robot.n,), np.float32, lim[:, 0], lim[:, 1], name="joint_targets"
        )


def make_dmc_env(
    robot: Robot,
    frames: torch.Tensor | np.ndarray,
    scenes: torch.Tensor | np.ndarray,
    frame_index: torch.Tensor | np.ndarray | None = None,
    *,
    sim: str = "servo",
    reward_lag: int = 0,
    skeleton_vae: VAE | None = None,
    sample: bool = False,
    shuffle: bool = True,
    start_q: torch.Tensor | None = None,
    seed: int | None = None,
) -> control.Environment:
    """The dm_control environment of the task (50 ms control step, no time limit).

    With ``skeleton_vae`` the reward scores the filtered skeleton psi_s(rho_s(x)) through the
    same :class:`~c3po.envs.transforms.SkeletonEncoding` as the batched environment.
    """
    skeleton_filter = None
    if skeleton_vae is not None:
        from c3po.envs.transforms import SkeletonEncoding

        encoding = SkeletonEncoding(skeleton_vae, sample)

        def skeleton_filter(x: torch.Tensor) -> torch.Tensor:
            return encoding.encode(x)[1]

    (task_seed,) = split_seed(seed, 1)
    task = RetargetTask(
        robot, frames, scenes, frame_index, sim=sim, reward_lag=reward_lag, shuffle=shuffle,
        start_q=start_q, skeleton_filter=skeleton_filter, random=task_seed,
    )  # fmt: skip
    return control.Environment(servo_physics(robot), task, control_timestep=CONTROL_DT)
