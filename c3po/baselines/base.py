"""The one interface every retargeting method implements, so one evaluation scores them all.

A :class:`Method` maps a sequence of aligned skeleton frames ``[T, 25, 3]`` (torso frame of
paper Eq. 4-5, in temporal order) to joint commands ``[T, n]`` in the robot's command order.
Stateful methods (warm-started IK, the analytic solver's memory of the last elbow yaw, a
recurrent or low-pass policy) carry state from one call to the next until :meth:`reset`, so a
long sequence may be fed in chunks.
"""

from __future__ import annotations

import abc
from typing import Any

import torch


class Method(abc.ABC):
    """A retargeting method: aligned skeletons ``[T, 25, 3]`` -> joint commands ``[T, n]``.

    Attributes:
        name: short identifier used in tables and JSON (``analytic``, ``ik``, ``oracle``, ...).
        robot: the :class:`c3po.robots.Robot` the commands are for.
        sequential: True when a frame's output depends on earlier frames (warm start); the
            evaluation then times it frame by frame, as it would run live.
    """

    name: str = "method"
    sequential: bool = False

    def __init__(self, robot: Any) -> None:
        self.robot = robot

    def reset(self) -> None:
        """Forget all state carried between frames (start of a new, unrelated sequence)."""
        return None

    @abc.abstractmethod
    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        """Joint commands ``[T, n]`` (float32, within limits) for skeletons ``[T, 25, 3]``."""

    def __call__(self, skeletons: torch.Tensor) -> torch.Tensor:
        x = torch.as_tensor(skeletons, dtype=torch.float32)
        if x.ndim == 2:
            return self.solve(x.unsqueeze(0))[0]
        if x.ndim != 3 or x.shape[-2:] != (25, 3):
            raise ValueError(f"skeletons must be [T, 25, 3], got {list(x.shape)}")
        return self.solve(x)

    def info(self) -> dict[str, Any]:
        """Method-specific figures gathered during the last calls (e.g. convergence); may be empty."""
        return {}
