"""How noisy the skeleton stream is: the actor's input ``sensor_noise`` (``phase2.model.noise_input``).

A Kinect's skeleton shakes from frame to frame; a motion-capture file's does not. The actor with
a solver prior learns to smooth a noisy sensor's commands and to lead the servo's lag on clean
ones, two opposite corrections, and without this input it cannot tell which stream it is
given. The estimate is causal and needs no label: the median, over the last :data:`WINDOW`
frames, of the arm keypoints' third difference (the mean over the six keypoints of
``|x_t - 3 x_{t-1} + 3 x_{t-2} - x_{t-3}|``, in cm). Human motion at 30 Hz is smooth to the
third difference (HDM05 and CMU clips: a median 0.6-1.1 cm per recording, 2 cm at most), a
Kinect's jitter is not (the virtual Kinect on the same clips: 4.4-9.7 cm); a window of a second
rides over the spike of a cut between recordings. The input is its natural log, floored at
:data:`FLOOR_CM`.

:class:`SensorNoise` keeps the stream's last frames between calls, so the deployed policy, the
direct-gradient trainer (one estimator per scene, from the scene's first frame) and a robot's
computer (the ONNX file's ``sensor_noise`` input) compute the same values.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from c3po.objectives.reward import arm_keypoints

#: The key of the estimate ``[..., 1]`` in the actor's tensordict.
NOISE_KEY = "sensor_noise"
#: Frames of third differences the median runs over (one second at 30 Hz).
WINDOW = 30
#: The smallest estimate (cm): a still or a synthetic, noise-free stream reads this.
FLOOR_CM = 0.1
_ORDER = 3  # the third difference: smooth motion's is small, jitter's is not


def third_difference_cm(keypoints: np.ndarray) -> np.ndarray:
    """``[T - 3]``: the mean over the keypoints of the third difference's length (cm) of arm
    keypoints ``[T, 6, 3]`` (metres)."""
    return 100.0 * np.linalg.norm(np.diff(keypoints, n=_ORDER, axis=0), axis=-1).mean(-1)


class SensorNoise:
    """The causal noise estimate of one skeleton stream (see the module docstring).

    ``estimator(skeletons [T, 25, 3])`` -> ``[T, 1]``: for each frame, ``log(max(FLOOR_CM,
    median of the last WINDOW third differences))``, the frames of earlier calls counted until
    :meth:`reset`; until a stream has four frames the estimate is the floor.
    """

    def __init__(self, window: int = WINDOW) -> None:
        if window < 1:
            raise ValueError(f"window: expected at least 1 frame, got {window}")
        self.window = int(window)
        self.reset()

    def reset(self) -> None:
        """Start a new stream."""
        self._keypoints = np.zeros((0, 6, 3))  # the last 3 frames' arm keypoints
        self._differences = np.zeros(0)  # the last window - 1 third differences

    def __call__(self, skeletons: torch.Tensor) -> torch.Tensor:
        x = torch.as_tensor(skeletons, dtype=torch.float32)
        if x.ndim != 3 or tuple(x.shape[1:]) != (25, 3):
            raise ValueError(f"skeletons must be [T, 25, 3], got {list(x.shape)}")
        steps = len(x)
        kp = np.concatenate([self._keypoints, arm_keypoints(x).double().numpy()])
        new = third_difference_cm(kp) if len(kp) > _ORDER else np.zeros(0)
        # the frames of this call without a third difference yet (the stream's first three)
        pending = steps - len(new)
        history = np.concatenate([self._differences, new])
        estimate = np.full(steps, FLOOR_CM)
        if len(new):
            padded = np.concatenate([np.full(self.window - 1, np.nan), history])
            windows = np.lib.stride_tricks.sliding_window_view(padded, self.window)[-len(new) :]
            estimate[pending:] = np.maximum(np.nanmedian(windows, axis=1), FLOOR_CM)
        self._keypoints = kp[-_ORDER:]
        self._differences = history[-(self.window - 1) :] if self.window > 1 else history[:0]
        return torch.from_numpy(np.log(estimate)).float()[:, None]


def noise_ramp(log_cm: torch.Tensor, level_cm: float) -> torch.Tensor:
    """0 where the estimate ``log_cm`` (log cm) is below ``level_cm``, 1 from twice ``level_cm``
    on, linear in the log between: how much of a noisy-stream behaviour a stream gets (the gated
    correction, the switched solver prior)."""
    return ((log_cm - math.log(level_cm)) / math.log(2.0)).clamp(0.0, 1.0)


def scene_noise(
    skeletons: torch.Tensor, scene: torch.Tensor, frame: torch.Tensor, window: int = WINDOW
) -> torch.Tensor:
    """The estimate ``[F, 1]`` for training frames ``[F, 25, 3]`` in any order: one
    :class:`SensorNoise` per scene, run over its frames in order from the scene's first."""
    order = torch.as_tensor(np.lexsort((frame.numpy(), scene.numpy())), dtype=torch.int64)
    bounds = torch.nonzero(scene[order][1:] != scene[order][:-1])[:, 0] + 1
    out = torch.empty(len(skeletons), 1)
    estimator = SensorNoise(window)
    for rows in torch.tensor_split(order, bounds):
        estimator.reset()
        out[rows] = estimator(skeletons[rows])
    return out
