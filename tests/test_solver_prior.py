"""The solver prior (``phase2.model.prior``): the actor sees a per-frame solver's command and
corrects it. Untrained, it is the solver; the training data, the deployed policy and a saved
run all run the solver the same way; the recipe refuses it where it cannot act."""

from __future__ import annotations

import json

import pytest
import torch
from env_helpers import toy_frames

from c3po.baselines import make_method
from c3po.envs.actor_io import PolicyIO, joint_scale, seen_joints
from c3po.envs.factory import make_inference
from c3po.policies.actor import PriorResidual, make_actor_net, make_policy
from c3po.policies.deployed import PolicyMethod
from c3po.policies.model_config import ModelConfig
from c3po.policies.solver_prior import NoiseSwitchedSolver, prior_method
from c3po.train.phase2_direct import DirectData, solver_commands
from c3po.utils.errors import C3POError


def _prior_policy(nao, models, history: int = 2, prior: str = "auto"):
    cfg = ModelConfig(actor_input="keypoints", action="joints", history=history, prior=prior,
                      hidden_size=32, num_layers=1)  # fmt: skip
    io = PolicyIO.of(cfg)
    net = make_actor_net(io.input_dim(7, nao.n), nao.n, cfg, standardize=True)
    return io, net, make_policy(net, nao.n, cfg)


def _smoke_prior_run(tmp_path, noise_input: bool):
    """(run folder, robot, its deployed policy) of a smoke run of NAO's recipe with the solver
    prior, the noise input on or off."""
    from c3po.policies.deployed import load_policy
    from c3po.robots import load_robot
    from c3po.train.recipe import load_recipe
    from c3po.train.run import train

    run = tmp_path / "run"
    recipe = load_recipe("nao", ["budget=smoke", "phases=[1,2]", "phase2.model.prior=auto",
                                 f"phase2.model.noise_input={str(noise_input).lower()}",
                                 f"run_dir={run}"])  # fmt: skip
    train(recipe, progress=False)
    nao = load_robot("nao")
    return run, nao, load_policy(run, nao)


def test_auto_picks_the_closed_form_where_the_robot_has_one(nao, toy_robot_dir):
    from c3po.robots import load_robot

    assert prior_method("auto", nao).name == "analytic"
    assert prior_method("auto", load_robot(toy_robot_dir)).name == "ik"
    assert prior_method("ik", nao).name == "ik"
    assert prior_method("switched", nao).name == "switched"
    with pytest.raises(C3POError, match="no closed form"):
        prior_method("switched", load_robot(toy_robot_dir))


def test_the_switched_solver_is_the_closed_form_on_clean_streams_and_ik_on_noisy_ones(nao):
    """By the stream's noise estimate: a still stream (its estimate at the floor) gets the
    closed form's commands, one shaking by centimetres a frame the reseeded IK's, and the
    solvers' state carries over calls as each one's own does."""
    from c3po.envs.sensor_noise import SensorNoise

    frames, _, _ = toy_frames(scenes=1, frames_per_scene=40)
    gen = torch.Generator().manual_seed(0)
    shaky = frames + 0.06 * torch.randn(frames.shape, generator=gen)
    switched = prior_method("switched", nao)
    analytic, ik = make_method("analytic", nao), make_method("ik_reseeded", nao)
    for stream, solver in ((frames, analytic), (shaky, ik)):
        switched.reset()
        solver.reset()
        expected = solver(stream)
        got = torch.cat([switched(stream[:25]), switched(stream[25:])])  # two calls
        noise_cm = SensorNoise()(stream).exp()[30:]  # the estimate's window full
        assert bool((noise_cm < 1.5).all() if solver is analytic else (noise_cm > 3).all())
        steady = slice(30, None)
        torch.testing.assert_close(got[steady], expected[steady], atol=1e-5, rtol=0)
    with pytest.raises(ValueError, match="switch_cm"):
        NoiseSwitchedSolver(nao, analytic, ik, switch_cm=0.0)


