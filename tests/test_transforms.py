"""Each phase-2 transform: what it writes at reset and at step, its specs, and its statistics."""

from __future__ import annotations

import pytest
import torch
from env_helpers import toy_frames, toy_models
from tensordict import TensorDict
from torchrl.data import Unbounded
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.transforms.rnd import RunningMeanStd
from torchrl.envs.utils import check_env_specs

from c3po.envs import (
    CommandSmoothing,
    CyclicState,
    DiscountedReturnScaling,
    LatentActionDecoding,
    RetargetEnv,
    SkeletonEncoding,
    SkeletonReward,
    arm_reward,
    make_env,
    obs_norm_state,
)


def _base(robot, num_envs=3, sim="kinematic", lag=0, **kw):
    frames, scenes, index = toy_frames()
    return RetargetEnv(
        robot, frames, scenes, index, num_envs=num_envs, sim=sim, reward_lag=lag, seed=0, **kw
    )


def _encode(vae, skeleton):
    with torch.no_grad():
        z = vae.latent(skeleton.reshape(*skeleton.shape[:-2], 75))
        return z, vae.decode(z).reshape(skeleton.shape)


def test_skeleton_encoding_at_reset_and_step(nao, models):
    env = TransformedEnv(_base(nao), SkeletonEncoding(models.skeleton))
    check_env_specs(env)
    spec = env.observation_spec
    assert isinstance(spec["z_skel"], Unbounded) and spec["z_skel"].shape == (3, 7)
    assert spec["skeleton_filtered"].shape == (3, 25, 3)
    reset = env.reset()
    z, filtered = _encode(models.skeleton, reset["skeleton"])
    torch.testing.assert_close(reset["z_skel"], z)
    torch.testing.assert_close(reset["skeleton_filtered"], filtered)
    td = env.rollout(3, break_when_any_done=False)
    z, filtered = _encode(models.skeleton, td["next", "skeleton"])
    torch.testing.assert_close(td["next", "z_skel"], z)
    torch.testing.assert_close(td["next", "skeleton_filtered"], filtered)


def test_frozen_networks_stay_frozen(nao, models):
    encoding = SkeletonEncoding(models.skeleton)
    env = TransformedEnv(_base(nao), encoding)
    env.train()
    assert not encoding.vae.training
    assert not any(p.requires_grad for p in encoding.vae.parameters())
    assert all(p.requires_grad for p in models.skeleton.parameters())  # the caller's copy
    td = env.reset()
    assert not td["z_skel"].requires_grad
    # a private copy: training the caller's network later does not change the environment
    with torch.no_grad():
        models_copy = toy_models(nao)
        models_copy.skeleton.mu.bias.add_(1.0)
    before = encoding.encode(td["skeleton"])[0]
    frozen_copy = SkeletonEncoding(models_copy.skeleton)
    with torch.no_grad():
        models_copy.skeleton.mu.bias.sub_(1.0)
    torch.testing.assert_close(frozen_copy.encode(td["skeleton"])[0], before + 1.0)


def test_skeleton_encoding_can_sample(nao, models):
    encoding = SkeletonEncoding(models.skeleton, sample=True)
    x = toy_frames()[0][:4]
    torch.manual_seed(0)
    a = encoding.encode(x)[0]
    torch.manual_seed(0)
    b = encoding.encode(x)[0]
    assert torch.equal(a, b) and not torch.equal(a, encoding.encode(x)[0])


def test_cyclic_state_uses_the_measured_joint_state(nao, models):
    env = TransformedEnv(
        _base(nao, sim="servo"),
        Compose(SkeletonEncoding(models.skeleton), CyclicState(models.robot)),
    )
    check_env_specs(env)
    assert env.observation_spec["cyclic_state"].shape == (3, 14)
    reset = env.reset()
    with torch.no_grad():
        expected = torch.cat([reset["z_skel"], models.robot.latent(reset["q"])], -1)
    torch.testing.assert_close(reset["cyclic_state"], expected)
    td = env.rollout(4, break_when_any_done=False)
    nxt = td["next"]
    with torch.no_grad():
        expected = torch.cat([nxt["z_skel"], models.robot.latent(nxt["q"])], -1)
    torch.testing.assert_close(nxt["cyclic_state"], expected)
    # q_{t+1} is measured (servo lag), not the decoded command
    assert not torch.allclose(nxt["q"], td["action"], atol=1e-3)


def test_latent_action_decoding(nao, models):
    mean, std = models.robot_latent_mean, models.robot_latent_std
    decoding = LatentActionDecoding(models.robot, mean, std, nao)
    env = TransformedEnv(_base(nao, num_envs=2), decoding)
    check_env_specs(env)
    assert isinstance(env.action_spec, Unbounded) and env.action_spec.shape == (2, 7)
    assert env.base_env.action_spec.shape == (2, nao.n)
    env.reset()
    action = torch.randn(2, 7, generator=torch.Generator().manual_seed(0))
    out = env.step(TensorDict(action=action, batch_size=[2]))
    assert torch.equal(out["action"], action)  # the policy's latent is what gets recorded
    with torch.no_grad():
        expected = nao.clamp(models.robot.decode(mean + std * action))
    torch.testing.assert_close(out["next", "q"], expected)  # kinematic: q = target
    far = env.step(TensorDict(action=torch.full((2, 7), 1e3), batch_size=[2]))["next", "q"]
    assert (far >= nao.limits[:, 0]).all() and (far <= nao.limits[:, 1]).all()
    with pytest.raises(ValueError, match="latent_mean"):
        LatentActionDecoding(models.robot, mean[:3], std, nao)


