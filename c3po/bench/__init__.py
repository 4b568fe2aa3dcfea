"""Benchmarks behind ``c3po bench``, one module per area, and the scripts of ``benchmarks/``.

Each module defines ``run(quick: bool = False) -> dict[str, float]``: named figures (rates as
medians over repeats, ratios where a baseline exists). Benchmarks are never timed tests.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable

# The benchmark areas, in the order ``c3po bench`` runs them; a new module is added here.
AREAS: tuple[str, ...] = ("synth", "data", "robots", "phase1", "env", "phase2", "baselines")
# Areas run only when named (``c3po bench --only AREA``), as area -> "module:function".
EXTRA_AREAS: dict[str, str] = {"phase2_choices": "phase2:run_choices"}


def available(extra: bool = True) -> dict[str, Callable[..., dict[str, float]]]:
    """The ``run`` function of every benchmark area, by area name (``extra``: with the
    :data:`EXTRA_AREAS`, after the others)."""
    found = {area: importlib.import_module(f"c3po.bench.{area}").run for area in AREAS}
    for area, target in EXTRA_AREAS.items() if extra else ():
        module, function = target.split(":")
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
