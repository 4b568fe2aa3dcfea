"""Robots: one self-contained folder per robot (MJCF, robot.yaml, reference motions) and the loader.

``load_robot(name_or_path)`` returns a :class:`Robot` with names, limits, batched torch kinematics
(``keypoints``), MuJoCo / dm_control models and a batched servo simulator (SPEC 4).
"""

from c3po.robots.robot import Robot, list_robots, load_robot
from c3po.robots.sim import RobotSim, step_response
from c3po.robots.spec import RobotSpec

__all__ = ["Robot", "RobotSim", "RobotSpec", "list_robots", "load_robot", "step_response"]
