"""Non-learned retargeting methods behind one interface: analytic NAO/Pepper, mink IK, the oracle.

``make_method(name, robot)`` builds any of them; the learned policy implements the same
:class:`~c3po.baselines.base.Method` interface so one evaluation scores all methods.
"""

from __future__ import annotations

from typing import Any

from c3po.baselines.base import Method

METHODS: tuple[str, ...] = ("analytic", "ik", "oracle")


def make_method(name: str, robot: Any, **kwargs: Any) -> Method:
    """A baseline :class:`Method` by name (``analytic``, ``ik`` or ``oracle``) for ``robot``."""
    from c3po.errors import C3POError

    if name == "analytic":
        from c3po.baselines.analytic import AnalyticSolver

        return AnalyticSolver.for_robot(robot, **kwargs)
    if name == "ik":
        from c3po.baselines.ik import MinkIK

        return MinkIK(robot, **kwargs)
    if name == "oracle":
        from c3po.baselines.oracle import Oracle

        return Oracle(robot, **kwargs)
    raise C3POError(f"--method: unknown method {name!r} (have {', '.join(METHODS)}, policy)")


__all__ = ["METHODS", "Method", "make_method"]
