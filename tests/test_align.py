"""Alignment to the torso frame: invariants, invariance to camera pose, no mirroring, torch twin."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from skeleton_fixtures import FACING_CAMERA, standing_pose

from c3po.data.align import align, align_torch, torso_rotation
from c3po.data.skeleton import JOINT

LS, RS = JOINT["ShoulderLeft"], JOINT["ShoulderRight"]
SB, SM = JOINT["SpineBase"], JOINT["SpineMid"]


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    q *= np.sign(np.diagonal(r, axis1=-2, axis2=-1))[:, None, :]
    q[np.linalg.det(q) < 0, :, 0] *= -1  # proper rotations only
    return q


def _random_skeletons(rng: np.random.Generator, n: int) -> np.ndarray:
    """Perturbed poses (spine not perpendicular to the shoulders), randomly placed in space."""
    poses = standing_pose() + rng.normal(scale=0.05, size=(n, 25, 3))
    rot = _random_rotations(rng, n)
    return poses @ rot.transpose(0, 2, 1) + rng.uniform(-3, 3, size=(n, 1, 3))


def test_torso_frame_invariants():
    rng = np.random.default_rng(0)
    joints = _random_skeletons(rng, 256)
    rot = torso_rotation(joints)
    np.testing.assert_allclose(
        rot.transpose(0, 2, 1) @ rot, np.broadcast_to(np.eye(3), rot.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    a = align(joints)
    np.testing.assert_allclose(a[:, SM], 0.0, atol=1e-12)  # torso at the origin
    shoulder_line = a[:, LS] - a[:, RS]
    np.testing.assert_allclose(shoulder_line[:, [0, 2]], 0.0, atol=1e-12)  # on the y axis
    assert (shoulder_line[:, 1] > 0).all()  # left shoulder on +y
    spine = a[:, SB]
    np.testing.assert_allclose(spine[:, 0], 0.0, atol=1e-12)  # spine in the y-z plane
    assert (spine[:, 2] < 0).all()  # z up: the pelvis is below the torso
    # a rigid motion: all distances are kept (no scaling)
    d_in = np.linalg.norm(joints[:, :, None] - joints[:, None], axis=-1)
    d_out = np.linalg.norm(a[:, :, None] - a[:, None], axis=-1)
    np.testing.assert_allclose(d_out, d_in, atol=1e-12)


def test_invariant_to_camera_rotation_and_translation():
    rng = np.random.default_rng(1)
    joints = _random_skeletons(rng, 64)
    rot = _random_rotations(rng, 64)
    moved = joints @ rot.transpose(0, 2, 1) + rng.uniform(-5, 5, size=(64, 1, 3))
    np.testing.assert_allclose(align(moved), align(joints), atol=1e-10)


def test_recovers_the_torso_pose_exactly():
    pose = standing_pose()  # spine perpendicular to the shoulders: the frame is the pose's own
    cam = pose @ FACING_CAMERA.T + [0.3, -0.2, 2.8]
    np.testing.assert_allclose(align(cam), pose, atol=1e-12)


def test_left_and_right_are_not_mirrored():
    """A performer facing the sensor raises the left arm and points forward with the right."""
    pose = standing_pose()
    ls, rs = pose[LS], pose[RS]
    pose[JOINT["ElbowLeft"]] = ls + [0, 0.02, 0.28]
    pose[JOINT["WristLeft"]] = ls + [0, 0.03, 0.52]
    pose[JOINT["ElbowRight"]] = rs + [0.28, 0, 0]
    pose[JOINT["WristRight"]] = rs + [0.52, 0, 0]
    cam = pose @ FACING_CAMERA.T + [0.0, 0.1, 3.0]
    # In camera space the performer's left is the sensor's right (-X) and forward is -Z.
    assert cam[JOINT["WristLeft"], 0] < cam[JOINT["WristRight"], 0]
    a = align(cam)
    lw, rw = a[JOINT["WristLeft"]], a[JOINT["WristRight"]]
    assert lw[1] > 0.15 and lw[2] > 0.6  # left wrist: left side, raised
    assert rw[1] < -0.15 and rw[0] > 0.5  # right wrist: right side, forward
    # A mirrored copy of the scene (a reflection, e.g. X -> -X) must not align to the same pose.
    mirrored = cam * [-1, 1, 1]
    assert not np.allclose(align(mirrored), a, atol=1e-3)


def test_degenerate_frame_is_finite():
    pose = np.zeros((2, 25, 3))  # every joint at one point
    assert np.isfinite(align(pose)).all()
    assert np.isfinite(torso_rotation(pose)).all()
    t = torch.zeros(2, 25, 3, requires_grad=True)
    align_torch(t).sum().backward()
    assert torch.isfinite(t.grad).all()


def test_torch_twin_matches_and_is_differentiable():
    rng = np.random.default_rng(2)
    joints = _random_skeletons(rng, 8).reshape(2, 4, 25, 3)  # any batch shape
    t = torch.tensor(joints, requires_grad=True)
    out = align_torch(t)
    assert isinstance(out, torch.Tensor) and out.shape == (2, 4, 25, 3)
    np.testing.assert_allclose(out.detach().numpy(), align(joints), atol=1e-12)
    out.square().sum().backward()
    assert torch.isfinite(t.grad).all()
    f32 = align(joints.astype(np.float32))
    assert f32.dtype == np.float32
    np.testing.assert_allclose(align_torch(joints).numpy(), align(joints), atol=1e-12)


@pytest.mark.parametrize("shape", [(25, 3), (3, 25, 3)])
def test_shapes(shape):
    joints = np.random.default_rng(3).normal(size=shape)
    assert align(joints).shape == shape
    assert torso_rotation(joints).shape == shape[:-2] + (3, 3)