def test_an_untrained_prior_policy_commands_the_solver(nao, models):
    """Its correction starts at zero: on the joints the arm reward sees, the deployed policy's
    commands are the analytic solver's, frame by frame and batched over time alike."""
    io, net, policy = _prior_policy(nao, models)
    assert isinstance(net, PriorResidual)
    frames = toy_frames()[0][:20]
    method = PolicyMethod(nao, make_inference(models, nao, policy, None, io=io))
    assert method.prior is not None and method.prior.name == "analytic"
    method.reset()
    q = method(frames)
    solver = make_method("analytic", nao)
    expected = solver(frames)
    seen = seen_joints(nao)
    torch.testing.assert_close(q[:, seen], expected[:, seen], atol=1e-5, rtol=0)
    # the held joints stay at rest, as every joint-space actor holds them
    torch.testing.assert_close(q[:, ~seen], nao.rest.float().expand(20, -1)[:, ~seen])


def test_the_prior_leads_each_frame_of_the_actor_input(nao, models):
    """The direct trainer's input: the solver's command in joint units first, then the
    keypoints; history frames repeat that block, newest first."""
    frames, scenes, index = toy_frames()
    io = PolicyIO("keypoints", "joints", history=1, prior="analytic")
    data = DirectData({"skeleton": frames, "scene": scenes, "frame": index}, models, io, "raw",
                      nao)  # fmt: skip
    d = io.frame_dim(7, nao.n)
    assert d == nao.n + 18 and data.static_obs(torch.tensor([0])).shape == (1, 2 * d)
    q = solver_commands("analytic", nao, {"skeleton": frames, "scene": scenes, "frame": index})
    feats = (q - nao.rest.float()) / joint_scale(nao)
    torch.testing.assert_close(data.features[:, : nao.n], feats)
    with pytest.raises(ValueError, match="needs the robot"):
        DirectData({"skeleton": frames, "scene": scenes, "frame": index}, models, io, "raw")


def test_solver_commands_run_per_scene_and_ik_is_cached(nao, tmp_path, monkeypatch):
    """Each scene is solved from a reset in frame order whatever the row order; IK's commands
    are written to the cache and read back."""
    monkeypatch.setenv("C3PO_CACHE", str(tmp_path))
    frames, scenes, index = toy_frames(scenes=3, frames_per_scene=6, shuffle_rows=True)
    got = solver_commands("ik", nao, {"skeleton": frames, "scene": scenes, "frame": index})
    ik = make_method("ik", nao)
    for s in scenes.unique():
        rows = torch.nonzero(scenes == s)[:, 0]
        rows = rows[torch.argsort(index[rows])]
        ik.reset()
        torch.testing.assert_close(got[rows], ik(frames[rows]), atol=1e-6, rtol=0)
    cached = list((tmp_path / "priors").glob("nao-ik-*.pt"))
    assert len(cached) == 1
    torch.save(torch.zeros_like(got), cached[0])  # what is read back is the file's content
    again = solver_commands("ik", nao, {"skeleton": frames, "scene": scenes, "frame": index})
    assert float(again.abs().max()) == 0.0


