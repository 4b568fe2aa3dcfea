"""Objectives: the phase-2 arm-direction reward, value estimators and the phase-3 reward.

The reward, the teaching reward and the value estimators (:mod:`c3po.objectives.value`, which
imports TorchRL) load on first use; the estimators' names (:data:`ESTIMATOR_NAMES`) come from
the torch-free :mod:`c3po.objectives.names`, so reading a recipe imports no torch.
"""

from c3po.objectives.names import ESTIMATOR_NAMES, TAIL_MODES, parse_value_shortcut

_LAZY = {  # name -> module, imported on first access (torch, TorchRL)
    **dict.fromkeys(
        ("arm_keypoints", "arm_skeleton", "arm_vectors", "phase2_reward", "segment_angles",
         "skeleton_reward"),
        "c3po.objectives.reward",
    ),
    **dict.fromkeys(
        ("TEACHING_REWARDS", "teaching_error", "teaching_reward"), "c3po.objectives.teaching"
    ),
    **dict.fromkeys(
        ("ESTIMATORS", "NStepMCEstimator", "VALID_KEY", "configure_estimator",
         "make_value_estimator", "nstep_mc_return"),
        "c3po.objectives.value",
    ),
}  # fmt: skip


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
