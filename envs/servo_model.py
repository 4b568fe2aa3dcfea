"""A differentiable torch model of the servo simulation (``RobotSim(sim="servo")``).

The MuJoCo servo (``robots/sim.py``) closes a fraction ``servo.response`` (about two thirds)
of a small commanded error per 50 ms control step and never moves a joint faster than its
velocity limit. :func:`servo_step` is that behaviour in one line,

    q' = q + clip(response * (clamp(cmd) - q), -v dt, v dt),

differentiable almost everywhere, so the direct-gradient actor can be trained through the lag
by backpropagation through time (``phase2.direct.window``). It ignores gravity sag and the
physics of the position actuators; the tests bound its error against the simulator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from c3po.data.skeleton import CONTROL_DT

if TYPE_CHECKING:
    from c3po.robots.robot import Robot


class ServoModel(torch.nn.Module):
    """``forward(q, cmd)`` -> the joint state one control step after commanding ``cmd``."""

    def __init__(self, robot: Robot) -> None:
        super().__init__()
        self.response = float(robot.spec.servo.response)
        self.register_buffer("max_delta", robot.velocity_limits.float() * CONTROL_DT)
        self.register_buffer("low", robot.limits[:, 0].float().clone())
        self.register_buffer("high", robot.limits[:, 1].float().clone())

    def forward(self, q: torch.Tensor, cmd: torch.Tensor) -> torch.Tensor:
        cmd = torch.minimum(torch.maximum(cmd, self.low), self.high)
        step = self.response * (cmd - q)
        return q + torch.maximum(torch.minimum(step, self.max_delta), -self.max_delta)
