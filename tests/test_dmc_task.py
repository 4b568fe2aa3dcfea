"""The dm_control task agrees with the batched environment and wraps into TorchRL."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from dm_env import StepType
from env_helpers import toy_frames, toy_models
from torchrl.envs import Compose, DMControlWrapper, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from c3po.envs import RetargetEnv, SkeletonEncoding, SkeletonReward, make_dmc_env
from c3po.robots import load_robot


def _batched_run(robot, frames, scenes, index, actions, sim, lag, models=None):
    base = RetargetEnv(
        robot, frames, scenes, index, num_envs=1, sim=sim, reward_lag=lag, shuffle=False,
        start_q=robot.rest,
    )  # fmt: skip
    env = base
    if models is not None:
        env = TransformedEnv(base, Compose(SkeletonEncoding(models.skeleton), SkeletonReward()))
    td = env.reset()
    rewards, qs = [], []
    for a in actions:
        td["action"] = a[None]
        td = env.step(td)
        rewards.append(td["next", "reward"].item())
        qs.append(td["next", "q"][0])
        td = step_mdp(td)
    return np.array(rewards), torch.stack(qs)


def _dmc_run(robot, frames, scenes, index, actions, sim, lag, models=None):
    env = make_dmc_env(
        robot, frames, scenes, index, sim=sim, reward_lag=lag, shuffle=False, start_q=robot.rest,
        skeleton_vae=None if models is None else models.skeleton,
    )  # fmt: skip
    first = env.reset()
    assert first.step_type == StepType.FIRST
    rewards, qs = [], []
    for a in actions:
        step = env.step(a.numpy())
        assert step.step_type == StepType.MID  # continuing: never LAST
        rewards.append(step.reward)
        qs.append(torch.from_numpy(step.observation["q"]))
    return np.array(rewards), torch.stack(qs)


@pytest.mark.parametrize("sim", ["kinematic", "servo"])
@pytest.mark.parametrize("lag", [0, 1])
def test_same_rewards_as_the_batched_env(nao, sim, lag):
    frames, scenes, index = toy_frames(scenes=3, frames_per_scene=10, shuffle_rows=True)
    actions = nao.random_q(45, generator=torch.Generator().manual_seed(2))  # crosses scenes
    r_env, q_env = _batched_run(nao, frames, scenes, index, actions, sim, lag)
    r_dmc, q_dmc = _dmc_run(nao, frames, scenes, index, actions, sim, lag)
    np.testing.assert_allclose(r_dmc, r_env, rtol=0, atol=1e-6)
    torch.testing.assert_close(q_dmc, q_env, rtol=0, atol=1e-6)
    assert r_env.std() > 0.01  # a real signal, not a constant


def test_same_filtered_rewards_on_a_user_robot(toy_robot_dir):
    robot = load_robot(toy_robot_dir)
    models = toy_models(robot)
    frames, scenes, index = toy_frames(scenes=2, frames_per_scene=8)
    actions = robot.random_q(20, generator=torch.Generator().manual_seed(0))
    r_env, _ = _batched_run(robot, frames, scenes, index, actions, "servo", 0, models)
    r_dmc, _ = _dmc_run(robot, frames, scenes, index, actions, "servo", 0, models)
    np.testing.assert_allclose(r_dmc, r_env, rtol=0, atol=1e-6)
    r_raw, _ = _dmc_run(robot, frames, scenes, index, actions, "servo", 0)
    assert np.abs(r_raw - r_dmc).max() > 1e-3  # the filter changes what is scored


def test_torchrl_wraps_the_dm_control_env(nao):
    frames, scenes, index = toy_frames()
    env = DMControlWrapper(make_dmc_env(nao, frames, scenes, index, seed=0))
    check_env_specs(env)
    assert env.action_spec.shape == (nao.n,)
    assert torch.equal(env.action_spec.space.low, nao.limits[:, 0])
    assert env.observation_spec["skeleton"].shape == (25, 3)
    assert env.observation_spec["q"].shape == (nao.n,)
    # the wrapper's seed drives the scene order and the reset noise
    env.set_seed(3)
    a = env.reset()
    env.set_seed(3)
    b = env.reset()
    env.set_seed(4)
    c = env.reset()
    assert torch.equal(a["q"], b["q"]) and torch.equal(a["skeleton"], b["skeleton"])
    assert not torch.equal(a["q"], c["q"])
    td = env.rollout(5)
    assert td["next", "reward"].shape == (5, 1) and not td["next", "done"].any()


def test_task_rejects_bad_actions(nao):
    frames, scenes, _ = toy_frames(scenes=1)
    env = make_dmc_env(nao, frames, scenes, sim="kinematic")
    env.reset()
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(nao.n, np.nan))
    step = env.step(np.full(nao.n, 10.0))
    assert np.array_equal(step.observation["q"], nao.limits[:, 1].numpy())