def test_a_solver_pair_gives_both_commands_and_the_actor_corrects_the_first(nao, models, tmp_path,
                                                                            monkeypatch):  # fmt: skip
    """``analytic+ik``: the pair's command is the closed form's then IK's, each run over the
    stream as it runs alone (the training frames' too, each solver cached as its own); the
    actor reads both blocks in joint units and, untrained, commands the closed form; its
    exported ONNX graph takes both commands and computes what torch computes."""
    from c3po.deploy.export import PRIOR_INPUT, PolicyStep, check_onnx, export_onnx, metadata

    monkeypatch.setenv("C3PO_CACHE", str(tmp_path))
    frames, scenes, index = toy_frames(scenes=2, frames_per_scene=10, shuffle_rows=True)
    pair = prior_method("analytic+ik", nao)
    assert pair.name == "analytic+ik" and pair.sequential  # IK's warm start carries
    stream = frames[torch.argsort(scenes * 100 + index)][:10]
    ik, analytic = make_method("ik", nao), make_method("analytic", nao)
    pair.reset()
    got = torch.cat([pair(stream[:4]), pair(stream[4:])])  # two calls, one stream
    assert got.shape == (10, 2 * nao.n)
    torch.testing.assert_close(got[:, : nao.n], analytic(stream), atol=1e-6, rtol=0)
    torch.testing.assert_close(got[:, nao.n :], ik(stream), atol=1e-6, rtol=0)

    rows = {"skeleton": frames, "scene": scenes, "frame": index}
    both = solver_commands("analytic+ik", nao, rows)
    torch.testing.assert_close(both, torch.cat([solver_commands("analytic", nao, rows),
                                                solver_commands("ik", nao, rows)], -1))  # fmt: skip
    assert [f.name.split("-")[1] for f in (tmp_path / "priors").glob("*.pt")] == ["ik"]

    io = PolicyIO("keypoints", "joints", history=1, prior="analytic+ik")
    assert io.prior_solvers == ("analytic", "ik") and io.frame_dim(7, nao.n) == 2 * nao.n + 18
    data = DirectData(rows, models, io, "raw", nao)
    scale, rest = joint_scale(nao), nao.rest.float()
    torch.testing.assert_close(data.features[:, : 2 * nao.n],
                               torch.cat([(both[:, : nao.n] - rest) / scale,
                                          (both[:, nao.n :] - rest) / scale], -1))  # fmt: skip

    io, net, policy = _prior_policy(nao, models, prior="analytic+ik")
    inference = make_inference(models, nao, policy, None, io=io)
    method = PolicyMethod(nao, inference)
    method.reset()
    seen = seen_joints(nao)
    torch.testing.assert_close(method(stream)[:, seen], analytic(stream)[:, seen], atol=1e-5,
                               rtol=0)  # fmt: skip
    step = PolicyStep.from_policy(inference).eval()
    assert step.input_names[-1] == PRIOR_INPUT
    assert json.loads(metadata(step, nao, 17)["shapes"])[PRIOR_INPUT] == ["batch", 2 * nao.n]
    with torch.no_grad():  # a correction that reads IK's block, so the graph must carry it
        base = net.net[-1] if hasattr(net, "net") else net[-1]
        base.weight.normal_(0.0, 0.1)
    assert check_onnx(step, export_onnx(step, tmp_path / "pair.onnx", nao)) < 1e-4


def test_the_recipe_refuses_a_prior_it_cannot_act_on():
    from c3po.train.recipe import load_recipe

    with pytest.raises(C3POError, match="phase2.model.prior"):
        load_recipe("nao", ["phase2.model.prior=auto", "phase2.algorithm=ppo"])
    with pytest.raises(C3POError, match="phase2.model.prior"):
        load_recipe("nao-paper", ["phase2.model.prior=ik"])
    with pytest.raises(ValueError, match="prior"):
        PolicyIO("z_skel", "latent", prior="analytic")


def test_a_prior_run_trains_saves_and_deploys_the_same_policy(tmp_path):
    """A smoke run with the prior: the saved policy reloads with its solver, its commands are
    no longer the solver's (the correction trained), and its ONNX file takes the solver's
    command as an input and computes what torch computes."""
    from c3po.deploy.export import PRIOR_INPUT, check_onnx, export_onnx, load_step

    run, nao, method = _smoke_prior_run(tmp_path, noise_input=False)
    assert method.prior is not None and method.prior.name == "analytic"
    frames = toy_frames()[0][:30]
    q = method(frames)
    solver = make_method("analytic", nao)(frames)
    seen = seen_joints(nao)
    assert float((q - solver)[:, seen].abs().max()) > 1e-3
    assert json.loads((run / "summary.json").read_text())["phases"]["2"]["algorithm"] == "direct"
    step = load_step(run, nao)
    assert step.input_names[-1] == PRIOR_INPUT
    assert check_onnx(step, export_onnx(step, tmp_path / "p.onnx", nao)) < 1e-4


def test_a_bounded_correction_stays_within_its_bound():
    """``prior_bound``: the correction is ``b * tanh(c / b)``: under the bound however large the
    network's output, the network's own correction where it is small, and the solver's command
    passes through unchanged."""
    net = torch.nn.Sequential(torch.nn.Linear(6, 3))
    with torch.no_grad():
        net[0].weight.zero_()
        net[0].bias.copy_(torch.tensor([50.0, -50.0, 0.01]))
    bounded, free = PriorResidual(net, 3, bound=0.25), PriorResidual(net, 3)
    x = torch.randn(4, 6)
    correction = bounded(x) - x[:, :3]
    assert correction[:, 0].max() <= 0.25 and correction[:, 0].min() > 0.2499
    assert correction[:, 1].min() >= -0.25
    torch.testing.assert_close(correction[:, 2], torch.full((4,), 0.01), atol=1e-5, rtol=0)
    torch.testing.assert_close(free(x) - x[:, :3], net(x))
    cfg = ModelConfig(actor_input="keypoints", action="joints", prior="auto", prior_bound=0.1,
                      hidden_size=8, num_layers=1)  # fmt: skip
    assert make_actor_net(12, 3, cfg).bound == 0.1


