"""Reference motions: keyframe playback, servo recording, augmentation, direction fitting and
automatic keyframes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from c3po.data.skeleton import CLASSES
from c3po.objectives import phase2_reward
from c3po.reference import reference_dataset, reference_keyframes, reference_recordings
from c3po.reference.fitting import fit_directions
from c3po.reference.keyframes import (
    augment,
    auto_keyframes,
    keyframe_targets,
    record_keyframes,
    write_motions,
)
from c3po.robots import load_robot
from c3po.robots.spec import parse_motions_yaml


def test_keyframe_targets_interpolate_and_hold(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    frames = robot.motions.classes["hand_waving"]
    targets = keyframe_targets(robot, frames)
    # rest row + (0.6 s move + 0.2 s hold) + 0.3 s move + (0.3 s move + 0.2 s hold) at 20 Hz
    assert targets.shape == (1 + 12 + 4 + 6 + 6 + 4, robot.n)
    np.testing.assert_allclose(targets[0], robot.rest.numpy(), atol=1e-7)
    first = robot.rest.double().numpy().copy()
    first[6], first[7], first[9] = np.radians([-60, -40, 60])
    np.testing.assert_allclose(targets[12], first, atol=1e-9)  # end of the first move
    np.testing.assert_allclose(targets[6], 0.5 * (targets[0] + first), atol=1e-9)  # linear
    np.testing.assert_allclose(targets[13:17], np.repeat(first[None], 4, 0), atol=1e-12)  # hold
    assert np.all(targets >= robot.limits[:, 0].numpy() - 1e-7)


def test_recording_lags_the_targets_then_settles(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    recordings = reference_recordings(robot)
    # the two classes of motions.yaml are played as written; the four it lacks are generated
    assert set(recordings) == set(CLASSES)
    keyframes = reference_keyframes(robot)
    for cls in ("hand_waving", "cheer_up"):
        assert keyframes.classes[cls] == robot.motions.classes[cls]
    rec = recordings["cheer_up"]
    targets = keyframe_targets(robot, robot.motions.classes["cheer_up"])
    assert rec.shape == targets.shape and rec.dtype == np.float32
    np.testing.assert_allclose(rec[0], robot.rest.numpy(), atol=1e-6)
    # while the target moves, the servo trails it; at the end of the hold it has caught up
    lag = np.abs(rec[8, 1] - targets[8, 1])
    assert lag > 0.02
    assert np.abs(rec[-1] - targets[-1]).max() < 0.01
    kinematic = record_keyframes(robot, robot.motions, sim="kinematic")["cheer_up"]
    np.testing.assert_allclose(kinematic, targets, atol=1e-6)


def test_augment_gaussian_and_uniform(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    recordings = reference_recordings(robot)
    q, ids = reference_dataset(robot, frames_per_class=3000, noise="gaussian", seed=1)
    assert q.shape == (6 * 3000, robot.n) and q.dtype == torch.float32
    assert ids.dtype == torch.int64 and ids.tolist()[:1] == [CLASSES.index("cheer_up")]
    assert ids.bincount().tolist() == [3000] * 6
    base = torch.as_tensor(recordings["cheer_up"])
    cycled = base[torch.arange(3000) % len(base)]
    noise = q[:3000] - cycled
    hands = robot.joints_in("hand")
    assert (noise[:, hands] == 0).all()
    # unclamped head/arm joints: sigma 0.05
    assert noise[:, 0].std().item() == pytest.approx(0.05, rel=0.1)
    assert (q >= robot.limits[:, 0]).all() and (q <= robot.limits[:, 1]).all()
    qu, _ = augment(robot, recordings, 3000, noise="uniform", scale=0.05, seed=1)
    noise_u = qu[:3000] - cycled
    assert noise_u.abs().max() <= 0.05 + 1e-6 and noise_u[:, 0].abs().max() > 0.045
    again, _ = reference_dataset(robot, frames_per_class=3000, noise="gaussian", seed=1)
    torch.testing.assert_close(again, q)


def test_fit_directions_recovers_reachable_poses(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    gen = torch.Generator().manual_seed(0)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q_true = lo + (hi - lo) * (0.15 + 0.7 * torch.rand(16, robot.n, generator=gen))
    target = robot.keypoints(q_true)
    result = fit_directions(robot, target, starts=8, iters=150, seed=0)
    assert result.q.shape == (16, robot.n) and result.reward.shape == (16,)
    assert (result.q >= lo).all() and (result.q <= hi).all()
    torch.testing.assert_close(result.reward, phase2_reward(target, robot.keypoints(result.q)))
    # multi-start finds the exact match for nearly every target (local optima exist)
    assert result.reward.median() > 0.995 and (result.reward > 0.97).sum() >= 14
    single = fit_directions(robot, target, starts=1, iters=150, seed=0)
    assert (result.reward >= single.reward - 1e-4).all()
    assert result.reward.mean() > single.reward.mean()
    # head and hands do not move the keypoints and keep the rest value
    torch.testing.assert_close(result.q[:, robot.joints_in("head", "hand")],
                               robot.rest[robot.joints_in("head", "hand")].expand(16, 3))  # fmt: skip
    # a better reward than the rest pose, and the spread is reported per target
    rest_reward = phase2_reward(target, robot.keypoints(robot.rest.expand(16, robot.n)))
    assert (result.reward >= rest_reward - 1e-6).all() and (result.spread >= 0).all()


def test_auto_keyframes_follow_a_human_template(toy_robot_dir: Path, tmp_path: Path) -> None:
    robot = load_robot(toy_robot_dir)
    # a "human" template: the toy raising its right arm forward and up, 2 s at 20 Hz
    t = torch.linspace(0, 1, 40)
    q = robot.rest.expand(40, robot.n).clone()
    q[:, 6] = robot.rest[6] + (-1.2 - robot.rest[6]) * t  # RShoulderPitch up
    q[:, 9] = 0.03 + 0.8 * t  # RElbowRoll bends
    human = {"pointing": robot.keypoints(q).numpy().astype(np.float64)}
    motions = auto_keyframes(robot, human, via_points=5, iters=120, starts=4)
    frames = motions.classes["pointing"]
    assert len(frames) == 5 and frames[0].move == pytest.approx(0.6)
    assert sum(f.move for f in frames[1:]) == pytest.approx(39 / 20)
    fitted = torch.tensor([[f.q[n] for n in robot.joint_names] for f in frames])
    picks = np.linspace(0, 39, 5).round().astype(int)
    reward = phase2_reward(
        torch.as_tensor(human["pointing"][picks]).float(), robot.keypoints(fitted)
    )
    assert reward.min() > 0.97
    # consecutive keyframes move continuously (warm start), no jumps across the range
    assert (fitted.diff(dim=0).abs().max(dim=0).values < 1.0).all()
    # the keyframes play back and write to a motions.yaml that loads again
    recordings = record_keyframes(robot, motions)
    assert recordings["pointing"].shape[1] == robot.n
    path = write_motions(tmp_path / "motions.yaml", robot, motions)
    again = parse_motions_yaml(path, robot.joint_names)
    assert list(again.classes) == ["pointing"]
    assert again.classes["pointing"][2].q["RShoulderPitch"] == pytest.approx(
        frames[2].q["RShoulderPitch"], abs=1e-3
    )


def test_keyframes_are_cached_per_robot(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    first = reference_keyframes(robot)
    assert reference_keyframes(robot) is first  # the fit of the missing classes runs once
    assert set(first.classes) == set(CLASSES)
    # the toy's own motions.yaml classes are kept as written, the others are generated
    assert first.classes["hand_waving"] == robot.motions.classes["hand_waving"]
    assert first.path == robot.motions.path


def test_robots_stay_a_leaf() -> None:
    """Loading and simulating a robot imports neither the reward, the phases nor this package."""
    import subprocess
    import sys

    code = (
        "import sys, torch; from c3po.robots import load_robot; r = load_robot('nao'); "
        "r.simulator(batch=2, seed=0).step(r.rest.expand(2, r.n)); r.keypoints(r.rest); "
        "print(sorted(m for m in sys.modules if m.startswith(('c3po.reference', "
        "'c3po.objectives', 'c3po.phase', 'c3po.baselines', 'c3po.evaluate'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
