import math

import torch

from c3po.objectives import phase2_reward, segment_angles


def _kp(upper_l, lower_l, upper_r, lower_r):
    ls = torch.tensor([0.0, 0.2, 0.0])
    rs = torch.tensor([0.0, -0.2, 0.0])
    le = ls + torch.tensor(upper_l)
    lw = le + torch.tensor(lower_l)
    re = rs + torch.tensor(upper_r)
    rw = re + torch.tensor(lower_r)
    return torch.stack([ls, le, lw, rs, re, rw])


def test_identical_directions_score_one_regardless_of_length():
    a = _kp([0.3, 0, 0], [0, 0, -0.2], [0, -0.3, 0], [0.1, 0, 0])
    b = _kp([0.1, 0, 0], [0, 0, -0.5], [0, -0.05, 0], [2.0, 0, 0])
    assert torch.allclose(phase2_reward(a, b), torch.tensor(1.0), atol=1e-6)


def test_known_angles():
    a = _kp([1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0])
    b = _kp([0, 1.0, 0], [-1.0, 0, 0], [1.0, 1.0, 0], [1.0, 0, 0])
    ang = segment_angles(a, b)
    expected = torch.tensor([math.pi / 2, math.pi, math.pi / 4, 0.0])
    assert torch.allclose(ang, expected, atol=1e-5)
    r = phase2_reward(a, b)
    assert torch.allclose(r, torch.exp(-2 * expected).mean(), atol=1e-5)


def test_zero_length_segment_gives_finite_reward_and_gradient():
    a = _kp([0, 0, 0], [0, 0, -0.2], [0, -0.3, 0], [0.1, 0, 0])
    b = _kp([0.1, 0, 0], [0, 0, 0], [0, -0.05, 0], [2.0, 0, 0]).requires_grad_(True)
    r = phase2_reward(a, b)
    r.backward()
    assert torch.isfinite(r) and torch.isfinite(b.grad).all()
    assert torch.allclose(segment_angles(a, b)[:2], torch.full((2,), math.pi / 2))


def test_batched_shapes():
    kp = torch.randn(7, 3, 6, 3)
    assert phase2_reward(kp, kp).shape == (7, 3)
    assert torch.allclose(phase2_reward(kp, kp), torch.ones(7, 3), atol=1e-5)


def test_skeleton_helpers_pick_and_place_the_arm_joints():
    from c3po.data.skeleton import ARM_KEYPOINTS
    from c3po.objectives import arm_keypoints, arm_skeleton, skeleton_reward

    gen = torch.Generator().manual_seed(0)
    skeletons = torch.randn(4, 25, 3, generator=gen)
    kp = arm_keypoints(skeletons)
    assert kp.shape == (4, 6, 3)
    assert torch.equal(kp[:, 2], skeletons[:, ARM_KEYPOINTS[2]])  # LW is WristLeft
    placed = arm_skeleton(kp)
    assert placed.shape == (4, 25, 3) and placed.dtype == kp.dtype
    assert torch.equal(arm_keypoints(placed), kp)
    others = [j for j in range(25) if j not in ARM_KEYPOINTS]
    assert placed[:, others].abs().sum() == 0
    robot_kp = torch.randn(4, 6, 3, generator=gen)
    torch.testing.assert_close(skeleton_reward(skeletons, robot_kp), phase2_reward(kp, robot_kp))
    assert skeleton_reward(placed, kp).min() > 1.0 - 1e-6  # a skeleton matches its own arms


def test_skeleton_helpers_reject_wrong_shapes():
    import pytest

    from c3po.objectives import arm_keypoints, arm_skeleton

    with pytest.raises(ValueError, match=r"\[\.\.\., 25, 3\]"):
        arm_keypoints(torch.zeros(4, 6, 3))
    with pytest.raises(ValueError, match=r"\[\.\.\., 6, 3\]"):
        arm_skeleton(torch.zeros(4, 25, 3))
