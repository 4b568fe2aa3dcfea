"""The actor options: input (keypoints, history, closed loop), action spaces, servo model, and
the inference path that must reproduce the environment for each of them."""

from __future__ import annotations

import pytest
import torch
from env_helpers import toy_frames
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
from torch import nn
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor

from c3po.envs import LatentActionDecoding, make_env, make_inference, obs_norm_state
from c3po.envs.actor_io import (
    ACTOR_OBS_KEY,
    RESIDUAL_GAIN,
    JointActionDecoding,
    PolicyIO,
    ResidualActionDecoding,
    joint_scale,
    make_action_decoding,
    seen_joints,
)
from c3po.envs.servo_model import ServoModel
from c3po.objectives.reward import arm_keypoints
from c3po.train.phase2_direct import history_rows, window_starts


def _env(nao, models, io, num_envs=3, **kw):
    frames, scenes, index = toy_frames()
    kw = {"sim": "kinematic", "shuffle": False, "seed": 0, **kw}
    return make_env(nao, models, frames, scenes, index, num_envs=num_envs, io=io, **kw)


def _step(env, action):
    """One step from a fresh reset."""
    return env.step(env.reset().set("action", action))["next"]


def _kp(skeleton):
    return arm_keypoints(skeleton).reshape(*skeleton.shape[:-2], 18)


def test_policy_io_sizes_keys_and_validation():
    paper = PolicyIO()
    assert paper.paper and paper.key == "z_skel"
    assert paper.input_dim(7, 14) == 7 and paper.action_dim(7, 14) == 7
    io = PolicyIO("keypoints", "residual", history=2, closed_loop=True)
    assert not io.paper and io.key == ACTOR_OBS_KEY
    assert io.input_dim(7, 14) == 18 * 3 + 14 and io.action_dim(7, 14) == 7 + 14
    assert PolicyIO("z_skel", "joints", history=1).input_dim(7, 14) == 14
    assert PolicyIO.of({"actor_input": "keypoints", "critic": "cyclic"}).actor_input == "keypoints"
    with pytest.raises(ValueError, match="actor_input"):
        PolicyIO("pixels")
    with pytest.raises(ValueError, match="action"):
        PolicyIO(action="torques")
    with pytest.raises(ValueError, match="history"):
        PolicyIO(history=-1)


def test_keypoint_input_with_history_and_q_at_reset_and_step(nao, models):
    io = PolicyIO("keypoints", "latent", history=2, closed_loop=True)
    env = _env(nao, models, io, normalize_obs=False)
    check_env_specs(env)
    assert env.observation_spec[ACTOR_OBS_KEY].shape == (3, 18 * 3 + nao.n)
    scale, rest = joint_scale(nao), nao.rest
    td = env.rollout(3, lambda td: td.set("action", torch.zeros(3, 7)), break_when_any_done=False)
    k = [_kp(td["skeleton"][:, 0])] + [_kp(td["next", "skeleton"][:, t]) for t in range(3)]
    q = [td["q"][:, 0]] + [td["next", "q"][:, t] for t in range(3)]
    q = [(x - rest) / scale for x in q]
    # at reset the history is the first frame; then the newest first
    torch.testing.assert_close(td[ACTOR_OBS_KEY][:, 0], torch.cat([k[0], k[0], k[0], q[0]], -1))
    torch.testing.assert_close(
        td["next", ACTOR_OBS_KEY][:, 0], torch.cat([k[1], k[0], k[0], q[1]], -1)
    )
    torch.testing.assert_close(
        td["next", ACTOR_OBS_KEY][:, 2], torch.cat([k[3], k[2], k[1], q[3]], -1)
    )
    # a partial reset refills only the masked rows' history with their new first frame
    mask = torch.tensor([[True], [False], [False]])
    last = td["next"][:, 2].exclude("reward")  # as a collector does: the current observation
    again = env.reset(last.set("_reset", mask))
    k = _kp(again["skeleton"])
    torch.testing.assert_close(again[ACTOR_OBS_KEY][0, 18:36], k[0])
    torch.testing.assert_close(again[ACTOR_OBS_KEY][1:], td["next", ACTOR_OBS_KEY][1:, 2])


def test_filtered_keypoint_input_reads_the_reconstruction(nao, models):
    env = _env(nao, models, PolicyIO("filtered_keypoints"), normalize_obs=False)
    reset = env.reset()
    torch.testing.assert_close(reset[ACTOR_OBS_KEY], _kp(reset["skeleton_filtered"]))
    assert not torch.allclose(reset[ACTOR_OBS_KEY], _kp(reset["skeleton"]))


