"""Servo domain randomisation of the direct-gradient actor (``phase2.direct.servo_randomization``):
the differentiable servo model with a perturbation per row, against the MuJoCo simulator with
the same :class:`~c3po.robots.sim.ServoPerturbation`, the recipe option, and a seeded training."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch
from env_helpers import toy_frames, toy_models

from c3po.envs.servo_model import PerturbedServo, ServoModel, scaled_response
from c3po.robots.sim import ServoPerturbation
from c3po.train import phase1
from c3po.train.recipe import load_recipe, phase_config, result_settings, to_dict
from c3po.utils.errors import C3POError

OPTION = "phase2.direct.servo_randomization"


def _walk(robot, steps: int = 60, amplitude: float = 0.06) -> torch.Tensor:
    """A random walk of joint commands inside the limits (the servo-model test's at 0.06)."""
    g = torch.Generator().manual_seed(0)
    noise = amplitude * torch.randn(steps, robot.n, generator=g)
    return robot.clamp(robot.rest + noise.cumsum(0))


def _play(servo: PerturbedServo, commands: torch.Tensor) -> torch.Tensor:
    """``commands [T, B, n]`` -> the states ``[T, B, n]`` after each."""
    return torch.stack([servo.step(c) for c in commands])


def _rows(count, velocity=1.0, gain=1.0, latency=0):
    return (torch.full((count,), float(velocity)), torch.full((count,), float(gain)),
            torch.full((count,), int(latency)))  # fmt: skip


def test_nominal_scales_give_the_plain_model(nao):
    commands = _walk(nao)
    model = ServoModel(nao)
    q, plain = commands[0], []
    for c in commands:
        q = model(q, c)
        plain.append(q)
    perturbed = _play(PerturbedServo(model, commands[:1], *_rows(1)), commands[:, None])
    torch.testing.assert_close(perturbed[:, 0], torch.stack(plain))
    assert scaled_response(2 / 3, 1.0) == pytest.approx(2 / 3)


def test_latency_delays_the_response_by_whole_steps(nao):
    """With L steps of latency the robot holds its start pose (the first command) for L steps,
    then moves exactly as the nominal servo did L steps before; per row in one batch."""
    commands = _walk(nao, 30)
    model = ServoModel(nao)
    batch = commands[:, None].expand(30, 3, nao.n)
    reached = _play(PerturbedServo(model, commands[:1].expand(3, nao.n),
                                   *_rows(3)[:2], torch.tensor([0, 1, 2])), batch)  # fmt: skip
    for latency in (1, 2):
        row = reached[:, latency]
        assert torch.equal(row[:latency], commands[:1].expand(latency, nao.n))
        torch.testing.assert_close(row[latency:], reached[: 30 - latency, 0])
    assert (reached[1:, 0] - reached[:-1, 0]).abs().max() > 0.05  # it does move


def test_the_gradient_skips_commands_that_have_not_arrived(nao):
    commands = _walk(nao, 4).requires_grad_(True)
    servo = PerturbedServo(ServoModel(nao), commands[:1].detach(), *_rows(1, latency=2))
    reached = _play(servo, commands[:, None])
    (grad,) = torch.autograd.grad(reached[2].sum(), commands)
    assert grad[0].abs().sum() > 0 and grad[1:].abs().sum() == 0  # step 2 acts on command 0


@pytest.mark.parametrize("scale", [0.7, 1.3])
def test_velocity_scale_limits_each_step(nao, scale):
    """A far target moves each joint by exactly ``scale * v * dt`` per step (rate-limited)."""
    model = ServoModel(nao)
    start = nao.limits[:, 0][None].clone()
    far = nao.limits[:, 1][None]
    q = PerturbedServo(model, start, *_rows(1, velocity=scale)).step(far)
    limit = scale * nao.velocity_limits * 0.05
    assert ((q - start).abs() <= limit + 1e-6).all()
    rate_limited = 2 / 3 * (far - start).abs() > limit + 1e-6
    assert rate_limited.any()
    torch.testing.assert_close((q - start)[rate_limited], limit[None].expand_as(q)[rate_limited])


def test_gain_scales_the_response_as_the_simulator_does():
    """``1 - (1 - r)^g``: the simulator's measured small-step response, within 0.003 over
    0.5-1.5, for each robot's calibrated servo."""
    from c3po.robots import load_robot
    from c3po.robots.sim import CALIBRATION_STEP, _calibrated_alpha, _probe, _ServoCore

    for name in ("nao", "baxter"):
        robot = load_robot(name)
        core = _ServoCore(robot)
        q0, joint, step = _probe(robot, CALIBRATION_STEP)
        for gain in (0.5, 0.7, 1.0, 1.3, 1.5):
            core.alpha = min(_calibrated_alpha(robot) * gain, 1.0)
            measured = core.measure(q0, joint, step)
            modelled = float(scaled_response(robot.spec.servo.response, gain))
            assert modelled == pytest.approx(measured, abs=3e-3), (name, gain)
    assert float(scaled_response(2 / 3, 50.0)) <= 1.0


PERTURBATIONS = [
    ServoPerturbation(velocity=0.7), ServoPerturbation(velocity=1.3), ServoPerturbation(gain=0.7),
    ServoPerturbation(gain=1.3), ServoPerturbation(latency=2),
    ServoPerturbation(velocity=0.8, gain=1.2, latency=1),
]  # fmt: skip


@pytest.mark.parametrize("robot_name", ["nao", "baxter"])
def test_perturbed_model_follows_the_perturbed_simulator(robot_name):
    """Each perturbation, one batch row each, against the MuJoCo servo with the same
    :class:`ServoPerturbation`: within the servo-model test's bound (0.01 rad mean) on its
    commands, and on faster ones (where the rate limit bites) closer than the nominal model."""
    from c3po.robots import load_robot

    robot = load_robot(robot_name)
    rows = len(PERTURBATIONS)
    scales = (torch.tensor([p.velocity for p in PERTURBATIONS]),
              torch.tensor([p.gain for p in PERTURBATIONS]),
              torch.tensor([p.latency for p in PERTURBATIONS]))  # fmt: skip
    model = ServoModel(robot)
    for amplitude in (0.06, 0.15):
        commands = _walk(robot, amplitude=amplitude)
        batch = commands[:, None].expand(len(commands), rows, robot.n)
        modelled = _play(PerturbedServo(model, batch[0], *scales), batch)
        nominal = _play(PerturbedServo(model, batch[0], *_rows(rows)), batch)
        for b, perturbation in enumerate(PERTURBATIONS):
            sim = robot.simulator(1, "servo", 0, perturbation)
            sim.reset(q=commands[:1])
            reached = torch.cat([sim.step(commands[t : t + 1]) for t in range(len(commands))])
            error = (reached - modelled[:, b]).abs().mean()
            if amplitude == 0.06:
                assert error < 0.01, (perturbation, float(error))
            else:
                assert error < (reached - nominal[:, b]).abs().mean(), perturbation


def test_the_option_validates_and_stays_out_of_old_fingerprints():
    default = load_recipe("nao")
    rand = phase_config(default, 2).direct.servo_randomization
    assert not rand.active
    assert "servo_randomization" not in result_settings(2, to_dict(default)["phase2"])["direct"]
    on = load_recipe("nao", [f"{OPTION}.velocity=[0.7,1.3]", f"{OPTION}.latency=2"])
    rand = phase_config(on, 2).direct.servo_randomization
    assert rand.active and rand.velocity == [0.7, 1.3] and rand.gain == [1.0, 1.0]
    direct = result_settings(2, to_dict(on)["phase2"])["direct"]
    assert direct["servo_randomization"]["latency"] == 2
    assert not phase_config(load_recipe("nao", [f"{OPTION}.share=0", f"{OPTION}.latency=2"]),
                            2).direct.servo_randomization.active  # fmt: skip
    for bad, match in ((f"{OPTION}.velocity=[1.3,0.7]", "lo <= hi"),
                       (f"{OPTION}.gain=[0.5]", "lo, hi"), (f"{OPTION}.share=1.5", "share"),
                       (f"{OPTION}.latency=-1", "latency"), (f"{OPTION}.latncy=1", "latency")):  # fmt: skip
        with pytest.raises(C3POError, match=match):
            load_recipe("nao", [bad])
    with pytest.raises(C3POError, match="phase2.direct.window"):
        load_recipe("nao-paper", [f"{OPTION}.latency=1"])


def test_draws_follow_the_ranges_and_the_share():
    from c3po.train.phase2_direct import draw_servo

    rand = phase_config(
        load_recipe("nao", [f"{OPTION}.velocity=[0.7,1.3]", f"{OPTION}.gain=[0.8,1.2]",
                            f"{OPTION}.latency=2", f"{OPTION}.share=0.75"]), 2,
    ).direct.servo_randomization  # fmt: skip
    velocity, gain, latency = draw_servo(rand, 4000, torch.Generator().manual_seed(0))
    again = draw_servo(rand, 4000, torch.Generator().manual_seed(0))
    assert all(torch.equal(a, b) for a, b in zip((velocity, gain, latency), again, strict=True))
    nominal = (velocity == 1.0) & (gain == 1.0) & (latency == 0)
    assert 0.2 < float(nominal.float().mean()) < 0.3  # 1 - share, and a few nominal draws
    assert velocity.min() >= 0.7 and velocity.max() <= 1.3 and velocity.std() > 0.15
    assert gain.min() >= 0.8 and gain.max() <= 1.2
    assert set(latency.tolist()) == {0, 1, 2}


def _fit(monkeypatch, seed, *extra):
    """The direct-gradient actor of the default recipe, one epoch on toy frames."""
    from c3po.robots import load_robot
    from c3po.train.phase2_direct import fit_direct

    frames, scenes, index = toy_frames(scenes=8, frames_per_scene=20)
    monkeypatch.setattr(
        phase1, "training_frames", lambda recipe: {"skeleton": frames, "scene": scenes,
                                                   "frame": index},
    )  # fmt: skip
    recipe = load_recipe("nao", ["phase2.direct.epochs=2", "phase2.direct.window=6",
                                 "phase2.direct.batch_size=24", "phase2.model.hidden_size=32",
                                 "phase2.model.num_layers=1", *extra])  # fmt: skip
    robot = load_robot("nao")
    ctx = SimpleNamespace(recipe=recipe, robot=robot, seed=seed, progress=False, logger=None)
    net = fit_direct(ctx, phase_config(recipe, 2), toy_models(robot, 0), log=False)
    return torch.cat([p.detach().flatten() for p in net.parameters()])


def test_a_randomised_training_runs_and_is_reproducible_by_seed(monkeypatch):
    on = [f"{OPTION}.velocity=[0.7,1.3]", f"{OPTION}.gain=[0.7,1.3]", f"{OPTION}.latency=2"]
    first = _fit(monkeypatch, 0, *on)
    assert torch.isfinite(first).all()
    assert torch.equal(first, _fit(monkeypatch, 0, *on))
    plain = _fit(monkeypatch, 0)
    assert not torch.equal(first, plain)  # the perturbed windows changed what it learned
    assert not torch.equal(first, _fit(monkeypatch, 1, *on))
    # at share 0 no window is perturbed: the plain run's numbers exactly
    assert torch.equal(plain, _fit(monkeypatch, 0, f"{OPTION}.share=0", f"{OPTION}.latency=2"))


def test_phase3_rehearsal_windows_score_as_phase2_trains(nao, models):
    """``phase3.retain_servo``: the rehearsal draws windows of the training frames and scores
    them as phase 2's window step does (the same windows, the same servo draws)."""
    from c3po.envs.actor_io import JointActionDecoding, PolicyIO
    from c3po.policies.actor import make_actor_net
    from c3po.policies.model_config import ModelConfig
    from c3po.train.phase2_direct import (
        SERVO_SEED_OFFSET,
        DirectData,
        _window_step,
        draw_servo,
        window_starts,
    )
    from c3po.train.phase3 import _RehearsalWindows

    frames, scenes, index = toy_frames(scenes=8, frames_per_scene=20)
    io = PolicyIO("keypoints", "joints", history=1)
    data = DirectData({"skeleton": frames, "scene": scenes, "frame": index}, models, io, "raw")
    torch.manual_seed(0)
    net = make_actor_net(36, nao.n, ModelConfig(hidden_size=16, num_layers=1))
    decoding = JointActionDecoding(nao)
    recipe = load_recipe("nao", ["phase2.direct.window=6", "phase3.retain_servo=true",
                                 f"{OPTION}.velocity=[0.7,1.3]", f"{OPTION}.latency=2"])  # fmt: skip
    cfg2 = phase_config(recipe, 2)
    ctx = SimpleNamespace(robot=nao, seed=3)
    windows = _RehearsalWindows(ctx, cfg2, data, 24)
    reward = windows.rewards(
        [lambda obs: decoding.joints(net(obs))], torch.Generator().manual_seed(5)
    )
    assert reward.shape == (4, 6)  # 24 frames: four windows of six
    order, starts = window_starts(scenes, index, 6 + cfg2.env.reward_lag)
    pick = starts[torch.randint(len(starts), (4,), generator=torch.Generator().manual_seed(5))]
    servo = draw_servo(cfg2.direct.servo_randomization, 4,
                       torch.Generator().manual_seed(3 + SERVO_SEED_OFFSET))  # fmt: skip
    expected = _window_step(net, decoding, nao, data, (order, pick), cfg2.env.reward_lag, 6, servo)
    torch.testing.assert_close(reward, expected)
    reward.sum().backward()
    assert net[0].weight.grad.abs().sum() > 0
    with pytest.raises(C3POError, match="phase3.retain_servo"):
        load_recipe("nao-paper", ["phases=[1,2,3]", "phase3.retain_servo=true", "phase3.retain=1"])
    plain = to_dict(load_recipe("nao", ["phase3.retain_servo=false"]))["phase3"]
    assert "retain_servo" not in result_settings(3, plain)
