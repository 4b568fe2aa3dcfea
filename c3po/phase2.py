"""Phase 2: the mapping from the skeleton latent to the robot latent (paper Sec. IV-C, Sec. V).

The actor sees the skeleton code ``z_skel = rho_s(x)`` and outputs a robot latent (centred and
scaled by the phase-1 statistics) that the frozen robot decoder turns into joint targets; the
critic sees ``z_skel`` (acyclic) or ``[z_skel, rho_r(q)]`` (cyclic, paper Fig. 3). The
environment and its transform chain come from :mod:`c3po.envs.factory`, which also builds the
inference path the evaluation uses, so training and evaluation cannot drift.

Two algorithms train the same actor network (``phase2.algorithm``):

- ``ppo``: TorchRL's ``ClipPPOLoss`` on rollouts of the batched servo environment, with the
  value estimator named by ``phase2.ppo.estimator`` (:mod:`c3po.objectives.value`);
- ``direct``: the reward backpropagated through the frozen decoder and the differentiable
  kinematics (no servo), i.e. what the actor's input and action space allow when the optimiser
  is exact; a yardstick for PPO and a warm start.

The loop follows TorchRL's ``sota-implementations/ppo``: one collector, the advantage computed
once per epoch on the whole rollout, minibatches drawn without replacement.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import nn

from c3po.errors import C3POError
from c3po.threads import torch_threads

if TYPE_CHECKING:
    from c3po.baselines.base import Method
    from c3po.phase1 import Phase1Models
    from c3po.recipe import ModelConfig, Phase2Config
    from c3po.robots import Robot
    from c3po.train import RunContext

ACTOR_KEY = "z_skel"
CRITIC_KEYS = {"acyclic": "z_skel", "cyclic": "cyclic_state"}
# The scalars phase 2 logs (step = training frames).
TRAIN_METRICS = (
    "train/reward", "train/loss_objective", "train/loss_critic", "train/loss_entropy",
    "train/entropy", "train/kl_approx", "perf/fps_collect", "perf/fps_update",
)  # fmt: skip
EVAL_METRICS = ("eval/reward_filtered", "eval/reward_raw", "eval/reward_clean", "eval/reward_std")


def mlp(in_dim: int, out_dim: int, hidden: int, layers: int) -> nn.Sequential:
    """``layers`` hidden ReLU layers of ``hidden`` units (the paper's three 512-unit layers)."""
    sizes = [in_dim] + [hidden] * layers
    mods: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        mods += [nn.Linear(a, b), nn.ReLU()]
    mods.append(nn.Linear(sizes[-1], out_dim))
    return nn.Sequential(*mods)


def make_actor_net(in_dim: int, action_dim: int, cfg: ModelConfig) -> nn.Sequential:
    """The deterministic part of the actor: input -> action mean."""
    return mlp(in_dim, action_dim, cfg.hidden_size, cfg.num_layers)


def make_policy(actor_net: nn.Module, action_dim: int, cfg: ModelConfig):
    """The Gaussian policy of PPO: ``N(actor_net(z_skel), exp(log_std))`` with a
    state-independent log-std initialised at ``cfg.init_log_std``."""
    from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
    from torchrl.modules import IndependentNormal, ProbabilisticActor

    scale = AddStateIndependentNormalScale(action_dim, init_value=cfg.init_log_std)
    module = TensorDictModule(
        nn.Sequential(actor_net, scale), in_keys=[ACTOR_KEY], out_keys=["loc", "scale"]
    )
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


def make_critic(in_dim: int, key: str, cfg: ModelConfig):
    """The state-value network ``V(key)``."""
    from torchrl.modules import ValueOperator

    return ValueOperator(mlp(in_dim, 1, cfg.hidden_size, cfg.num_layers), in_keys=[key])
