"""Robots: one self-contained folder per robot (MJCF, robot.yaml, reference motions) and the loader.

``load_robot(name_or_path)`` returns a :class:`Robot` with names, limits, batched torch kinematics
(``keypoints``), MuJoCo / dm_control models and a batched servo simulator (docs/robots.md). A
packaged robot's name is accepted in any case (``NAO``). The names below load on first use, so
checking a robot name (:mod:`c3po.robots.names`) imports neither torch nor MuJoCo.
"""

import importlib
import os
import sys
from typing import Any

# MuJoCo picks its OpenGL backend once, when it is first imported. A Linux machine without a
# display can only render offscreen through EGL, so make that the default there (an explicit
# MUJOCO_GL always wins).
if (
    sys.platform.startswith("linux")
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")

_EXPORTS = {
    "Robot": "robot", "load_robot": "robot",
    "list_robots": "names", "resolve_robot_yaml": "names", "check_robot": "names",
    "RobotSim": "sim", "step_response": "sim",
    "RobotSpec": "spec",
}  # fmt: skip

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
