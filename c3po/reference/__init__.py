"""Reference motions of a robot, and Phase 1's robot-motion data built from them.

The robot itself (:mod:`c3po.robots`) knows its kinematics and simulation; this package builds
what the phases need from canonical human motions (docs/robots.md, "Reference motions"):

- :func:`reference_keyframes`: the keyframes of ``motions.yaml``, and for every class it lacks
  keyframes fitted automatically to the canonical human motion (cached per robot);
- :func:`reference_recordings`: those keyframes played through the servo model at 20 Hz;
- :func:`reference_dataset`: the recordings cycled and noised into Phase-1 training data (paper
  Sec. IV-B).

Modules: :mod:`c3po.reference.keyframes` (playback, augmentation, automatic keyframes, the
``motions.yaml`` writer) and :mod:`c3po.reference.fitting` (the direction fit, also used by the
oracle baseline).
"""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING

import numpy as np
import torch

from c3po.data.skeleton import CLASSES
from c3po.reference.keyframes import augment, auto_keyframes, record_keyframes
from c3po.robots.spec import MotionsSpec

if TYPE_CHECKING:
    from c3po.robots import Robot

__all__ = ["reference_dataset", "reference_keyframes", "reference_recordings"]

# Keyframes per loaded robot: fitting the missing classes takes seconds, and load_robot returns
# the same Robot until a file of its folder changes, so the cache follows edits too.
_KEYFRAMES: weakref.WeakKeyDictionary[Robot, MotionsSpec] = weakref.WeakKeyDictionary()


def reference_keyframes(robot: Robot) -> MotionsSpec:
    """The robot's keyframes for the six classes: those of ``motions.yaml``, and for every class
    it lacks (all of them without the file) keyframes generated automatically (cached)."""
    cached = _KEYFRAMES.get(robot)
    if cached is not None:
        return cached
    given = robot.motions.classes if robot.motions is not None else {}
    missing = [c for c in CLASSES if c not in given]
    spec = robot.motions
    if missing:
        auto = auto_keyframes(robot, classes=missing)
        if spec is None:
            spec = auto
        else:
            merged = {c: given.get(c) or auto.classes[c] for c in CLASSES}
            spec = MotionsSpec(path=spec.path, rest=spec.rest, classes=merged)
    _KEYFRAMES[robot] = spec
    return spec


def reference_recordings(robot: Robot) -> dict[str, np.ndarray]:
    """Per class, the keyframes played through the servo model at 20 Hz: ``[T, n]`` rad."""
    return record_keyframes(robot, reference_keyframes(robot))


def reference_dataset(
    robot: Robot,
    frames_per_class: int = 20000,
    noise: str = "gaussian",
    scale: float = 0.05,
    seed: int = 0,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Phase-1 data: recordings cycled to ``frames_per_class`` frames with noise (paper Sec. IV-B).

    Returns ``(q [M, n] float32, class ids [M] int64)`` with ids indexing
    ``c3po.data.skeleton.CLASSES``; hands get no noise; everything is clamped to the limits.
    """
    return augment(robot, reference_recordings(robot), frames_per_class, noise, scale, seed)
