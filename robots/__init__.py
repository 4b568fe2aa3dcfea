"""Robots: one self-contained folder per robot (MJCF, robot.yaml, reference motions) and the loader.

``load_robot(name_or_path)`` returns a :class:`Robot` with names, limits, batched torch kinematics
(``keypoints``), MuJoCo / dm_control models and a batched servo simulator (docs/robots.md).
"""

import os
import sys

# MuJoCo picks its OpenGL backend once, when it is first imported. A Linux machine without a
# display can only render offscreen through EGL, so make that the default there (an explicit
# MUJOCO_GL always wins).
if (
    sys.platform.startswith("linux")
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")

from c3po.robots.robot import Robot, list_robots, load_robot  # noqa: E402
from c3po.robots.sim import RobotSim, step_response  # noqa: E402
from c3po.robots.spec import RobotSpec  # noqa: E402

__all__ = ["Robot", "RobotSim", "RobotSpec", "list_robots", "load_robot", "step_response"]
