"""The phase-2 arm-direction reward (paper Eq. 6-7).

Both the skeleton and the robot are reduced to six arm keypoints in the torso frame, ordered
LS, LE, LW, RS, RE, RW. Four segments are compared by direction only:
upper-left (LE - LS), lower-left (LW - LE), upper-right (RE - RS), lower-right (RW - RE).
``delta_i = arccos(clip(cos(a_i, b_i), -1, 1))`` and ``r = mean_i exp(-2 delta_i)`` in [0, 1].
"""

from __future__ import annotations

import torch

SEGMENTS: tuple[str, ...] = ("upper_left", "lower_left", "upper_right", "lower_right")
# (base, tip) keypoint indices of each segment, in the order of SEGMENTS.
SEGMENT_KEYPOINTS: tuple[tuple[int, int], ...] = ((0, 1), (1, 2), (3, 4), (4, 5))
_BASES = [b for b, _ in SEGMENT_KEYPOINTS]
_TIPS = [t for _, t in SEGMENT_KEYPOINTS]
_EPS = 1e-20  # inside the square root: an angle floor of 1e-10 rad * |a||b|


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