@pytest.mark.parametrize("lag", [0, 1])
def test_filtered_reward_scores_the_filtered_skeleton(nao, models, lag):
    env = TransformedEnv(
        _base(nao, lag=lag),
        Compose(SkeletonEncoding(models.skeleton), SkeletonReward("skeleton_filtered")),
    )
    check_env_specs(env)
    td = env.rollout(5, break_when_any_done=False)
    source = td if lag == 0 else td["next"]
    expected = arm_reward(source["skeleton_filtered"], td["next", "robot_keypoints"])
    torch.testing.assert_close(td["next", "reward"].squeeze(-1), expected)
    raw = arm_reward(source["skeleton"], td["next", "robot_keypoints"])
    assert not torch.allclose(raw, expected, atol=1e-3)  # untrained VAE: a different skeleton


def test_observation_normalisation_pools_the_envs(nao, models):
    frames, scenes, index = toy_frames()
    env = make_env(nao, models, frames, scenes, index, num_envs=4, critic="acyclic", seed=0)
    norm = env.transform[2]
    assert norm.in_keys == ["z_skel"]
    td = env.rollout(30, break_when_any_done=False)
    assert norm.loc["z_skel"].shape == (7,)  # one statistic for all N streams
    raw = SkeletonEncoding(models.skeleton).encode(td["next", "skeleton"])[0]
    torch.testing.assert_close(
        td["next", "z_skel"][:, -1], ((raw - norm.loc["z_skel"]) / norm.scale["z_skel"])[:, -1]
    )
    state = obs_norm_state(env)
    again = make_env(
        nao, models, frames, scenes, index, num_envs=4, critic="acyclic", obs_norm_state=state,
        frozen=True, seed=0,
    )  # fmt: skip
    torch.testing.assert_close(again.transform[2].loc["z_skel"], norm.loc["z_skel"])
    torch.testing.assert_close(again.transform[2].scale["z_skel"], norm.scale["z_skel"])


def test_discounted_return_scaling_by_hand(nao):
    check_env_specs(TransformedEnv(_base(nao, num_envs=2), DiscountedReturnScaling()))
    env = TransformedEnv(_base(nao, num_envs=2), DiscountedReturnScaling(gamma=0.5, eps=1e-8))
    scaling = env.transform
    rms = RunningMeanStd(shape=())  # the same statistics, kept by hand
    returns = torch.zeros(2, 1)
    target = TensorDict(action=nao.rest.expand(2, -1), batch_size=[2])
    seen = env.reset()["skeleton"]
    for _ in range(6):
        nxt = env.step(target.clone())["next"]
        raw = arm_reward(seen, nxt["robot_keypoints"]).unsqueeze(-1)
        returns = 0.5 * returns + raw
        rms.update(returns)
        torch.testing.assert_close(nxt["reward"], raw / (rms.var + 1e-8).sqrt())
        seen = nxt["skeleton"]
    assert scaling.stats.count.item() == pytest.approx(12 + 1e-4)
    var = scaling.stats.var.clone()
    scaling.freeze()
    env.step(target.clone())
    assert torch.equal(scaling.stats.var, var)
    env.reset()
    assert torch.equal(scaling._returns, torch.zeros(2, 1))


def test_command_smoothing_filters_the_decoded_commands(nao, models):
    mean, std = models.robot_latent_mean, models.robot_latent_std
    decoding = LatentActionDecoding(models.robot, mean, std, nao)
    env = TransformedEnv(_base(nao, num_envs=2), Compose(CommandSmoothing(0.9), decoding.clone()))
    check_env_specs(env)
    env.reset()
    g = torch.Generator().manual_seed(1)
    actions = torch.randn(3, 2, 7, generator=g)
    targets = [decoding.decode(a) for a in actions]
    q = [env.step(TensorDict(action=a, batch_size=[2]))["next", "q"] for a in actions]
    torch.testing.assert_close(q[0], targets[0])  # the first command passes unchanged
    torch.testing.assert_close(q[1], 0.9 * q[0] + 0.1 * targets[1])
    torch.testing.assert_close(q[2], 0.9 * q[1] + 0.1 * targets[2])
    reset = env.reset(TensorDict(_reset=torch.tensor([[True], [False]]), q=q[2], batch_size=[2]))
    assert torch.equal(reset["q"][1], q[2][1])
    after = env.step(TensorDict(action=actions[0], batch_size=[2]))["next", "q"]
    torch.testing.assert_close(after[0], targets[0][0])  # the reset env starts afresh
    torch.testing.assert_close(after[1], 0.9 * q[2][1] + 0.1 * targets[0][1])
