"""Benchmarks behind ``c3po bench``, one module per area, and the scripts of ``benchmarks/``.

Each module defines ``run(quick: bool = False) -> dict[str, float]``: named figures (rates as
medians over repeats, ratios where a baseline exists). Benchmarks are never timed tests.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable

# The benchmark areas, in the order ``c3po bench`` runs them; a new module is added here.
AREAS: tuple[str, ...] = (
    "synth", "data", "robots", "phase1", "env", "phase2", "baselines", "inference",
    "phase2_choices",
)  # fmt: skip
# Areas that run only when named (``c3po bench --only AREA``): long measurements for the docs.
ON_REQUEST: tuple[str, ...] = ("phase2_choices",)
# Areas whose function is not ``c3po.bench.<area>.run``: area -> "module:function".
_RUNNERS: dict[str, str] = {"phase2_choices": "phase2:run_choices"}


def available() -> dict[str, Callable[..., dict[str, float]]]:
    """The ``run`` function of every benchmark area, by area name."""
    found = {}
    for area in AREAS:
        module, function = _RUNNERS.get(area, f"{area}:run").split(":")
        found[area] = getattr(importlib.import_module(f"c3po.bench.{module}"), function)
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