def test_the_stream_noise_ends_each_frame_of_the_actor_input(nao, models):
    """``noise_input``: the direct trainer's frames end with each scene's causal noise estimate
    (c3po.envs.sensor_noise), after the solver's command and the keypoints; the recipe refuses
    it where nothing computes it (PPO's environment, the paper's latent input)."""
    from c3po.envs.sensor_noise import scene_noise
    from c3po.train.recipe import load_recipe

    frames, scenes, index = toy_frames(scenes=3, frames_per_scene=12, shuffle_rows=True)
    io = PolicyIO("keypoints", "joints", history=1, prior="analytic", noise_input=True)
    data = DirectData({"skeleton": frames, "scene": scenes, "frame": index}, models, io, "raw",
                      nao)  # fmt: skip
    assert io.frame_dim(7, nao.n) == nao.n + 18 + 1
    torch.testing.assert_close(data.features[:, -1:], scene_noise(frames, scenes, index))
    with pytest.raises(C3POError, match="phase2.model.noise_input"):
        load_recipe("nao", ["phase2.algorithm=ppo", "phase2.model.prior=none",
                            "phase2.model.noise_input=true"])  # fmt: skip
    with pytest.raises(C3POError, match="phase2.model.noise_input"):
        load_recipe("nao-paper", ["phase2.model.noise_input=true"])
    with pytest.raises(ValueError, match="noise_input"):
        PolicyIO("z_skel", "latent", noise_input=True)
    assert PolicyIO("keypoints", "joints", noise_input=True).frame_dim(7, nao.n) == 18 + 1


def test_a_noise_input_run_deploys_the_estimate_it_trained_on(tmp_path):
    """A smoke run with ``noise_input``: the deployed policy computes the estimate itself, frame
    by frame as in one call; the same motion with a Kinect's jitter reads noisier and gets
    other commands; the ONNX file takes ``sensor_noise`` as its last input and computes what
    torch computes."""
    from c3po.deploy.export import NOISE_INPUT, check_onnx, export_onnx, load_step

    run, nao, method = _smoke_prior_run(tmp_path, noise_input=True)
    assert method.io.noise_input and method.noise is not None
    frames = toy_frames()[0][:40]
    method.reset()
    whole = method(frames)
    method.reset()
    parts = torch.cat([method(frames[t : t + 8]) for t in range(0, 40, 8)])
    torch.testing.assert_close(parts, whole)
    jitter = 0.03 * torch.randn(frames.shape, generator=torch.Generator().manual_seed(0))
    method.reset()
    quiet = method.inputs(frames)
    method.reset()
    shaky = method.inputs(frames + jitter)
    assert float(shaky["noise"][10:].min()) > float(quiet["noise"][10:].max())
    commands = []
    for noise in (quiet["noise"], shaky["noise"]):  # the same frames, told another noise
        method.inference.reset()
        commands.append(method.inference.sequence(frames, prior=quiet["prior"], noise=noise))
    assert float((commands[0] - commands[1]).abs().max()) > 1e-6
    from c3po.policies.actor import actor_from_state
    from c3po.policies.checkpoint import load_checkpoint

    _, net = actor_from_state(load_checkpoint(run / "phase2.pt", kind="phase2").state)
    assert net.filter is not None and net.filter.noise  # the recipe's default filtered prior
    with torch.no_grad():
        gains = net.filter.gain(torch.zeros(1, net.filter.frame_dim * 3))
    assert float(gains.abs().max()) > 1e-4  # trained away from the solver's command
    step = load_step(run, nao)
    assert step.input_names[-1] == NOISE_INPUT
    assert check_onnx(step, export_onnx(step, tmp_path / "p.onnx", nao)) < 1e-4


