"""Objectives: the phase-2 arm-direction reward, value estimators and the phase-3 reward.

The value estimators (:mod:`c3po.objectives.value`) import TorchRL and load on first use; their
names (:data:`ESTIMATOR_NAMES`) come from the TorchRL-free :mod:`c3po.objectives.names`.
"""

from c3po.objectives.names import ESTIMATOR_NAMES, TAIL_MODES, parse_value_shortcut
from c3po.objectives.reward import (
    arm_keypoints,
    arm_skeleton,
    arm_vectors,
    phase2_reward,
    segment_angles,
    skeleton_reward,
)
from c3po.objectives.teaching import TEACHING_REWARDS, teaching_error, teaching_reward

_LAZY = {  # name -> module, imported on first access
    "ESTIMATORS": "c3po.objectives.value",
    "NStepMCEstimator": "c3po.objectives.value",
    "VALID_KEY": "c3po.objectives.value",
    "configure_estimator": "c3po.objectives.value",
    "make_value_estimator": "c3po.objectives.value",
    "nstep_mc_return": "c3po.objectives.value",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ESTIMATORS",
    "ESTIMATOR_NAMES",
    "NStepMCEstimator",
    "TAIL_MODES",
    "TEACHING_REWARDS",
    "VALID_KEY",
    "arm_keypoints",
    "arm_skeleton",
    "arm_vectors",
    "configure_estimator",
    "make_value_estimator",
    "nstep_mc_return",
    "parse_value_shortcut",
    "phase2_reward",
    "segment_angles",
    "skeleton_reward",
    "teaching_error",
    "teaching_reward",
]
