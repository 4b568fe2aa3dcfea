"""The mink IK baseline: arm scaling, tracking of reachable targets, limits, warm start."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from c3po.baselines.ik import MinkIK, arm_scaled_targets
from c3po.data.skeleton import ARM_KEYPOINTS
from c3po.objectives.reward import phase2_reward
from c3po.robots import load_robot


def smooth_reachable(robot, waypoints: int = 4, per_segment: int = 10, seed: int = 0):
    """Joint trajectory through random in-limit waypoints and its keypoints as a skeleton."""
    gen = torch.Generator().manual_seed(seed)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    w = lo + (hi - lo) * (0.15 + 0.7 * torch.rand(waypoints, robot.n, generator=gen))
    steps = torch.linspace(0, 1, per_segment)[:, None]
    q = torch.cat([w[i] + (w[i + 1] - w[i]) * steps for i in range(waypoints - 1)])
    kp = robot.keypoints(q)
    sk = torch.zeros(len(q), 25, 3)
    sk[:, ARM_KEYPOINTS] = kp * 3.0 + 0.2  # a human-sized, shifted copy: only directions count
    return q, kp, sk


def test_arm_scaled_targets_keep_directions_and_robot_lengths():
    human = np.array(
        [
            [0, 0.2, 0],
            [0, 0.2, -0.3],
            [0.25, 0.2, -0.3],
            [0, -0.2, 0],
            [0, -0.2, 0],
            [0, -0.2, -0.25],
        ],
        dtype=float,
    )  # the right upper arm has zero length
    shoulders = np.array([[0.0, 0.1, 0.1], [0.0, -0.1, 0.1]])
    out = arm_scaled_targets(human, shoulders, np.array([0.1, 0.05, 0.1, 0.05]))
    np.testing.assert_allclose(out[0], shoulders[0])
    np.testing.assert_allclose(out[1], [0.0, 0.1, 0.0])
    np.testing.assert_allclose(out[2], [0.05, 0.1, 0.0])
    np.testing.assert_allclose(out[4], [0.0, -0.1, 0.0])  # no direction: straight down
    np.testing.assert_allclose(out[5], [0.0, -0.1, -0.05])


@pytest.mark.parametrize("name", ["nao", "baxter"])
def test_tracks_reachable_targets_within_limits(name):
    robot = load_robot(name)
    q_true, kp, sk = smooth_reachable(robot)
    ik = MinkIK(robot, iterations=5)
    q = ik(sk)
    lim = robot.limits
    assert (q >= lim[:, 0] - 1e-6).all() and (q <= lim[:, 1] + 1e-6).all()
    reward = phase2_reward(kp, robot.keypoints(q))
    assert float(reward[5:].mean()) > 0.97  # after the first frames from rest
    info = ik.info()
    assert info["tracking_err_m_mean"] < 0.05 * float(ik.lengths.mean())


def test_warm_start_and_reset():
    robot = load_robot("nao")
    _, _, sk = smooth_reachable(robot, waypoints=2, per_segment=6)
    ik = MinkIK(robot, iterations=1)
    first = ik(sk)
    again = ik(sk[:1])  # continues from the last frame's solution
    assert not torch.allclose(again[0], first[0])
    ik.reset()
    np.testing.assert_allclose(ik(sk[:1])[0].numpy(), first[0].numpy(), atol=1e-6)


def test_a_user_robot_folder_with_a_turned_raised_torso(toy_robot_dir):
    robot = load_robot(toy_robot_dir)
    _, kp, sk = smooth_reachable(robot, seed=2)
    ik = MinkIK(robot, iterations=5)
    q = ik(sk)
    lim = robot.limits
    assert (q >= lim[:, 0] - 1e-6).all() and (q <= lim[:, 1] + 1e-6).all()
    assert float(phase2_reward(kp, robot.keypoints(q))[5:].mean()) > 0.97


def test_reseeded_ik_restarts_a_lost_arm_from_the_closed_form():
    from c3po.baselines.ik import ReseededIK

    robot = load_robot("nao")
    q_true, kp, sk = smooth_reachable(robot, waypoints=8, per_segment=1, seed=3)  # a jump a frame
    plain = MinkIK(robot, iterations=1)
    reseeded = ReseededIK(robot, iterations=1)
    plain_reward = phase2_reward(kp, robot.keypoints(plain(sk)))
    reseeded_reward = phase2_reward(kp, robot.keypoints(reseeded(sk)))
    assert reseeded.info()["restarts"] > 0
    assert float(plain_reward[1:].mean()) < 0.9  # one QP step a frame lags the jumps
    assert float(reseeded_reward[1:].mean()) > 0.95  # the closed form solves them exactly
    reseeded.reset()
    assert reseeded.info()["restarts"] == 0


def test_reseeded_ik_is_plain_ik_while_ik_tracks():
    from c3po.baselines.ik import ReseededIK

    robot = load_robot("nao")
    _, _, sk = smooth_reachable(robot, seed=1)
    plain = MinkIK(robot, iterations=5)
    reseeded = ReseededIK(robot, iterations=5)
    expected, got = plain(sk), reseeded(sk)
    assert reseeded.info()["restarts"] == 0
    torch.testing.assert_close(got, expected)
