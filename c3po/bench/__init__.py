"""Benchmarks behind ``c3po bench`` (SPEC 10), one module per area.

Each module defines ``run(quick: bool = False) -> dict[str, float]``: named figures (rates as
medians over repeats, ratios where a baseline exists). Benchmarks are never timed tests.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable

AREAS: tuple[str, ...] = (
    "synth", "data", "robots", "phase1", "env", "phase2", "retarget", "baselines",
)  # fmt: skip


def available() -> dict[str, Callable[..., dict[str, float]]]:
    """The ``run`` function of every benchmark module present, by area name."""
    found = {}
    for area in AREAS:
        try:
            module = importlib.import_module(f"c3po.bench.{area}")
        except ModuleNotFoundError as exc:
            if exc.name == f"c3po.bench.{area}":
                continue
            raise
        found[area] = module.run
    return found


def median_rate(fn: Callable[[], int], repeats: int = 5, warmup: int = 1) -> float:
    """Median over ``repeats`` calls of (items processed / seconds); ``fn`` returns the item count."""
    for _ in range(warmup):
        fn()
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        n = fn()
        rates.append(n / max(time.perf_counter() - start, 1e-12))
    rates.sort()
    return rates[len(rates) // 2]
