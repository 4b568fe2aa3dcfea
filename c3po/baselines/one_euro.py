"""The One Euro filter (Casiez, Roussel & Vogel, CHI 2012) on the aligned skeleton, and the
filtered variants of the per-frame baselines.

A per-frame method (the analytic solver, mink IK) commands whatever the skeleton does, its
Kinect-like jitter included, and the velocity-limited servo then lags behind a target that
jumps every frame (docs/walls.md, "Noise chasing"). The One Euro filter is the standard
adaptive low-pass for such input: a first-order low-pass whose cutoff grows with the signal's
speed, so slow motion is smoothed hard (jitter removed) and fast motion passes with little lag::

    dx_t   = (x_t - x̂_{t-1}) * rate                    raw speed
    dx̂_t   = lowpass(dx_t, alpha(d_cutoff))             smoothed speed
    f_c    = min_cutoff + beta * |dx̂_t|                 adaptive cutoff (Hz)
    x̂_t    = lowpass(x_t, alpha(f_c))
    alpha(f) = 1 / (1 + rate / (2 pi f))

It runs at the 20 Hz control rate, causally (``x̂_t`` depends on ``x_0..x_t`` only), batched
over joints and coordinates (every coordinate is filtered on its own, as in the original).
:class:`OneEuroFilter` keeps the state between calls; :class:`OneEuroMethod` puts it in front
of any :class:`~c3po.baselines.base.Method`. Tuned parameters per robot and method are read from
``one_euro.json`` next to this module (:func:`tuned_params`; written by
``python -m c3po.evaluate.tune_one_euro``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from functools import cache
from importlib import resources
from typing import Any

import torch

from c3po.baselines.base import Method
from c3po.data.skeleton import CONTROL_DT

#: The control rate (Hz) the filter runs at: one skeleton frame per 50 ms step.
RATE_HZ = 1.0 / CONTROL_DT
#: The packaged file of tuned parameters (per robot, per method).
PARAMS_FILE = "one_euro.json"


@dataclass(frozen=True)
class OneEuroParams:
    """The filter's three parameters.

    Attributes:
        min_cutoff: cutoff frequency (Hz) at rest: lower = smoother slow motion, more lag.
        beta: cutoff gain per unit of speed (Hz per m/s): higher = less lag on fast motion.
        d_cutoff: cutoff frequency (Hz) of the speed estimate (1 Hz in the original paper).
    """

    min_cutoff: float = 1.0
    beta: float = 0.0
    d_cutoff: float = 1.0

    def __post_init__(self) -> None:
        for field in ("min_cutoff", "d_cutoff"):
            value = getattr(self, field)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"one euro filter: {field} must be > 0, got {value}")
        if not (math.isfinite(self.beta) and self.beta >= 0):
            raise ValueError(f"one euro filter: beta must be >= 0, got {self.beta}")


def smoothing_factor(cutoff: torch.Tensor | float, rate: float = RATE_HZ) -> torch.Tensor:
    """``alpha = 1 / (1 + tau * rate)`` of a first-order low-pass with ``tau = 1 / (2 pi f_c)``."""
    cutoff = torch.as_tensor(cutoff, dtype=torch.float32)
    return 1.0 / (1.0 + rate / (2.0 * math.pi * cutoff))


class OneEuroFilter:
    """A causal One Euro filter over tensors of any fixed shape (e.g. ``[25, 3]`` joints).

    ``filter(x)`` takes a sequence ``[T, *shape]`` in temporal order and returns the filtered
    sequence, carrying the state to the next call until :meth:`reset`; the first sample after
    a reset passes unchanged.
    """

    def __init__(self, params: OneEuroParams | None = None, rate: float = RATE_HZ) -> None:
        self.params = params or OneEuroParams()
        self.rate = float(rate)
        self._alpha_d = smoothing_factor(self.params.d_cutoff, self.rate)
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample (start of an unrelated sequence)."""
        self._x: torch.Tensor | None = None
        self._dx: torch.Tensor | None = None

    def step(self, x: torch.Tensor) -> torch.Tensor:
        """The filtered value of one sample ``x`` (any shape, the same at every call)."""
        x = torch.as_tensor(x, dtype=torch.float32)
        if self._x is None:
            self._x, self._dx = x.clone(), torch.zeros_like(x)
            return x.clone()
        dx = (x - self._x) * self.rate
        self._dx = self._dx + self._alpha_d * (dx - self._dx)
        cutoff = self.params.min_cutoff + self.params.beta * self._dx.abs()
        alpha = smoothing_factor(cutoff, self.rate)
        self._x = self._x + alpha * (x - self._x)
        return self._x.clone()

    def filter(self, xs: torch.Tensor) -> torch.Tensor:
        """The filtered sequence ``[T, *shape]`` of ``xs [T, *shape]`` (state carried over)."""
        xs = torch.as_tensor(xs, dtype=torch.float32)
        out = torch.empty_like(xs)
        for t in range(xs.shape[0]):
            out[t] = self.step(xs[t])
        return out


def one_euro(xs: torch.Tensor, params: OneEuroParams | None = None) -> torch.Tensor:
    """One Euro filter of a whole sequence ``[T, *shape]`` from a fresh state."""
    return OneEuroFilter(params).filter(xs)


class OneEuroMethod(Method):
    """``inner`` fed the One Euro-filtered aligned skeleton instead of the raw one.

    Causal and stateful (the filter's state carries between calls until :meth:`reset`, which
    also resets ``inner``); its name is ``<inner>_1e``. ``info()`` reports the parameters.
    """

    def __init__(self, inner: Method, params: OneEuroParams, tuned: bool = True) -> None:
        super().__init__(inner.robot)
        self.inner = inner
        self.params = params
        self.tuned = tuned
        self.name = f"{inner.name}_1e"
        self.sequential = inner.sequential
        self.filter = OneEuroFilter(params)

    def reset(self) -> None:
        self.filter.reset()
        self.inner.reset()

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        return self.inner.solve(self.filter.filter(skeletons))

    def info(self) -> dict[str, Any]:
        return {**self.inner.info(), **asdict(self.params), "tuned": self.tuned}


@cache
def _tuned_table() -> dict[str, Any]:
    text = resources.files("c3po.baselines").joinpath(PARAMS_FILE).read_text(encoding="utf-8")
    return json.loads(text)


def tuned_params(robot: str, method: str) -> OneEuroParams | None:
    """The parameters tuned on the training scenes for ``method`` on ``robot`` (None if the
    packaged table has no entry for them, e.g. a user robot)."""
    entry = _tuned_table().get("robots", {}).get(robot, {}).get(method)
    if entry is None:
        return None
    return OneEuroParams(entry["min_cutoff"], entry["beta"], entry["d_cutoff"])


def filtered_method(inner: Method, robot_name: str, base: str) -> OneEuroMethod:
    """``inner`` behind the One Euro filter with the tuned parameters of (``robot_name``,
    ``base``), else the default ones (``OneEuroParams()``, reported as ``tuned: False``)."""
    params = tuned_params(robot_name, base)
    return OneEuroMethod(inner, params or OneEuroParams(), tuned=params is not None)
