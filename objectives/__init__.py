"""Objectives: the phase-2 arm-direction reward, value estimators and the phase-3 reward."""

from c3po.objectives.reward import (
    arm_keypoints,
    arm_skeleton,
    arm_vectors,
    phase2_reward,
    segment_angles,
    skeleton_reward,
)

__all__ = [
    "arm_keypoints", "arm_skeleton", "arm_vectors", "phase2_reward", "segment_angles",
    "skeleton_reward",
]  # fmt: skip
