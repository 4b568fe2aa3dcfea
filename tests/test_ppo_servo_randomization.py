"""Servo domain randomisation of PPO's MuJoCo training environments
(``phase2.env.servo_randomization``): a perturbation per batch row of :class:`RobotSim`, the
environments' seeded draws, and a smoke PPO run with the option."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import yaml
from env_helpers import toy_frames, untrained_phase1_state

from c3po.envs.retarget import RetargetEnv
from c3po.robots.sim import RobotSim, ServoPerturbation
from c3po.train.recipe import ServoRandomization, load_recipe
from c3po.utils.errors import C3POError

OPTION = "phase2.env.servo_randomization"
ROWS = [
    ServoPerturbation(velocity=0.7), ServoPerturbation(velocity=1.3, gain=0.7),
    ServoPerturbation(gain=1.3, latency=1), ServoPerturbation(), ServoPerturbation(latency=2),
    ServoPerturbation(velocity=0.8, gain=1.2, latency=2),
]  # fmt: skip


def _commands(robot, steps: int, rows: int, amplitude: float = 0.1) -> torch.Tensor:
    g = torch.Generator().manual_seed(0)
    noise = amplitude * torch.randn(steps, rows, robot.n, generator=g)
    return robot.clamp(robot.rest + noise.cumsum(0))


def _play(sim: RobotSim, commands: torch.Tensor, reset=None, reset_at: int = 12) -> torch.Tensor:
    """``commands [T, N, n]`` from the first command's pose, the rows ``reset`` (default: all
    but the first) reset at rest at the command of step ``reset_at``: the states ``[T, N, n]``."""
    sim.reset(q=commands[0])
    reset = torch.arange(sim.batch) > 0 if reset is None else reset
    out = []
    for t, c in enumerate(commands):
        if t == reset_at:
            sim.reset(reset, q=c)
        out.append(sim.step(c))
    return torch.stack(out)


@pytest.mark.parametrize("mode", ["servo", "kinematic"])
def test_each_row_plays_as_a_simulator_of_its_own_perturbation(nao, mode):
    """Row i of a per-row simulator is, bit for bit, a one-robot simulator with row i's
    perturbation (velocity, gain, latency), through a partial reset as well."""
    commands = _commands(nao, 30, len(ROWS))
    batched = _play(RobotSim(nao, len(ROWS), mode, seed=3, perturbation=ROWS), commands)
    for i, perturbation in enumerate(ROWS):
        one = RobotSim(nao, 1, mode, seed=3, perturbation=perturbation)
        alone = _play(one, commands[:, i : i + 1], torch.tensor([i > 0]))
        assert torch.equal(alone[:, 0], batched[:, i]), perturbation
    assert not torch.equal(batched[:, 0], batched[:, 3])  # the perturbations do differ


def test_one_perturbation_and_the_same_per_row_give_the_same_numbers(nao):
    """A :class:`ServoPerturbation` for the batch, the same one per row, and :meth:`perturb`
    to it on a nominal simulator with room for its latency: one trajectory."""
    commands = _commands(nao, 20, 3)
    p = ServoPerturbation(velocity=0.8, gain=1.2, latency=2)
    single = _play(RobotSim(nao, 3, "servo", seed=1, perturbation=p), commands)
    rows = _play(RobotSim(nao, 3, "servo", seed=1, perturbation=[p] * 3), commands)
    later = RobotSim(nao, 3, "servo", seed=1, max_latency=2)
    later.perturb(None, 0.8, 1.2, 2)
    assert torch.equal(single, rows) and torch.equal(single, _play(later, commands))
    nominal = _play(RobotSim(nao, 3, "servo", seed=1), commands)
    deep = _play(RobotSim(nao, 3, "servo", seed=1, max_latency=2), commands)
    assert torch.equal(nominal, deep)  # an empty queue slot changes nothing
    with pytest.raises(ValueError, match="max_latency"):
        RobotSim(nao, 3, "servo", max_latency=1).perturb([0], latency=2)
    with pytest.raises(ValueError, match="one per robot"):
        RobotSim(nao, 3, "servo", perturbation=[p, p])


RAND = ServoRandomization(velocity=[0.7, 1.3], gain=[0.8, 1.2], latency=2)


def _env(robot, seed, rand=RAND, num_envs=8):
    frames, scenes, index = toy_frames(scenes=6, frames_per_scene=5)
    return RetargetEnv(robot, frames, scenes, index, num_envs=num_envs, seed=seed,
                       servo_randomization=rand)  # fmt: skip


def _servos(env) -> torch.Tensor:
    return torch.from_numpy(
        np.stack([env.sim.velocity, env.sim.gain, env.sim.latency.astype(float)])
    )


def test_draws_are_per_environment_in_the_ranges_and_seeded(nao):
    env = _env(nao, seed=0)
    env.reset()
    first = _servos(env)
    velocity, gain, latency = first
    assert velocity.min() >= 0.7 and velocity.max() <= 1.3 and len(set(velocity.tolist())) == 8
    assert gain.min() >= 0.8 and gain.max() <= 1.2 and len(set(gain.tolist())) == 8
    assert set(latency.tolist()) <= {0.0, 1.0, 2.0} and len(set(latency.tolist())) > 1
    again = _env(nao, seed=0)
    again.reset()
    assert torch.equal(first, _servos(again))  # same seed, same draws
    other = _env(nao, seed=1)
    other.reset()
    assert not torch.equal(first, _servos(other))
    # a partial reset redraws those environments only
    mask = torch.zeros(8, dtype=torch.bool)
    mask[[1, 5]] = True
    from tensordict import TensorDict

    env.reset(TensorDict({"_reset": mask[:, None]}, batch_size=[8]))
    now = _servos(env)
    assert torch.equal(now[:, ~mask], first[:, ~mask])
    assert not torch.equal(now[:, mask], first[:, mask])
    # a new scene (five frames each) redraws the environments that start one
    action = nao.rest.expand(8, nao.n)
    before = _servos(env)
    for _ in range(5):
        env.step(TensorDict({"action": action}, batch_size=[8]))
    assert (_servos(env) != before).any(0).sum() >= 6


def test_nominal_ranges_leave_the_environment_as_it_was(nao):
    """The default ranges (nominal) or no option: the same simulator, the same steps."""
    from tensordict import TensorDict

    out = []
    for rand in (None, ServoRandomization(), ServoRandomization(share=0.0, latency=2)):
        env = _env(nao, seed=0, rand=rand)
        assert env.servo_randomization is None and env.sim.max_latency == 0
        td = env.reset()
        steps = [td["q"]]
        for t in range(8):
            action = nao.clamp(nao.rest + 0.05 * t).expand(8, nao.n)
            steps.append(env.step(TensorDict({"action": action}, [8]))["next", "q"])
        out.append(torch.stack(steps))
    assert torch.equal(out[0], out[1]) and torch.equal(out[0], out[2])


def test_the_option_is_validated():
    base = [
        "phases=[1,2]",
        "phase2.algorithm=ppo",
        "phase2.model.prior=none",
        "phase2.model.noise_input=false",
    ]
    for bad, match in ((f"{OPTION}.velocity=[1.3,0.7]", f"{OPTION}.velocity"),
                       (f"{OPTION}.share=1.5", f"{OPTION}.share"),
                       (f"{OPTION}.latency=-1", f"{OPTION}.latency")):  # fmt: skip
        with pytest.raises(C3POError, match=match):
            load_recipe("nao", [*base, bad])
    with pytest.raises(C3POError, match="needs phase2.algorithm=ppo"):
        load_recipe("nao", ["phases=[1,2]", f"{OPTION}.latency=1"])  # the direct default


def test_a_smoke_ppo_run_trains_on_it_and_records_it(tmp_path):
    from c3po.policies.checkpoint import save_checkpoint
    from c3po.robots import load_robot
    from c3po.train.run import train

    robot = load_robot("nao")
    save_checkpoint(tmp_path / "phase1.pt", kind="phase1", robot=robot.name,
                    joint_names=robot.joint_names, recipe={"robot": "nao"},
                    state=untrained_phase1_state(robot))  # fmt: skip
    recipe = load_recipe("nao", [
        "phases=[2]", "budget=smoke", "phase2.algorithm=ppo", "phase2.model.prior=none",
        "phase2.model.noise_input=false",
        "phase2.frames=2048", "phase2.eval.frames=200", "phase2.eval.compare=false",
        "phase2.model.hidden_size=32", f"{OPTION}.velocity=[0.7,1.3]",
        f"{OPTION}.gain=[0.7,1.3]", f"{OPTION}.latency=2", f"run_dir={tmp_path}",
        "overwrite=true",
    ])  # fmt: skip
    fig = train(recipe, progress=False, echo=False)["phases"]["2"]
    assert fig["evals"][-1]["frames"] == 2048
    assert all(torch.isfinite(torch.tensor(e["eval/commanded_raw"])) for e in fig["evals"])
    saved = yaml.safe_load((tmp_path / "recipe.yaml").read_text())
    assert saved["phase2"]["env"]["servo_randomization"] == {
        "share": 1.0, "velocity": [0.7, 1.3], "gain": [0.7, 1.3], "latency": 2,
    }  # fmt: skip
