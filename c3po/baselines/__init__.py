"""Non-learned retargeting methods behind one interface: analytic NAO/Pepper, mink IK (and IK
that restarts from the closed form), the oracle.

``make_method(name, robot, **options)`` builds any of them with its own options. The learned
policy implements the same :class:`~c3po.baselines.base.Method` interface so one evaluation
scores all methods; the registry of everything ``c3po eval`` / ``c3po compare`` can run (these
baselines, the policy, plugins) is :mod:`c3po.evaluate.methods`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from c3po.baselines.base import Method


def _analytic(robot: Any, **kwargs: Any) -> Method:
    from c3po.baselines.analytic import AnalyticSolver

    return AnalyticSolver.for_robot(robot, **kwargs)


def _ik(robot: Any, **kwargs: Any) -> Method:
    from c3po.baselines.ik import MinkIK

    return MinkIK(robot, **kwargs)


def _ik_reseeded(robot: Any, **kwargs: Any) -> Method:
    from c3po.baselines.ik import ReseededIK

    return ReseededIK(robot, **kwargs)


def _oracle(robot: Any, **kwargs: Any) -> Method:
    from c3po.baselines.oracle import Oracle

    return Oracle(robot, **kwargs)


_CONSTRUCTORS: dict[str, Callable[..., Method]] = {
    "analytic": _analytic,
    "ik": _ik,
    "ik_reseeded": _ik_reseeded,
    "oracle": _oracle,
}
#: The baselines' names, in the order tables show them.
METHODS: tuple[str, ...] = tuple(_CONSTRUCTORS)


def make_method(name: str, robot: Any, **kwargs: Any) -> Method:
    """A baseline :class:`Method` by name (``analytic``, ``ik``, ``ik_reseeded`` or ``oracle``)
    for ``robot``; ``kwargs`` go to its constructor (e.g. ``MinkIK(iterations=...)``)."""
    from c3po.utils.errors import C3POError

    if name not in _CONSTRUCTORS:
        raise C3POError(f"unknown baseline {name!r} (have {', '.join(METHODS)})")
    return _CONSTRUCTORS[name](robot, **kwargs)


__all__ = ["METHODS", "Method", "make_method"]
