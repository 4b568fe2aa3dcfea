"""The phase-2 arm-direction reward (paper Eq. 6-7).

Both the skeleton and the robot are reduced to six arm keypoints in the torso frame, ordered
LS, LE, LW, RS, RE, RW. Four segments are compared by direction only:
upper-left (LE - LS), lower-left (LW - LE), upper-right (RE - RS), lower-right (RW - RE).
``delta_i = arccos(clip(cos(a_i, b_i), -1, 1))`` and ``r = mean_i exp(-2 delta_i)`` in [0, 1].

:func:`skeleton_reward` takes the 25-joint skeleton itself; :func:`arm_keypoints` and
:func:`arm_skeleton` convert between skeletons and the six keypoints, so no caller slices the
joint indices itself.
"""

from __future__ import annotations

import torch

from c3po.data.skeleton import ARM_KEYPOINTS, NUM_JOINTS

SEGMENTS: tuple[str, ...] = ("upper_left", "lower_left", "upper_right", "lower_right")
# (base, tip) keypoint indices of each segment, in the order of SEGMENTS.
SEGMENT_KEYPOINTS: tuple[tuple[int, int], ...] = ((0, 1), (1, 2), (3, 4), (4, 5))
_BASES = [b for b, _ in SEGMENT_KEYPOINTS]
_TIPS = [t for _, t in SEGMENT_KEYPOINTS]
_EPS = 1e-20  # inside the square root: an angle floor of 1e-10 rad * |a||b|
_ARM = list(ARM_KEYPOINTS)


def arm_keypoints(skeleton: torch.Tensor) -> torch.Tensor:
    """The six arm keypoints ``[..., 6, 3]`` (LS, LE, LW, RS, RE, RW) of skeletons ``[..., 25, 3]``.

    Works on numpy arrays as well as tensors."""
    if tuple(skeleton.shape[-2:]) != (NUM_JOINTS, 3):
        raise ValueError(f"expected skeletons [..., 25, 3], got {tuple(skeleton.shape)}")
    return skeleton[..., _ARM, :]


def arm_skeleton(keypoints: torch.Tensor) -> torch.Tensor:
    """Skeletons ``[..., 25, 3]`` holding arm keypoints ``[..., 6, 3]`` at the arm joints.

    The other joints are zero: every retargeting method reads only the arm joints, so this is
    how a keypoint target (e.g. a robot's own pose) is handed to a method that takes skeletons.
    """
    if tuple(keypoints.shape[-2:]) != (6, 3):
        raise ValueError(f"expected keypoints [..., 6, 3], got {tuple(keypoints.shape)}")
    out = keypoints.new_zeros((*keypoints.shape[:-2], NUM_JOINTS, 3))
    out[..., _ARM, :] = keypoints
    return out


def arm_vectors(keypoints: torch.Tensor) -> torch.Tensor:
    """Segment vectors ``[..., 4, 3]`` from keypoints ``[..., 6, 3]`` (order of SEGMENTS).

    Works on numpy arrays as well as tensors."""
    return keypoints[..., _TIPS, :] - keypoints[..., _BASES, :]


def segment_angles(skeleton_kp: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """Angle in radians ``[..., 4]`` between matching skeleton and robot arm segments.

    Computed as ``atan2(|a x b|, a . b)``, which equals ``arccos(clip(cos))`` of Eq. 6 but keeps
    full precision near 0 and pi and has finite gradients everywhere. A zero-length segment on
    either side has no direction and scores 90 degrees, never NaN.
    """
    a = arm_vectors(skeleton_kp)
    b = arm_vectors(robot_kp)
    cross = torch.linalg.cross(a, b, dim=-1)
    sin_term = torch.sqrt((cross * cross).sum(-1) + _EPS)
    return torch.atan2(sin_term, (a * b).sum(-1))


def phase2_reward(skeleton_kp: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """Reward ``[...]`` in [0, 1]: the mean over the four segments of ``exp(-2 delta)``."""
    return torch.exp(-2.0 * segment_angles(skeleton_kp, robot_kp)).mean(-1)


def skeleton_reward(skeleton: torch.Tensor, robot_kp: torch.Tensor) -> torch.Tensor:
    """:func:`phase2_reward` of skeletons ``[..., 25, 3]`` against robot keypoints ``[..., 6, 3]``."""
    return phase2_reward(arm_keypoints(skeleton), robot_kp)