def test_the_direct_actor_can_be_scored_against_the_clean_skeleton(nao, models):
    """``phase2.env.reward_skeleton=clean``: the targets are the clean skeleton's keypoints the
    training split holds beside the sensor's; without one it is a one-line error; PPO's
    environment does not take it."""
    from c3po.objectives import arm_keypoints
    from c3po.train.recipe import load_recipe

    frames, scenes, index = toy_frames()
    clean = frames + 0.05
    io = PolicyIO("keypoints", "joints", history=1)
    given = {"skeleton": frames, "scene": scenes, "frame": index}
    data = DirectData({**given, "clean": clean}, models, io, "clean", nao)
    torch.testing.assert_close(data.target, arm_keypoints(clean))
    torch.testing.assert_close(DirectData(given, models, io, "raw", nao).target,
                               arm_keypoints(frames))  # fmt: skip
    with pytest.raises(C3POError, match="no clean skeleton"):
        DirectData(given, models, io, "clean", nao)
    with pytest.raises(C3POError, match="phase2.env.reward_skeleton"):
        load_recipe("nao", ["phase2.algorithm=ppo", "phase2.model.prior=none",
                            "phase2.model.noise_input=false",
                            "phase2.env.reward_skeleton=clean"])  # fmt: skip


def _filter_actor(frame_dim: int, n: int = 3, history: int = 2, correction: bool = True,
                  gate: float = 0.0, familiar: int = 0):  # fmt: skip
    cfg = ModelConfig(actor_input="keypoints", action="joints", prior="auto", history=history,
                      noise_input=True, prior_filter=True, prior_correction=correction,
                      prior_gate=gate, prior_familiar=familiar, hidden_size=8,
                      num_layers=1)  # fmt: skip
    return make_actor_net(frame_dim * (history + 1), n, cfg)


def test_the_prior_filter_leads_or_smooths_the_solver_by_the_noise_estimate():
    """``prior_filter``: untrained, the actor commands the solver; the output is this frame's
    command plus per-joint gains times the differences of consecutive frames' commands, the
    gains a function of the noise estimate that ends this frame's block and of nothing else."""
    from c3po.policies.actor import PriorFilter

    d, n = 7, 3
    actor = _filter_actor(d, n, correction=False)
    assert isinstance(actor.filter, PriorFilter) and actor.filter.frame_dim == d
    x = torch.randn(5, 3 * d)
    torch.testing.assert_close(actor(x), x[:, :n])  # gains start at zero
    last = actor.filter.gains[-1]
    with torch.no_grad():
        last.bias.copy_(torch.tensor([0.5, 0.0, -0.3, 0.0, 0.2, 0.0]))  # tap 1 | tap 2, per joint
    p0, p1, p2 = x[:, :n], x[:, d : d + n], x[:, 2 * d : 2 * d + n]
    lead = (
        p0 + torch.tensor([0.5, 0.0, -0.3]) * (p0 - p1) + torch.tensor([0.0, 0.2, 0.0]) * (p1 - p2)
    )
    torch.testing.assert_close(actor(x), lead)
    with torch.no_grad():
        last.weight.fill_(0.1)
    other = x.clone()
    other[:, n : d - 1] += 1.0  # keypoints (not the solver's, not the noise) change nothing
    other[:, d + n :] += 1.0  # nor do the older frames' other inputs
    other[:, d : d + n], other[:, 2 * d : 2 * d + n] = p1, p2
    torch.testing.assert_close(actor.filter(other), actor.filter(x))
    noisier = x.clone()
    noisier[:, d - 1] += 2.0
    with torch.no_grad():
        moved = actor.filter.gain(noisier) - actor.filter.gain(x)
    assert float(moved.abs().max()) > 1e-4


def test_the_prior_filter_keeps_its_gains_when_phase_3_widens_the_frames():
    """Phase 3 widens each frame's block (new inputs before the noise estimate): the rewrapped
    actor filters the same solver commands with the same gains, read at the new places."""
    d, wide, n = 7, 10, 3
    actor = _filter_actor(d, n)
    with torch.no_grad():
        actor.filter.gains[-1].bias.normal_()
        actor.filter.gains[-1].weight.normal_()
    x = torch.randn(4, 3, d)
    new = torch.cat([x[..., :-1], torch.randn(4, 3, wide - d), x[..., -1:]], -1)
    rewrapped = actor.rewrap(actor.net, wide)
    assert rewrapped.filter.frame_dim == wide and rewrapped.correction
    torch.testing.assert_close(rewrapped.filter(new.flatten(1)), actor.filter(x.flatten(1)))


