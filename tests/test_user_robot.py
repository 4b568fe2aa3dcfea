"""Bring your own robot: a two-arm toy folder outside the package, through every robot API."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import write_toy_robot  # the folder a user would write

from c3po.data.skeleton import CLASSES
from c3po.objectives import phase2_reward
from c3po.reference import reference_dataset, reference_keyframes, reference_recordings
from c3po.reference.keyframes import canonical_arm_keypoints
from c3po.robots import load_robot
from c3po.robots.render import render


def test_user_robot_without_motions(tmp_path: Path) -> None:
    folder = write_toy_robot(tmp_path / "my_robot", motions=False)
    robot = load_robot(folder / "robot.yaml")
    assert robot.root == folder.resolve() and robot.motions is None
    assert (robot.rest == robot.clamp(torch.zeros(robot.n))).all()

    # keypoints: batched, differentiable
    q = robot.clamp(torch.randn(5, robot.n, requires_grad=True))
    kp = robot.keypoints(q)
    kp.sum().backward()
    assert kp.shape == (5, 6, 3)

    # render: a real image that changes with the pose
    raised = robot.rest.clone()
    raised[robot.joint_names.index("RShoulderPitch")] = -1.5
    a = render(robot, None, width=160, height=120)
    b = render(robot, raised.numpy(), width=160, height=120)
    assert a.shape == (120, 160, 3) and a.dtype == np.uint8
    assert a.std() > 5 and np.abs(a.astype(int) - b.astype(int)).mean() > 0.5

    # reference generation: keyframes fitted to the canonical human motions, recorded, augmented
    keyframes = reference_keyframes(robot)
    assert set(keyframes.classes) == set(CLASSES)
    recordings = reference_recordings(robot)
    assert set(recordings) == set(CLASSES)
    q_data, ids = reference_dataset(robot, frames_per_class=200, seed=0)
    assert q_data.shape == (1200, robot.n) and ids.bincount().tolist() == [200] * 6
    # the fitted keyframes reproduce the human arm directions where the toy can reach them
    rewards = []
    for cls in CLASSES:
        frames = keyframes.classes[cls]
        fitted = torch.tensor([[f.q[n] for n in robot.joint_names] for f in frames])
        human = canonical_arm_keypoints(cls)
        picks = np.unique(np.linspace(0, len(human) - 1, len(frames)).round().astype(int))
        rewards.append(
            phase2_reward(torch.as_tensor(human[picks]).float(), robot.keypoints(fitted))
        )
    rewards = torch.cat(rewards)
    assert rewards.mean() > 0.85
    human_all = torch.as_tensor(np.concatenate([canonical_arm_keypoints(c) for c in CLASSES]))
    rest_kp = robot.keypoints(robot.rest).expand(len(human_all), 6, 3)
    assert rewards.mean() > phase2_reward(human_all.float(), rest_kp).mean() + 0.05


def test_user_robot_simulates(toy_robot_dir: Path) -> None:
    robot = load_robot(toy_robot_dir)
    sim = robot.simulator(batch=8, seed=0)
    q = sim.reset()
    assert (q - robot.rest).abs().max() > 0.01  # reset noise around the zero pose
    for _ in range(20):
        q = sim.step(robot.rest.expand(8, robot.n))
    assert q.shape == (8, robot.n) and torch.isfinite(q).all()
    assert (q - robot.rest).abs().max() < 0.02


def test_editing_any_file_of_the_folder_reloads_it(tmp_path: Path) -> None:
    folder = write_toy_robot(tmp_path / "my_robot", motions=True)
    robot = load_robot(folder)
    assert load_robot(folder) is robot  # unchanged folder: the cached robot
    column = robot.joint_names.index("RShoulderPitch")
    assert float(robot.rest[column]) == pytest.approx(math.radians(80), abs=1e-6)
    # A new rest pose in motions.yaml (robot.yaml untouched) is seen by the next load.
    motions = folder / "motions.yaml"
    text = motions.read_text()
    assert "RShoulderPitch: 80," in text
    motions.write_text(text.replace("RShoulderPitch: 80,", "RShoulderPitch: 30,", 1))
    edited = load_robot(folder)
    assert edited is not robot
    assert float(edited.rest[column]) == pytest.approx(math.radians(30), abs=1e-6)
