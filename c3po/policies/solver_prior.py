"""The solver a policy with a solver prior corrects (``phase2.model.prior``, docs/phase2.md).

``prior_method(name, robot)`` builds it: a baseline by name (``analytic``, ``ik``,
``ik_reseeded``), ``auto`` (the closed form where the robot has one, NAO and Pepper, else IK),
or ``switched``: :class:`NoiseSwitchedSolver`, the closed form on a clean stream and IK that
restarts from the closed form (:class:`~c3po.baselines.ik.ReseededIK`) on a noisy one; a pair
``A+B`` is :class:`SolverPair`, both solvers' commands side by side (the actor corrects A's and
reads B's). The deployed policy runs it over the stream and the direct trainer over each
training scene, both from a reset, so both see the same commands.
"""

from __future__ import annotations

from typing import Any

import torch

from c3po.baselines import make_method
from c3po.baselines.base import Method
from c3po.envs.sensor_noise import SensorNoise, noise_ramp

#: The noise estimate (cm) from which :class:`NoiseSwitchedSolver` mixes in the noisy-stream
#: solver; all of it from twice this on (motion capture reads 0.3-2 cm, a Kinect 4-10).
SWITCH_CM = 1.5


def parts_info(*methods: Method) -> dict[str, Any]:
    """The figures of the solvers a method is built from, each prefixed by its name."""
    return {f"{m.name}_{k}": v for m in methods for k, v in m.info().items()}


class NoiseSwitchedSolver(Method):
    """One solver on clean streams, another on noisy ones, by the stream's noise estimate.

    The estimate is the causal one the actor reads (:class:`~c3po.envs.sensor_noise.SensorNoise`):
    below ``switch_cm`` the command is ``clean``'s, from twice ``switch_cm`` on ``noisy``'s, and
    between the two a mix linear in the log of the estimate (the ramp of the gated correction,
    docs/phase2.md). Both solvers run on every frame, so each keeps its own state (IK's warm
    start) along the stream whichever one is commanding.

    The default pair (:func:`prior_method` ``switched``): a closed form is near its ceiling on
    clean input, and a warm-started IK handles a Kinect's shake better (the servo follows its
    small steps where the closed form's near-singular angles jump), once it restarts from the
    closed form where it has lost its way.
    """

    name = "switched"

    def __init__(self, robot: Any, clean: Method, noisy: Method, switch_cm: float = SWITCH_CM):
        super().__init__(robot)
        if switch_cm <= 0:
            raise ValueError(f"switch_cm: expected a positive noise level, got {switch_cm}")
        self.clean, self.noisy = clean, noisy
        self.switch_cm = float(switch_cm)
        self.sequential = True  # the noise estimate carries the stream's last second
        self.noise = SensorNoise()

    def reset(self) -> None:
        self.clean.reset()
        self.noisy.reset()
        self.noise.reset()

    def share(self, skeletons: torch.Tensor) -> torch.Tensor:
        """The noisy-stream solver's share ``[T, 1]`` of the next frames' commands (the
        estimator moves on by ``T`` frames)."""
        return noise_ramp(self.noise(skeletons), self.switch_cm)

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        clean = self.clean.solve(skeletons).float()
        noisy = self.noisy.solve(skeletons).float()
        return clean + self.share(skeletons) * (noisy - clean)

    def info(self) -> dict[str, Any]:
        return parts_info(self.clean, self.noisy)


class SolverPair(Method):
    """Two solvers over the same stream: the command ``[T, 2n]`` is ``first``'s then
    ``second``'s. The actor of a pair prior corrects the first (its block leads the input, as a
    single solver's does) and reads the second beside it: where the solvers disagree, which one
    is nearer the pose a person makes depends on the person and the pose (NAO's IK beats its
    closed form on some people through a Kinect and loses to it on others), a choice the
    network can learn per frame and a fixed switch cannot."""

    name = "pair"

    def __init__(self, robot: Any, first: Method, second: Method) -> None:
        super().__init__(robot)
        self.first, self.second = first, second
        self.name = f"{first.name}+{second.name}"
        self.sequential = bool(first.sequential or second.sequential)

    def reset(self) -> None:
        self.first.reset()
        self.second.reset()

    def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
        first = self.first.solve(skeletons).float()
        return torch.cat([first, self.second.solve(skeletons).float()], -1)

    def info(self) -> dict[str, Any]:
        return parts_info(self.first, self.second)


def prior_method(name: str, robot: Any) -> Method:
    """The solver prior ``name`` (one of :data:`~c3po.envs.actor_io.PRIORS` but ``none``) for
    ``robot``; ``A+B``: :class:`SolverPair` of the two."""
    from c3po.baselines.analytic import GEOMETRIES

    if "+" in name:
        first, second = name.split("+", 1)
        return SolverPair(robot, prior_method(first, robot), prior_method(second, robot))
    if name == "auto":
        name = "analytic" if str(getattr(robot, "name", "")).lower() in GEOMETRIES else "ik"
    if name == "switched":
        clean = make_method("analytic", robot)  # a clear error where there is no closed form
        return NoiseSwitchedSolver(robot, clean, make_method("ik_reseeded", robot))
    return make_method(name, robot)