def test_the_recipe_refuses_a_prior_filter_it_cannot_apply():
    from c3po.train.recipe import load_recipe

    with pytest.raises(C3POError, match="phase2.model.prior_filter.*history"):
        load_recipe("nao", ["phase2.model.prior_filter=true", "phase2.model.history=0"])
    with pytest.raises(C3POError, match="phase2.model.prior_filter.*history"):
        load_recipe("c3po", ["phase2.model.history=0"])  # an IK prior, filtered
    load_recipe("nao", ["phase2.model.prior=none", "phase2.model.history=0"])
    # without a prior there is nothing to filter: the option is inert, as prior_bound is
    cfg = ModelConfig(actor_input="keypoints", action="joints", history=2, prior_filter=True,
                      hidden_size=8, num_layers=1)  # fmt: skip
    assert isinstance(make_actor_net(54, 3, cfg), torch.nn.Sequential)


def test_the_prior_gate_applies_the_correction_on_noisy_streams_only():
    """``prior_gate``: below the gate's noise level the actor is the filtered solver (the
    correction's share 0), from twice it on the ungated actor, in between a share linear in the
    log of the noise; phase 3's widening keeps the gate, read at the new place."""
    import math

    d, n, gate = 7, 3, 1.5
    gated, free = _filter_actor(d, n, gate=gate), _filter_actor(d, n)
    with torch.no_grad():
        for m in (gated.net[-1], gated.filter.gains[-1]):
            m.weight.normal_()
            m.bias.normal_()
    free.load_state_dict(gated.state_dict())
    x = torch.randn(6, 3 * d)

    def plain(y: torch.Tensor) -> torch.Tensor:  # the filtered solver alone
        return y[:, :n] + gated.filter(y)

    def at(cm: float) -> torch.Tensor:
        y = x.clone()
        y[:, d - 1] = math.log(cm)
        return y

    torch.testing.assert_close(gated(at(0.4)), plain(at(0.4)))  # a mocap file: the solver led
    assert float((gated(at(0.4)) - free(at(0.4))).abs().max().detach()) > 1e-3
    torch.testing.assert_close(gated(at(5.0)), free(at(5.0)))  # a Kinect: all of it
    half = at(gate * math.sqrt(2.0))
    torch.testing.assert_close(gated(half), 0.5 * (plain(half) + free(half)))
    # phase 3 puts new inputs before the noise estimate: the gate reads it at its new place
    wide = 10
    rewrapped = gated.rewrap(torch.nn.Sequential(torch.nn.Linear(3 * wide, n)), wide)
    assert rewrapped.gate == gate and rewrapped.frame_dim == wide
    y = at(0.4).unflatten(-1, (3, d))
    y = torch.cat([y[..., :-1], torch.randn(6, 3, wide - d), y[..., -1:]], -1).flatten(1)
    torch.testing.assert_close(rewrapped.share(y), torch.zeros(6, 1))


def test_the_prior_gate_is_inert_without_the_noise_input():
    """The gate reads the noise estimate: without ``noise_input`` the correction applies always
    (as ``prior_filter`` is inert without a prior); a negative gate is refused."""
    from omegaconf import OmegaConf

    from c3po.train.recipe import load_recipe

    cfg = load_recipe("nao", ["phase2.model.noise_input=false"]).phase2.model
    assert cfg.prior_gate > 0  # the default recipe's
    actor = make_actor_net(3 * 7, 3, ModelConfig(**OmegaConf.to_container(cfg)))
    assert isinstance(actor, PriorResidual) and actor.gate == 0.0
    with pytest.raises(C3POError, match="phase2.model.prior_gate"):
        load_recipe("nao", ["phase2.model.prior_gate=-1"])
    assert load_recipe("nao", ["phase2.model.prior_gate=2"]).phase2.model.prior_gate == 2.0


def test_prior_replace_switches_between_a_free_actor_and_the_filtered_solver():
    """``prior_replace``: the network's output is the command where the gate opens (a free
    actor on a noisy stream, starting away from the solver: its last layer is not zeroed) and
    the filtered solver on a clean one."""
    import math

    d, n = 7, 3
    cfg = ModelConfig(actor_input="keypoints", action="joints", prior="ik", history=2,
                      noise_input=True, prior_filter=True, prior_gate=1.5, prior_replace=True,
                      hidden_size=8, num_layers=1)  # fmt: skip
    actor = make_actor_net(3 * d, n, cfg)
    assert actor.replace and float(actor.net[-1].weight.abs().sum()) > 0
    x = torch.randn(6, 3 * d)
    with torch.no_grad():
        x[:, d - 1] = math.log(0.4)
        torch.testing.assert_close(actor(x), x[:, :n] + actor.filter(x))
        x[:, d - 1] = math.log(5.0)
        blind = x.clone()
        for j in range(3):  # the network does not see the solver's commands
            blind[:, j * d : j * d + n] = 0.0
        torch.testing.assert_close(actor(x), actor.net(blind))
        x[:, :n] += 1.0
        torch.testing.assert_close(actor(x), actor.net(blind))
        assert actor.rewrap(actor.net, d).replace


