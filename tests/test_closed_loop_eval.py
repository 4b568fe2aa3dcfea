"""Closed-loop scoring, the over-velocity figures and ``--input clean``."""

from __future__ import annotations

import json

import pytest
import torch

from c3po.baselines.base import Method
from c3po.cli import main
from c3po.evaluate import evaluate, per_frame_reward, protocol_stream
from c3po.evaluate.scoring import (
    closed_loop_rollout,
    command_over_velocity,
    over_velocity,
    rollout,
    run_method,
    tracking_over_velocity,
)
from c3po.robots import load_robot
from c3po.utils.errors import C3POError


class StepFeedback(Method):
    """Command = measured state + a constant step on one joint, clamped: depends only on q."""

    name = "step_feedback"
    closed_loop = True

    def __init__(self, robot, joint: int = 0, step: float = 0.3):
        super().__init__(robot)
        self.delta = torch.zeros(robot.n)
        self.delta[joint] = step
        self.seen: list[torch.Tensor] = []

    def reset(self) -> None:
        self.seen = []

    def act(self, skeleton: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        assert skeleton.shape == (25, 3) and q.shape == (self.robot.n,)
        self.seen.append(q.clone())
        return self.robot.clamp(q + self.delta)

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        raise AssertionError("the evaluation must not call solve on a closed-loop method")


def expected_feedback(robot, method: StepFeedback, steps: int, sim: str) -> torch.Tensor:
    """The feedback law through the simulator with play()'s start: at rest at the 1st command."""
    simulator = robot.simulator(1, sim, 0)
    q = robot.rest.clone()
    out = []
    for t in range(steps):
        command = robot.clamp(q + method.delta)
        if t == 0:
            simulator.reset(q=command[None])
        q = simulator.step(command[None])[0]
        out.append(q)
    return torch.stack(out)


@pytest.mark.parametrize("sim", ["servo", "kinematic"])
def test_closed_loop_reaches_what_the_feedback_law_gives(sim):
    robot = load_robot("nao")
    stream = protocol_stream(None, 40)
    method = StepFeedback(robot, joint=0, step=0.3)  # 0.3 rad a step: twice the 3 rad/s limit
    commands, sent, reached, speed, _ = closed_loop_rollout(method, robot, stream.raw, sim)
    expected = expected_feedback(robot, StepFeedback(robot, 0, 0.3), 40, sim)
    assert torch.allclose(reached, expected, atol=1e-6)
    assert torch.equal(sent, commands)
    # q given at frame t is the pose reached at t - 1 (the rest pose at the first frame)
    assert torch.equal(method.seen[0], robot.rest)
    assert all(torch.equal(method.seen[t], reached[t - 1]) for t in range(1, 40))
    assert float(reached[-1, 0]) == pytest.approx(float(robot.limits[0, 1]), abs=0.02)
    assert speed["fps"] > 0 and speed["latency_ms"] > 0


def test_closed_loop_low_pass_filters_what_the_robot_receives():
    robot = load_robot("nao")
    stream = protocol_stream(None, 10)
    commands, sent, reached, _, _ = closed_loop_rollout(
        StepFeedback(robot, 1, 0.2), robot, stream.raw, "kinematic", low_pass=0.5
    )
    assert torch.equal(sent[0], commands[0])
    assert torch.allclose(sent[1:], 0.5 * sent[:-1] + 0.5 * commands[1:])
    assert torch.allclose(reached, robot.clamp(sent))


def test_evaluate_scores_a_closed_loop_method_on_its_reached_poses():
    robot = load_robot("nao")
    stream = protocol_stream(None, 30)
    result = evaluate(StepFeedback(robot), robot, stream, sim="servo", contacts=False)
    expected = expected_feedback(robot, StepFeedback(robot), 30, "servo")
    reward = per_frame_reward(robot, stream.clean, expected).double()
    assert result["closed_loop"] is True
    assert result["reward"]["clean"]["mean"] == pytest.approx(float(reward.mean()), abs=1e-6)
    # rollout() dispatches on closed_loop; the open-loop path refuses a closed-loop method
    _, _, reached, _, _ = rollout(StepFeedback(robot), robot, stream.raw, "servo")
    assert torch.allclose(reached, expected, atol=1e-6)
    with pytest.raises(C3POError, match="closed-loop"):
        run_method(StepFeedback(robot), stream.raw)


def test_a_non_finite_closed_loop_command_is_a_one_line_error():
    robot = load_robot("nao")

    class Broken(StepFeedback):
        def act(self, skeleton, q):
            return (
                torch.full((self.robot.n,), float("nan")) if self.seen else super().act(skeleton, q)
            )

    with pytest.raises(C3POError, match="non-finite command at frame 1"):
        closed_loop_rollout(Broken(robot), robot, protocol_stream(None, 5).raw)


def test_over_velocity_counts_steps_beyond_limit_times_50_ms():
    limits = torch.tensor([3.0, 1.0])  # rad/s: 0.15 and 0.05 rad per 50 ms step
    change = torch.tensor([[0.10, 0.00], [0.20, 0.00], [0.00, 0.06], [0.16, 0.07], [0.0, 0.0]])
    out = over_velocity(change, limits)
    assert out["steps"] == 5
    assert out["steps_frac"] == pytest.approx(3 / 5)
    assert out["joint_steps_frac"] == pytest.approx(4 / 10)
    assert out["max_ratio"] == pytest.approx(0.07 / 0.05)  # joint 1 at step 3
    masked = over_velocity(change, limits, torch.tensor([True, False, True, False, True]))
    assert masked["steps"] == 3 and masked["steps_frac"] == pytest.approx(1 / 3)


def test_command_and_tracking_over_velocity_on_hand_made_commands():
    robot = load_robot("nao")  # 3 rad/s on every joint: 0.15 rad per step
    lo, hi = robot.limits[0]
    base = robot.clamp(torch.zeros(robot.n))
    commands = base.repeat(6, 1)
    start = float(max(lo, -0.5))
    steps = [0.0, 0.1, 0.3, 0.1, 0.0, 0.2]  # per-step changes of joint 0 from start
    commands[:, 0] = start + torch.cumsum(torch.tensor(steps), 0)
    assert float(commands[:, 0].max()) < float(hi)
    scene = torch.tensor([0, 0, 0, 0, 1, 1])  # the step 3 -> 4 crosses scenes: left out
    out = command_over_velocity(robot, commands, scene)
    assert out["steps"] == 4 and out["steps_frac"] == pytest.approx(2 / 4)  # 0.3, 0.2 over
    reached = commands.clone()
    reached[2, 0] -= 0.1  # the servo lagged at step 2: step 3 asks 0.2 from the reached pose
    track = tracking_over_velocity(robot, commands, reached, scene)
    assert track["steps_frac"] == pytest.approx(3 / 4)


@pytest.fixture(scope="module")
def _default_dataset_built():
    from c3po.data.default import default_dataset

    default_dataset()


def test_eval_input_clean_feeds_the_clean_skeleton(_default_dataset_built, capsys):
    from c3po.baselines import make_method

    code = main(
        ["eval", "--method", "analytic", "--robot", "nao", "--frames", "60", "--sim",
         "kinematic", "--input", "clean", "--no-contacts", "--no-progress", "--json"]
    )  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    assert result["method_input"] == "clean" and "input clean" in out.splitlines()[0]
    robot = load_robot("nao")
    stream = protocol_stream(None, 60)
    q = robot.clamp(make_method("analytic", robot)(stream.clean))
    expected = per_frame_reward(robot, stream.clean, q).double().mean()
    assert result["reward"]["clean"]["mean"] == pytest.approx(float(expected), abs=1e-6)
    ov = result["commanded"]["over_velocity"]
    direct = command_over_velocity(robot, q, stream.scene)
    assert ov == pytest.approx(direct, rel=1e-5)  # the JSON keeps 6 significant digits
    assert "over velocity limit x 50 ms" in out


def test_input_clean_without_a_clean_skeleton_is_a_one_line_error():
    from dataclasses import replace

    from c3po.evaluate.session import Session

    robot = load_robot("nao")
    stream = replace(protocol_stream(None, 20), clean=None)
    with pytest.raises(C3POError, match="--input clean: the clean skeleton is absent"):
        Session(robot, stream, None).add(["analytic"], method_input="clean")
    with pytest.raises(C3POError, match="--input: expected raw or clean"):
        Session(robot, stream, None).add(["analytic"], method_input="noisy")


def test_compare_refuses_input_clean_with_the_noise_sweep(capsys):
    argv = ["compare", "--robot", "nao", "--input", "clean", "--noise-cm", "0,1"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--input clean" in err


def test_a_registered_closed_loop_method_runs_through_c3po_eval(monkeypatch, capsys):
    from c3po.evaluate import methods

    monkeypatch.setattr(methods, "_REGISTRY", dict(methods._REGISTRY))
    methods.register_method("step_feedback", lambda robot, run: StepFeedback(robot), "test law")
    code = main(
        ["eval", "--method", "step_feedback", "--robot", "nao", "--frames", "25", "--sim",
         "servo", "--no-contacts", "--no-progress", "--json"]
    )  # fmt: skip
    assert code == 0
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    assert result["closed_loop"] is True and "closed loop" in out.splitlines()[0]
    robot = load_robot("nao")
    expected = expected_feedback(robot, StepFeedback(robot), 25, "servo")
    reward = per_frame_reward(robot, protocol_stream(None, 25).clean, expected).double().mean()
    assert result["reward"]["clean"]["mean"] == pytest.approx(float(reward), abs=1e-5)
    # the law asks 0.3 rad from the reached pose (twice what 50 ms allow) until the joint limit
    law = StepFeedback(robot)
    commands = robot.clamp(torch.cat([robot.rest[None], expected[:-1]]) + law.delta)
    track = tracking_over_velocity(robot, commands, expected, protocol_stream(None, 25).scene)
    assert result["tracking_over_velocity"]["steps_frac"] == pytest.approx(track["steps_frac"])
    assert 0.2 < track["steps_frac"] < 1.0


def test_noise_sweep_plays_a_closed_loop_method_on_its_measured_state(monkeypatch):
    from c3po.evaluate import methods
    from c3po.evaluate.noise import noise_sweep
    from c3po.evaluate.session import open_session

    monkeypatch.setattr(methods, "_REGISTRY", dict(methods._REGISTRY))
    methods.register_method("step_feedback", lambda robot, run: StepFeedback(robot), "test law")
    session = open_session(robot="nao", frames=25, methods=["step_feedback"])
    result = noise_sweep(["step_feedback"], session, sigmas_m=(0.0, 0.02), frames=25)
    # the law ignores the skeleton: every noise level reaches the same poses
    robot = session.robot
    expected = expected_feedback(robot, StepFeedback(robot), 25, "servo")
    reward = per_frame_reward(robot, session.stream.head(25).clean, expected).double().mean()
    assert result["reward_clean"]["step_feedback"] == pytest.approx([float(reward)] * 2, abs=1e-5)
