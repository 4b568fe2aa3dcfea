"""The batched phase-2 environment: specs, reward, skeleton streams, determinism, the factory."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from env_helpers import skeleton_with_arms, toy_frames, toy_models
from tensordict import TensorDict
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor, ValueOperator

from c3po.envs import (
    RetargetEnv,
    SkeletonStream,
    make_env,
    make_eval_env,
    make_inference,
    obs_norm_state,
    policy_keys,
    set_frozen,
)
from c3po.envs.kinematics import MujocoKeypoints
from c3po.envs.retarget import KEYPOINT_NAMES
from c3po.robots import list_robots, load_robot


def _step(env, action):
    return env.step(TensorDict(action=action, batch_size=env.batch_size))["next"]


def _actor(env, hidden=(32,), seed=0):
    """A Gaussian actor on the environment's keys (state-independent log-std)."""
    torch.manual_seed(seed)
    keys = policy_keys("cyclic")
    net = nn.Sequential(
        MLP(in_features=7, out_features=7, num_cells=list(hidden)),
        AddStateIndependentNormalScale(7),
    )
    module = TensorDictModule(net, in_keys=[keys["actor"]], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        spec=env.action_spec,
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


# ---------------------------------------------------------------------------------- specs
@pytest.mark.parametrize("name", list_robots())
def test_specs_of_every_packaged_robot(name):
    robot = load_robot(name)
    frames, scenes, index = toy_frames()
    base = RetargetEnv(robot, frames, scenes, index, num_envs=3, seed=0)
    check_env_specs(base)
    assert base.action_spec.shape == (3, robot.n)
    assert torch.equal(base.action_spec.space.low[0], robot.limits[:, 0])
    env = make_env(robot, toy_models(robot), frames, scenes, index, num_envs=3, seed=0)
    check_env_specs(env)
    assert env.action_spec.shape == (3, 7)


def test_specs_of_a_user_robot_folder(toy_robot_dir):
    robot = load_robot(toy_robot_dir)
    frames, scenes, index = toy_frames()
    models = toy_models(robot)
    for critic, skeleton in (("cyclic", "filtered"), ("acyclic", "raw")):
        env = make_env(
            robot, models, frames, scenes, index, num_envs=2, critic=critic,
            reward_skeleton=skeleton, reward_scaling=True, seed=1,
        )  # fmt: skip
        check_env_specs(env)
    check_env_specs(RetargetEnv(robot, frames, scenes, num_envs=2, sim="kinematic", seed=0))


def test_keypoints_equal_the_torch_kinematics(toy_robot_dir):
    for robot in (load_robot("baxter"), load_robot(toy_robot_dir)):
        q = robot.random_q(17, generator=torch.Generator().manual_seed(3))
        got = MujocoKeypoints(robot, KEYPOINT_NAMES)(q)
        assert got.shape == (17, 6, 3) and got.dtype == torch.float32
        torch.testing.assert_close(got, robot.keypoints(q), atol=1e-6, rtol=0)


# --------------------------------------------------------------------------------- reward
def test_reward_of_hand_made_poses(nao):
    q = nao.clamp(torch.tensor([0.3, -0.2, 0.5, 0.4, -1.0, -0.6] + [0.1] * 8))
    kp = nao.keypoints(q)
    same = skeleton_with_arms(2.5 * kp + torch.tensor([0.1, -0.3, 0.2]))  # scaled, moved
    opposite = skeleton_with_arms(-kp)
    frames = torch.stack([same, opposite])
    env = RetargetEnv(nao, frames, torch.tensor([0, 0]), num_envs=1, sim="kinematic", seed=0)
    env.reset()
    r_same = _step(env, q[None])["reward"]
    r_opposite = _step(env, q[None])["reward"]
    assert r_same.shape == (1, 1)
    assert r_same.item() == pytest.approx(1.0, abs=1e-5)
    assert r_opposite.item() == pytest.approx(math.exp(-2 * math.pi), abs=1e-6)


def test_reward_lag_pairs_the_pose_with_this_or_the_next_frame(nao):
    g = torch.Generator().manual_seed(0)
    poses = nao.random_q(6, generator=g)
    frames = skeleton_with_arms(nao.keypoints(poses))  # frame t shows the arms of poses[t]
    scenes = torch.zeros(6, dtype=torch.int64)
    rewards = {}
    for lag in (0, 1):
        env = RetargetEnv(nao, frames, scenes, num_envs=1, sim="kinematic", reward_lag=lag)
        env.reset()
        # the policy reaches, at every step, the pose of the frame it sees
        rewards[lag] = [_step(env, poses[t : t + 1])["reward"].item() for t in range(5)]
    assert rewards[0] == pytest.approx([1.0] * 5, abs=1e-5)
    assert max(rewards[1]) < 0.99  # scored against the next frame: a one-frame lag


def test_all_zero_skeletons_are_nan_free(nao):
    frames, scenes, index = toy_frames(scenes=2, frames_per_scene=4)
    frames[::2] = 0.0  # degenerate frames between normal ones
    env = make_env(
        nao, toy_models(nao), frames, scenes, index, num_envs=4, reward_scaling=True, seed=0
    )
    td = env.rollout(12, break_when_any_done=False)
    for key, value in td.items(include_nested=True, leaves_only=True):
        if value.is_floating_point():
            assert torch.isfinite(value).all(), key
    base = RetargetEnv(nao, torch.zeros(3, 25, 3), torch.zeros(3, dtype=torch.int64), seed=0)
    base.reset()
    reward = _step(base, nao.rest[None])["reward"]
    assert reward.item() == pytest.approx(math.exp(-math.pi), abs=1e-6)  # no direction: 90 deg


def test_actions_are_clamped_and_checked(nao):
    env = RetargetEnv(nao, *toy_frames()[:2], num_envs=2, sim="kinematic", seed=0)
    env.reset()
    out = _step(env, torch.full((2, nao.n), 100.0))
    assert torch.equal(out["q"], nao.limits[:, 1].expand(2, -1))
    with pytest.raises(ValueError, match="non-finite"):
        _step(env, torch.full((2, nao.n), float("nan")))


# -------------------------------------------------------------------------------- streams
def test_stream_plays_scenes_in_temporal_order_and_never_resets(nao):
    frames, scenes, index = toy_frames(scenes=5, frames_per_scene=7, shuffle_rows=True)
    env = RetargetEnv(nao, frames, scenes, index, num_envs=3, sim="kinematic", seed=4)
    td = env.rollout(5 * 7 * 2 + 3, break_when_any_done=False)  # two passes and a bit
    rows = td["frame_id"]  # [N, T] rows of the (shuffled) frame array
    assert not td["next", "done"].any() and not td["next", "truncated"].any()
    for stream in rows:
        played = [(int(scenes[r]), int(index[r])) for r in stream]
        blocks = [played[i : i + 7] for i in range(0, 70, 7)]
        for block in blocks:  # a scene: one id, frames 0..6 in order
            assert {s for s, _ in block} == {block[0][0]}
            assert [f for _, f in block] == list(range(7))
        first, second = [b[0][0] for b in blocks[:5]], [b[0][0] for b in blocks[5:]]
        assert sorted(first) == sorted(second) == [10, 20, 30, 40, 50]  # every scene once
    # no reset at scene boundaries: the robot keeps the commanded pose across them
    assert torch.equal(td["next", "q"], td["action"])
    assert torch.equal(td["q"][:, 1:], td["next", "q"][:, :-1])
    # the next observation's skeleton is the next frame of the stream
    assert torch.equal(td["next", "frame_id"][:, :-1], rows[:, 1:])
    assert torch.equal(td["skeleton"], frames[rows])


def test_streams_mix_classes_and_reshuffle():
    # 6 classes x 4 scenes; scene ids grouped by class (class = id // 100)
    scenes = torch.tensor([100 * c + s for c in range(6) for s in range(4)]).repeat_interleave(3)
    frames = torch.randn(len(scenes), 25, 3)
    stream = SkeletonStream(frames, scenes, num_streams=2, seed=0)
    played = []
    for _ in range(2 * 24 * 3):  # two passes over the 24 scenes of 3 frames
        played.append(scenes[torch.from_numpy(stream.rows())])
        stream.advance()
    orders = torch.stack(played, dim=1)[:, ::3].tolist()  # the scene of each 3-frame block
    for order in orders:
        first, second = order[:24], order[24:48]
        assert sorted(first) == sorted(second) == sorted(set(scenes.tolist()))
        assert first != second  # a new order after every pass
        classes = [s // 100 for s in first]
        assert classes != sorted(classes)  # classes mixed, not played class by class
        assert len(set(classes[:8])) >= 3
    assert orders[0][:24] != orders[1][:24]  # each stream has its own order


def test_unshuffled_stream_follows_first_appearance():
    scenes = torch.tensor([7, 7, 3, 3, 3, 9])
    stream = SkeletonStream(torch.randn(6, 25, 3), scenes, shuffle=False)
    played = []
    for _ in range(12):
        played.append(int(stream.rows()[0]))
        stream.advance()
    assert played == [0, 1, 2, 3, 4, 5] * 2


def test_bad_frames_are_rejected(nao):
    with pytest.raises(ValueError, match="frames"):
        RetargetEnv(nao, torch.randn(4, 24, 3), torch.zeros(4, dtype=torch.int64))
    with pytest.raises(ValueError, match="scenes"):
        RetargetEnv(nao, torch.randn(4, 25, 3), torch.zeros(3, dtype=torch.int64))
    with pytest.raises(ValueError, match="sim"):
        RetargetEnv(nao, torch.randn(4, 25, 3), torch.zeros(4, dtype=torch.int64), sim="x")


# ---------------------------------------------------------------------- seeds and resets
def test_fixed_seed_is_deterministic(nao):
    frames, scenes, index = toy_frames()
    actions = nao.random_q(8, 4, generator=torch.Generator().manual_seed(1))
    runs = []
    for seed in (5, 5, 6):
        env = RetargetEnv(nao, frames, scenes, index, num_envs=4, seed=seed)
        out = [env.reset()]
        out += [_step(env, a) for a in actions]
        runs.append(torch.stack([o.select("q", "frame_id", "skeleton") for o in out]))
    assert (runs[0] == runs[1]).all()
    assert not torch.equal(runs[0]["frame_id"], runs[2]["frame_id"])
    assert not torch.equal(runs[0]["q"][0], runs[2]["q"][0])  # other reset noise
    env = RetargetEnv(nao, frames, scenes, index, num_envs=4, seed=0)
    env.set_seed(5)
    again = env.reset()
    assert torch.equal(again["frame_id"], runs[0]["frame_id"][0])


def test_partial_reset_restarts_only_the_masked_envs(nao):
    frames, scenes, index = toy_frames()
    env = RetargetEnv(nao, frames, scenes, index, num_envs=3, sim="kinematic", seed=0)
    env.reset()
    target = nao.rest.expand(3, -1)
    for _ in range(4):
        last = _step(env, target)
    mask = torch.tensor([[True], [False], [False]])
    # as a collector does: the current observation with the reset signal
    out = env.reset(last.exclude("reward").set("_reset", mask))
    assert torch.equal(out["q"][1:], last["q"][1:])
    assert torch.equal(out["frame_id"][1:], last["frame_id"][1:])
    assert not torch.equal(out["q"][0], target[0])  # reset noise around the zero pose
    # the env itself kept the other streams and robots where they were
    assert torch.equal(torch.from_numpy(env.stream.rows())[1:], last["frame_id"][1:])
    assert torch.equal(env.sim.q[1:], last["q"][1:])
    assert torch.equal(env.sim.q[0], out["q"][0])
    start = RetargetEnv(nao, frames, scenes, num_envs=2, start_q=nao.rest, seed=0).reset()
    assert torch.equal(start["q"], nao.rest.expand(2, -1))


# -------------------------------------------------------------------------------- factory
def test_collector_batch_with_actor_and_critic(nao):
    frames, scenes, index = toy_frames()
    env = make_env(nao, toy_models(nao), frames, scenes, index, num_envs=4, seed=0)
    actor = _actor(env)
    keys = policy_keys("cyclic")
    critic = ValueOperator(MLP(in_features=14, out_features=1, num_cells=[32]), [keys["critic"]])
    collector = Collector(
        env, actor, frames_per_batch=4 * 8, total_frames=4 * 16,
        auto_register_policy_transforms=False,
    )  # fmt: skip
    batches = []
    for batch in collector:
        assert batch.batch_size == (4, 8)
        assert batch["action"].shape == (4, 8, 7) and batch["action_log_prob"].shape == (4, 8)
        assert batch["next", "reward"].shape == (4, 8, 1)
        values = critic(batch["next"].clone())["state_value"]  # critic input exists at t+1
        assert values.shape == (4, 8, 1) and torch.isfinite(values).all()
        batches.append(batch)
    collector.shutdown()
    # continuing streams across batches: the second batch starts where the first ended
    assert torch.equal(batches[1]["frame_id"][:, 0], batches[0]["next", "frame_id"][:, -1])


def test_inference_takes_the_path_of_the_environment(nao):
    frames, scenes, index = toy_frames()
    models = toy_models(nao)
    train = make_env(nao, models, frames, scenes, index, num_envs=4, seed=0)
    train.rollout(20, break_when_any_done=False)
    state = obs_norm_state(train)
    assert state["keys"] == ["z_skel", "cyclic_state"]
    env = make_env(
        nao, models, frames, scenes, index, num_envs=2, sim="kinematic", shuffle=False,
        obs_norm_state=state, frozen=True, seed=0,
    )  # fmt: skip
    actor = _actor(env)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(6, actor, break_when_any_done=False)
    # kinematic mode: the measured pose is the decoded, clamped joint target
    policy = make_inference(models, nao, actor, state)
    targets = policy(td["skeleton"].reshape(-1, 25, 3)).reshape(2, 6, nao.n)
    torch.testing.assert_close(targets, td["next", "q"], atol=1e-6, rtol=0)
    # with the command filter, frame by frame
    env = make_env(
        nao, models, frames, scenes, index, num_envs=2, sim="kinematic", shuffle=False,
        obs_norm_state=state, frozen=True, command_filter=0.9, seed=0,
    )  # fmt: skip
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(6, actor, break_when_any_done=False)
    policy = make_inference(models, nao, actor, state, command_filter=0.9)
    targets = torch.stack([policy(td["skeleton"][:, t]) for t in range(6)], dim=1)
    torch.testing.assert_close(targets, td["next", "q"], atol=1e-6, rtol=0)
    policy.reset()
    torch.testing.assert_close(policy(td["skeleton"][:, 3]), decoded_once(policy, td, 3))
    assert obs_norm_state(env)["state_dict"]["_extra_state"].keys() == (
        state["state_dict"]["_extra_state"].keys()
    )
    for key, value in obs_norm_state(env)["state_dict"]["_extra_state"].items():
        assert torch.equal(value, state["state_dict"]["_extra_state"][key])  # frozen
    # the snapshot and the evaluation copy do not follow the training env's statistics
    snapshot = {k: v.clone() for k, v in state["state_dict"]["_extra_state"].items()}
    frozen_stats = {
        k: v.clone() for k, v in obs_norm_state(env)["state_dict"]["_extra_state"].items()
    }
    train.rollout(5, break_when_any_done=False)
    for key, value in state["state_dict"]["_extra_state"].items():
        assert torch.equal(value, snapshot[key])
        assert torch.equal(
            obs_norm_state(env)["state_dict"]["_extra_state"][key], frozen_stats[key]
        )


def test_evaluation_env_plays_the_frames_in_order_with_frozen_statistics(nao):
    frames, scenes, index = toy_frames(scenes=3, frames_per_scene=5)
    models = toy_models(nao)
    train = make_env(nao, models, frames, scenes, index, num_envs=2, reward_scaling=True, seed=0)
    train.rollout(10, break_when_any_done=False)
    state = obs_norm_state(train)
    env = make_eval_env(nao, models, frames, scenes, index, obs_norm_state=state)
    assert env.batch_size == (1,)
    td = env.rollout(20, break_when_any_done=False)
    assert td["frame_id"][0].tolist() == list(range(15)) + list(range(5))
    assert (td["next", "reward"] <= 1.0).all()  # unscaled Eq. 7
    assert obs_norm_state(env)["state_dict"]["_extra_state"].keys() == (
        state["state_dict"]["_extra_state"].keys()
    )
    plain = make_eval_env(nao, models, frames, scenes, index)  # trained without normalisation
    assert obs_norm_state(plain) is None
    with pytest.raises(ValueError, match="critic='acyclic'"):
        make_env(nao, models, frames, scenes, critic="acyclic", obs_norm_state=state)


def decoded_once(policy, td, t):
    """The unfiltered command of frame ``t`` (what a fresh filter lets through)."""
    smoothing, policy.smoothing = policy.smoothing, None
    try:
        return policy(td["skeleton"][:, t])
    finally:
        policy.smoothing = smoothing


def test_running_statistics_freeze(nao):
    frames, scenes, index = toy_frames()
    env = make_env(
        nao, toy_models(nao), frames, scenes, index, num_envs=2, reward_scaling=True, seed=0
    )
    env.rollout(3, break_when_any_done=False)

    def snapshot():
        s = obs_norm_state(env)["state_dict"]["_extra_state"]
        return {k: v.clone() for k, v in s.items()}, env.transform[-2].stats.var.clone()

    before = snapshot()
    set_frozen(env, True)
    env.rollout(3, break_when_any_done=False)
    after = snapshot()
    assert all(torch.equal(before[0][k], after[0][k]) for k in before[0])
    assert torch.equal(before[1], after[1])
    set_frozen(env, False)
    env.rollout(3, break_when_any_done=False)
    later = snapshot()
    assert any(not torch.equal(later[0][k], after[0][k]) for k in after[0])
    assert not torch.equal(later[1], after[1])


def test_factory_rejects_unknown_variants(nao):
    frames, scenes, _ = toy_frames()
    with pytest.raises(ValueError, match="critic"):
        make_env(nao, toy_models(nao), frames, scenes, critic="asym")
    with pytest.raises(ValueError, match="reward_skeleton"):
        make_env(nao, toy_models(nao), frames, scenes, reward_skeleton="cyclic")


# ------------------------------------------------------------------ with real phase-1 nets
@pytest.fixture(scope="module")
def phase1_run(tmp_path_factory) -> Path:
    """A phase-1 run folder from ``c3po train nao phases=[1] budget=smoke`` on tiny data."""
    from c3po.train.recipe import load_recipe
    from c3po.train.run import train

    frames, scenes, index = toy_frames(scenes=4, frames_per_scene=60)
    arrays = {}
    for part in ("train", "test"):
        arrays.update({
            f"{part}_x": frames.numpy(), f"{part}_scene": np.zeros(len(frames), np.int32),
            f"{part}_class": np.zeros(len(frames), np.int64),
            f"{part}_frame": index.numpy().astype(np.int32),
        })  # fmt: skip
    arrays.update(scenes=np.array(["S001C001P001R001A022"]), classes=np.array(["cheer_up"]))
    arrays["meta"] = np.array(json.dumps({"source": "test"}))
    root = tmp_path_factory.mktemp("phase1")
    np.savez(root / "tiny.npz", **arrays)  # the layout of a prepared dataset
    run_dir = root / "run"
    recipe = load_recipe(
        "nao", ["phases=[1]", "budget=smoke", f"data={root / 'tiny.npz'}", f"run_dir={run_dir}"]
    )
    train(recipe, progress=False, echo=False)
    return run_dir


def test_environment_from_a_phase1_checkpoint(nao, phase1_run):
    from c3po.policies.phase1_models import load_phase1

    models = load_phase1(phase1_run, nao)
    frames, scenes, index = toy_frames()
    env = make_env(nao, models, frames, scenes, index, num_envs=2, seed=0)
    check_env_specs(env)
    td = env.rollout(4, break_when_any_done=False)
    with torch.no_grad():
        z = models.skeleton.latent(td["skeleton"].reshape(-1, 75))
    assert torch.isfinite(td["next", "reward"]).all() and z.shape == (8, 7)