def test_pose_familiarity_is_one_on_training_poses_and_zero_far_from_them():
    """``PoseFamiliarity``: k-means prototypes of the training commands; the familiarity is 1
    up to the training frames' 90th-percentile distance, 0 from the 99th, linear between;
    unfitted it holds every pose familiar; its state reloads into an empty one."""
    from c3po.policies.familiarity import PoseFamiliarity

    gen = torch.Generator().manual_seed(0)
    train = torch.randn(4000, 5, generator=gen) * 0.3 + torch.tensor([1.0, 0, 0, 0, 0])
    fam = PoseFamiliarity.empty(5, 64)
    torch.testing.assert_close(fam(torch.full((3, 5), 9.0)), torch.ones(3, 1))
    fam.fit(train, seed=0)
    lo, hi = (float(b) for b in fam.bounds)
    assert 0 < lo < hi
    share = fam(train)
    assert float((share == 1).float().mean()) == pytest.approx(0.90, abs=0.02)
    assert float((share == 0).float().mean()) == pytest.approx(0.01, abs=0.01)
    assert float(fam(torch.full((1, 5), 5.0))) == 0.0  # far off every training pose
    again = PoseFamiliarity.empty(5, 64)
    again.load_state_dict(fam.state_dict())
    torch.testing.assert_close(again(train[:50]), share[:50])
    twice = PoseFamiliarity.empty(5, 64).fit(train, seed=0)  # deterministic
    torch.testing.assert_close(twice.centers, fam.centers)


def test_the_correction_acts_on_familiar_poses_only():
    """``prior_familiar``: on a noisy stream the correction's share is the familiarity of the
    solver's command: the gated actor on a training pose, the filtered solver far from every
    one; the recipe refuses it with ``prior_replace``, and phase 3's widening keeps it."""
    import math

    from c3po.train.recipe import load_recipe

    d, n = 7, 3
    actor = _filter_actor(d, n, gate=1.5, familiar=16)
    assert actor.familiar is not None and actor.familiar.k == 16
    with torch.no_grad():
        for m in (actor.net[-1], actor.filter.gains[-1]):
            m.weight.normal_()
            m.bias.normal_()
    gen = torch.Generator().manual_seed(0)
    actor.familiar.fit(torch.randn(500, n, generator=gen) * 0.1)
    x = torch.randn(2, 3 * d, generator=gen) * 0.1
    x[:, d - 1] = math.log(5.0)  # a Kinect: the gate open
    with torch.no_grad():
        x[0, :n] = actor.familiar.centers[0]  # a prototype: familiar
        x[1, :n] = 4.0
        out = actor(x)
        torch.testing.assert_close(out[0], x[0, :n] + actor.filter(x)[0] + actor.net(x)[0])
        torch.testing.assert_close(out[1], x[1, :n] + actor.filter(x)[1])
    assert actor.rewrap(actor.net, d).familiar is actor.familiar
    with pytest.raises(C3POError, match="phase2.model.prior_familiar"):
        load_recipe("c3po", ["phase2.model.prior_familiar=64"])
    assert load_recipe("nao").phase2.model.prior_familiar > 0  # the default recipe's


def test_a_prior_run_fits_its_familiar_poses_and_deploys_them(tmp_path):
    """Phase 2 fits the prototypes on the training frames' solver commands; the saved policy
    reloads them fitted, and the ONNX file computes what torch computes."""
    from c3po.deploy.export import check_onnx, export_onnx, load_step

    run, nao, method = _smoke_prior_run(tmp_path, noise_input=True)
    actors = [m for m in method.inference.modules() if isinstance(m, PriorResidual)]
    assert actors and actors[0].familiar is not None and bool(actors[0].familiar.fitted)
    lo, hi = (float(b) for b in actors[0].familiar.bounds)
    assert 0 < lo < hi
    step = load_step(run, nao)
    assert check_onnx(step, export_onnx(step, tmp_path / "p.onnx", nao)) < 1e-4