def _toy_actor(key: str, in_dim: int, out_dim: int) -> ProbabilisticActor:
    """A small Gaussian actor reading ``key`` (one 32-unit layer; seed the RNG first)."""
    net = nn.Sequential(MLP(in_features=in_dim, out_features=out_dim, num_cells=[32]),
                        AddStateIndependentNormalScale(out_dim))  # fmt: skip
    return ProbabilisticActor(
        TensorDictModule(net, in_keys=[key], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"], distribution_class=IndependentNormal,
    )  # fmt: skip


def test_joint_action_at_reset_and_step(nao, models):
    env = _env(nao, models, PolicyIO(action="joints", hold_unseen=False))
    check_env_specs(env)
    assert env.action_spec.shape == (3, nao.n)
    action = torch.zeros(3, nao.n)
    action[1, 0] = 0.5
    action[2] = 10.0  # far past every limit: clamped
    nxt = _step(env, action)
    expected = nao.rest.expand(3, -1).clone()
    expected[1, 0] += 0.5 * joint_scale(nao)[0]
    expected[2] = nao.limits[:, 1]
    torch.testing.assert_close(nxt["q"], nao.clamp(expected))  # kinematic: reached = command
    dec = JointActionDecoding(nao)
    a = torch.zeros(nao.n, requires_grad=True)
    dec.joints(a).sum().backward()  # differentiable (the direct-gradient actor trains through it)
    torch.testing.assert_close(a.grad, joint_scale(nao))


def test_joints_no_arm_keypoint_moves_are_held_at_rest(nao, models):
    seen = seen_joints(nao)
    held = [n for n, s in zip(nao.joint_names, seen.tolist(), strict=True) if not s]
    assert held == ["HeadYaw", "HeadPitch", "LWristYaw", "LHand", "RWristYaw", "RHand"]
    a = torch.full((2, nao.n), 0.7)
    free = JointActionDecoding(nao).joints(a)
    gated = make_action_decoding(PolicyIO(action="joints"), models, nao).joints(a)
    torch.testing.assert_close(gated[:, seen], free[:, seen])
    torch.testing.assert_close(gated[:, ~seen], nao.rest[~seen].float().expand(2, -1))
    assert not torch.allclose(free[:, ~seen], gated[:, ~seen])
    # the arm reward cannot tell them apart: holding loses nothing in phase 2
    torch.testing.assert_close(nao.keypoints(gated), nao.keypoints(free), atol=1e-5, rtol=0)
    res = make_action_decoding(PolicyIO(action="residual"), models, nao)
    z = torch.zeros(2, 7)
    corr = res.joints(torch.cat([z, a], -1)) - res.joints(torch.cat([z, 0 * a], -1))
    assert corr[:, ~seen].abs().max() == 0 and corr[:, seen].abs().max() > 0


def test_residual_action_is_the_latent_posture_plus_a_correction(nao, models):
    latent = LatentActionDecoding(
        models.robot, models.robot_latent_mean, models.robot_latent_std, nao
    )
    res = ResidualActionDecoding(
        models.robot, models.robot_latent_mean, models.robot_latent_std, nao
    )
    assert res.action_dim == 7 + nao.n
    z = torch.randn(4, 7, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(
        res.decode(torch.cat([z, torch.zeros(4, nao.n)], -1)), latent.decode(z)
    )
    corr = torch.zeros(4, nao.n)
    corr[:, nao.joint_names.index("LShoulderPitch")] = 0.2
    got = res.decode(torch.cat([z, corr], -1))
    want = nao.clamp(latent.decode(z) + RESIDUAL_GAIN * joint_scale(nao) * corr)
    torch.testing.assert_close(got, want)
    env = _env(nao, models, PolicyIO(action="residual"))
    check_env_specs(env)
    nxt = _step(env, torch.cat([z[:3], corr[:3]], -1))
    torch.testing.assert_close(nxt["q"], want[:3])


@pytest.mark.parametrize(
    "io",
    [
        PolicyIO("keypoints", "joints", history=2),
        PolicyIO("filtered_keypoints", "residual", history=1, closed_loop=True),
    ],
    ids=["keypoints-joints-h2", "filtered-residual-h1-closed"],
)
def test_inference_takes_the_path_of_the_environment(nao, models, io):
    """Frame by frame, with the measured q fed back, the deployed map commands what the
    environment's chain commanded."""
    train = _env(nao, models, io, num_envs=4, sim="servo", shuffle=True)
    train.rollout(20, break_when_any_done=False)
    state = obs_norm_state(train)
    assert io.key in state["keys"]
    env = _env(nao, models, io, num_envs=2, sim="servo", obs_norm_state=state, frozen=True)
    torch.manual_seed(0)
    in_dim = env.observation_spec[io.key].shape[-1]
    out_dim = env.action_spec.shape[-1]
    actor = _toy_actor(io.key, in_dim, out_dim)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(6, actor, break_when_any_done=False)
    policy = make_inference(models, nao, actor, state, io=io)
    decode = env.transform[-1].decode
    for t in range(6):
        q = td["q"][:, t] if io.closed_loop else None
        torch.testing.assert_close(
            policy(td["skeleton"][:, t], q), decode(td["action"][:, t]), atol=1e-6, rtol=0
        )
    policy.reset()  # the history starts again from the next frame
    first = policy(td["skeleton"][:, 3], td["q"][:, 3] if io.closed_loop else None)
    policy.reset()
    assert torch.equal(
        first, policy(td["skeleton"][:, 3], td["q"][:, 3] if io.closed_loop else None)
    )
    if io.closed_loop:
        with pytest.raises(ValueError, match="measured joint state"):
            policy(td["skeleton"][:, 0])


def test_servo_model_follows_the_simulator(nao):
    """The differentiable servo model stays within a few mrad of the MuJoCo servo."""
    g = torch.Generator().manual_seed(0)
    commands = nao.clamp(nao.rest + 0.06 * torch.randn(60, nao.n, generator=g).cumsum(0))
    sim = nao.simulator(1, "servo", 0)
    sim.reset(q=commands[:1])
    model = ServoModel(nao)
    q, errors, steps = commands[:1].clone(), [], []
    for t in range(len(commands)):
        reached = sim.step(commands[t : t + 1])
        new = model(q, commands[t : t + 1])
        steps.append((new - q).abs().mean())
        q = new
        errors.append((reached - q).abs().mean())
    assert torch.stack(errors).mean() < 0.01 < torch.stack(steps).mean()
    # rate limit: a far target moves each joint at most v * dt
    far = model(nao.rest[None], nao.limits[:, 1][None])
    assert ((far - nao.rest).abs() <= nao.velocity_limits * 0.05 + 1e-6).all()
    cmd = torch.zeros(1, nao.n, requires_grad=True)
    model(nao.rest[None], nao.rest[None] + cmd).sum().backward()
    torch.testing.assert_close(cmd.grad, torch.full((1, nao.n), nao.spec.servo.response))


def test_history_rows_and_windows_stay_inside_scenes():
    scene = torch.tensor([5, 5, 7, 5, 7, 7])
    frame = torch.tensor([1, 0, 0, 2, 1, 2])
    rows = history_rows(scene, frame, 2)
    # row 3 is scene 5 frame 2: then frame 1 (row 0), frame 0 (row 1)
    assert rows[3].tolist() == [3, 0, 1]
    assert rows[1].tolist() == [1, 1, 1]  # a scene's first frame repeats
    assert rows[4].tolist() == [4, 2, 2]
    order, starts = window_starts(scene, frame, 3)
    assert order.tolist() == [1, 0, 3, 2, 4, 5]
    assert starts.tolist() == [0, 3]  # the two whole scenes, nothing across the boundary


def test_direct_windows_score_the_servo_model_poses(nao, models):
    """One window step of the direct-gradient actor: its commands played through the servo
    model from rest at the first command, each reached pose scored against its frame."""
    from c3po.objectives import phase2_reward
    from c3po.policies.actor import make_actor_net
    from c3po.policies.model_config import ModelConfig
    from c3po.train.phase2_direct import DirectData, _window_step

    frames, scenes, index = toy_frames()
    io = PolicyIO("keypoints", "joints", history=1)
    data = DirectData({"skeleton": frames, "scene": scenes, "frame": index}, models, io, "raw")
    torch.manual_seed(0)
    net = make_actor_net(36, nao.n, ModelConfig(hidden_size=16, num_layers=1))
    decoding = JointActionDecoding(nao)
    order, starts = window_starts(scenes, index, 5)
    batch = (order, starts[:3])
    reward = _window_step(net, decoding, nao, data, batch, 0, 5)
    assert reward.shape == (3, 5)
    servo = ServoModel(nao)
    for b, start in enumerate(starts[:3].tolist()):
        rows = order[start : start + 5]
        commands = decoding.joints(net(data.static_obs(rows)))
        q, expected = commands[0], []
        for t in range(5):
            q = servo(q, commands[t])
            expected.append(phase2_reward(data.target[rows[t]], nao.keypoints(q)))
        torch.testing.assert_close(reward[b], torch.stack(expected), rtol=1e-5, atol=1e-6)
    reward.sum().backward()  # gradients reach the actor through the servo model
    assert net[0].weight.grad.abs().sum() > 0


def test_a_history_policy_batches_a_sequence_as_it_runs_frame_by_frame(nao, models):
    """:meth:`RetargetPolicy.sequence` (one batched call per sequence, what the evaluation's
    PolicyMethod uses) gives the frame-by-frame commands, with the history carried from one
    call to the next and forgotten at reset."""
    from c3po.policies.deployed import PolicyMethod

    io = PolicyIO("keypoints", "joints", history=2)
    torch.manual_seed(0)
    in_dim, out_dim = io.input_dim(7, nao.n), nao.n
    actor = _toy_actor(io.key, in_dim, out_dim)
    policy = make_inference(models, nao, actor, None, io=io)
    skeletons = toy_frames()[0][:9]
    one_by_one = torch.cat([policy(skeletons[t : t + 1]) for t in range(9)])
    policy.reset()
    assert policy.batches_time
    torch.testing.assert_close(policy.sequence(skeletons), one_by_one, atol=1e-6, rtol=0)
    policy.reset()
    split = torch.cat([policy.sequence(skeletons[:4]), policy.sequence(skeletons[4:])])
    torch.testing.assert_close(split, one_by_one, atol=1e-6, rtol=0)
    method = PolicyMethod(nao, policy)
    assert not method.sequential  # batched over time, so timed as a batched method
    method.reset()
    torch.testing.assert_close(method(skeletons), one_by_one, atol=1e-6, rtol=0)
