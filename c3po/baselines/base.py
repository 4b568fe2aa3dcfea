"""The one interface every retargeting method implements, so one evaluation scores them all.

A :class:`Method` maps a sequence of aligned skeleton frames ``[T, 25, 3]`` (torso frame of
paper Eq. 4-5, in temporal order) to joint commands ``[T, n]`` in the robot's command order.
Stateful methods (warm-started IK, the analytic solver's memory of the last elbow yaw, a
recurrent or low-pass policy) carry state from one call to the next until :meth:`reset`, so a
long sequence may be fed in chunks.

Closed-loop methods
-------------------
A method whose command depends on the robot's measured state declares ``closed_loop = True``
(a class or instance attribute) and implements :meth:`Method.act`: one skeleton frame
``[25, 3]`` and the measured joint state ``q [n]`` -> the command ``[n]``. The evaluation
(:func:`c3po.evaluate.scoring.rollout`) then plays it frame by frame through the simulator
(servo or kinematic) instead of calling :meth:`Method.solve` on the whole sequence:

- ``q`` is the joint state of the simulated robot when the frame arrives, i.e. the pose
  reached by the previous command (50 ms earlier);
- start: for the first frame after :meth:`reset` there is no measurement yet and ``q`` is the
  robot's rest pose (``robot.rest``); the simulated robot is then placed at rest at that first
  command, as :func:`~c3po.evaluate.scoring.play` places it at the first command of an open-loop
  method, so no method is scored against an arbitrary start pose;
- the evaluation plays its test frames as one continuous stream, as for every other method: the
  method is reset once before the first frame, and the simulator and the method's state carry
  over scene boundaries (the robot sees the next scene's first frame as a jump, like the servo
  of an open-loop method does).

The evaluation never calls ``solve`` on a closed-loop method; it may still implement one (an
open-loop fallback) or raise.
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
        closed_loop: True when the command depends on the measured joint state: the
            evaluation calls :meth:`act` frame by frame with the simulated robot's state (see
            the module docstring for the start convention).
    """

    name: str = "method"
    sequential: bool = False
    #: True when the method implements :meth:`act` and needs the measured joint state.
    closed_loop: bool = False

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

    def act(self, skeleton: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """The command ``[n]`` for one aligned skeleton ``[25, 3]`` given the measured joint
        state ``q [n]`` (the pose reached by the previous command; the rest pose at the first
        frame after :meth:`reset`). Only closed-loop methods implement it."""
        raise NotImplementedError(f"{type(self).__name__} is not a closed-loop method")

    def info(self) -> dict[str, Any]:
        """Method-specific figures gathered during the last calls (e.g. convergence); may be empty."""
        return {}
