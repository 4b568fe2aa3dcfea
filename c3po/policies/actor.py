"""The actor of phase 2 (paper Sec. V): its options, its networks and its Gaussian policy.

:class:`~c3po.policies.model_config.ModelConfig` is the recipe's ``phase2.model``; :func:`make_actor_net` and :func:`make_policy` build the actor a phase-2 run trains
and :func:`actor_from_state` rebuilds it from a checkpoint's state, so a trained actor and a
loaded one are the same module.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from c3po.envs.actor_io import PolicyIO
from c3po.envs.sensor_noise import noise_ramp
from c3po.policies.familiarity import PoseFamiliarity
from c3po.policies.model_config import ModelConfig


def mlp(in_dim: int, out_dim: int, hidden: int, layers: int) -> nn.Sequential:
    """``layers`` hidden ReLU layers of ``hidden`` units (the paper's three 512-unit layers)."""
    sizes = [in_dim] + [hidden] * layers
    mods: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        mods += [nn.Linear(a, b), nn.ReLU()]
    mods.append(nn.Linear(sizes[-1], out_dim))
    return nn.Sequential(*mods)


class Standardize(nn.Module):
    """``(x - mean) / std`` with fixed statistics (the direct actor's input normalisation)."""

    def __init__(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("mean", mean.clone().float())
        self.register_buffer("std", std.clone().float().clamp_min(1e-4))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


def noise_estimate(x: torch.Tensor, frame_dim: int) -> torch.Tensor:
    """The noise estimate ``[..., 1]`` (log cm, :mod:`c3po.envs.sensor_noise`) that ends the
    current frame's block of ``frame_dim`` inputs of a noise-input actor."""
    return x[..., frame_dim - 1 : frame_dim]


class PriorFilter(nn.Module):
    """The solver's command led or smoothed over the actor's frames: for the solver commands
    ``p_0`` (this frame's) ... ``p_k`` (``k`` frames back), each at the start of its frame's
    block of ``frame_dim`` inputs, the output is ``sum_j g_j * (p_{j-1} - p_j)`` (``j = 1..k``),
    per joint, added to ``p_0``. Positive first gains lead the servo's lag (extrapolating the
    command), negative ones smooth it; with ``noise`` the gains are a small network's function
    of the noise estimate that ends this frame's block (:mod:`c3po.envs.sensor_noise`), so one
    actor leads a clean recording and smooths a noisy sensor, else constants. The gains start
    at zero (the solver's command unchanged); they depend on nothing of the pose, so what they
    learn holds on motion the training data does not show."""

    def __init__(self, n: int, taps: int, frame_dim: int, noise: bool, hidden: int = 16) -> None:
        super().__init__()
        self.n, self.taps, self.frame_dim, self.noise = int(n), int(taps), int(frame_dim), noise
        out = self.n * self.taps
        if noise:
            self.gains = nn.Sequential(nn.Linear(1, hidden), nn.Tanh(), nn.Linear(hidden, out))
            last = self.gains[-1]
        else:
            self.gains = nn.Linear(1, out)
            last = self.gains
        with torch.no_grad():
            last.weight.zero_()
            last.bias.zero_()

    def gain(self, x: torch.Tensor) -> torch.Tensor:
        """The gains ``[..., taps, n]`` for actor inputs ``x``."""
        arg = noise_estimate(x, self.frame_dim) if self.noise else torch.zeros_like(x[..., :1])
        return self.gains(arg).unflatten(-1, (self.taps, self.n))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        d, n = self.frame_dim, self.n
        p = torch.stack([x[..., j * d : j * d + n] for j in range(self.taps + 1)], -2)
        return (self.gain(x) * (p[..., :-1, :] - p[..., 1:, :])).sum(-2)


class PriorResidual(nn.Module):
    """``x[..., :n] + net(x)``: the actor of a solver prior (``phase2.model.prior``). The first
    ``n`` inputs are the solver's command in joint units (the current frame's, which leads the
    input), so the action is the solver's command plus the network's correction; with the
    network's last layer at zero the actor starts as the solver. ``bound > 0`` caps the
    correction smoothly at that many action units (``bound * tanh(c / bound)``: the identity
    near zero), so that a correction learned on some motions cannot throw the solver's command
    far off on motions the network has not seen. ``filter`` (a :class:`PriorFilter`) adds the
    solver's command led or smoothed over the actor's frames; ``correction=False`` leaves the
    network out (the filtered solver alone). ``gate > 0`` (cm, a noise-input actor whose frames
    are ``frame_dim`` inputs wide) applies the correction in proportion to the noise estimate:
    none below ``gate``, all of it from twice ``gate`` on, linear in the log between; on a
    clean stream the actor is then the filtered solver, whose commanded pose is the solver's,
    and the correction, which reads pose-specific sensor errors, acts on noisy streams only.
    ``replace`` makes the network's output the command itself where the gate opens (the
    action ``(1 - share) * filtered + share * net(x)``, the network blind to the solver's
    commands): a free actor on a noisy stream and the filtered solver on a clean one, for a
    robot whose solver does worst where the sensor is noisy (IK falling into poor solutions)
    but is near its ceiling on clean input. ``familiar`` (a
    :class:`~c3po.policies.familiarity.PoseFamiliarity`, correction only) scales the share by how
    familiar the solver's command is to the training frames': the correction acts where the
    network learned it and leaves the filtered solver alone on poses it never saw."""

    def __init__(self, net: nn.Sequential, n: int, bound: float = 0.0,
                 filter: PriorFilter | None = None, correction: bool = True,
                 gate: float = 0.0, frame_dim: int = 0, replace: bool = False,
                 familiar: PoseFamiliarity | None = None) -> None:  # fmt: skip
        super().__init__()
        if (gate > 0 or replace) and frame_dim < 1:
            raise ValueError("PriorResidual: a gate or replace needs frame_dim")
        if replace and familiar is not None:
            raise ValueError("PriorResidual: familiar scales a correction, not a replacement")
        self.net = net
        self.n = int(n)
        self.bound = float(bound)
        self.filter = filter
        self.correction = bool(correction)
        self.gate, self.frame_dim = float(gate), int(frame_dim)
        self.replace = bool(replace)
        self.familiar = familiar

    def share(self, x: torch.Tensor) -> torch.Tensor:
        """The share ``[..., 1]`` of the correction applied to actor inputs ``x`` (1 ungated
        and without ``familiar``)."""
        share = torch.ones_like(x[..., :1])
        if self.gate > 0:
            share = noise_ramp(noise_estimate(x, self.frame_dim), self.gate)
        if self.familiar is not None:
            share = share * self.familiar(x[..., : self.n])
        return share

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = x[..., : self.n]
        if self.filter is not None:
            out = out + self.filter(x)
        if not self.correction:
            return out
        if self.replace:  # a free actor: it maps the keypoints, not the solver's commands
            d = self.frame_dim
            cols = torch.arange(x.shape[-1], device=x.device)  # a closed-loop q follows the blocks
            solver = (cols % d < self.n) & (cols < d * (x.shape[-1] // d))
            correction = self.net(x.masked_fill(solver, 0.0)) - out
        else:
            correction = self.net(x)
            if self.bound > 0:
                correction = self.bound * torch.tanh(correction / self.bound)
        if self.gate > 0 or self.familiar is not None:
            correction = self.share(x) * correction
        return out + correction

    def rewrap(self, net: nn.Sequential, frame_dim: int) -> PriorResidual:
        """The same actor around ``net`` whose frames are ``frame_dim`` inputs wide (phase 3's
        widened input), the filter's gains and the gate kept."""
        filt = self.filter
        if filt is not None:
            state = filt.state_dict()
            filt = PriorFilter(filt.n, filt.taps, frame_dim, filt.noise)
            filt.load_state_dict(state)
        return PriorResidual(net, self.n, self.bound, filt, self.correction, self.gate,
                             frame_dim, self.replace, self.familiar)  # fmt: skip


class ActorMean(nn.Module):
    """The mean action of ``k`` actors of the same options trained from different seeds
    (``phase2.model.ensemble``): what one seed's network learned of the training motions by
    chance averages out, so the action varies less from seed to seed and off the training
    motions (docs/phase2.md, "Ensemble"). Phase 3 fine-tunes each member on its own objective,
    as separate runs would be."""

    def __init__(self, members: list[nn.Module]) -> None:
        super().__init__()
        if len(members) < 2:
            raise ValueError("ActorMean: give at least two members")
        self.members = nn.ModuleList(members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.stack([m(x) for m in self.members]).mean(0)


class KeptJoints(nn.Module):
    """Phase 3's actor with ``phase3.keep_arms``: on the joints of ``keep`` (``[n]`` bool: those
    that move an arm keypoint) the action of ``kept``, the phase-2 actor, frozen, read from its
    own columns ``cols`` of the wider input (:func:`~c3po.envs.actor_io.widened_columns`); on
    the others (wrists, head, hands) the action of ``tuned``, the fine-tuned actor. The taught
    postures then teach what phase 2 could not see and leave what it learned on real motion as
    it was: the fine-tuning moved the arms off phase 2's on people it never saw, whichever
    reward it had (docs/phase3.md, "Keeping the arms")."""

    def __init__(self, tuned: nn.Module, kept: nn.Module, keep: torch.Tensor,
                 cols: torch.Tensor | list[int]) -> None:  # fmt: skip
        super().__init__()
        self.tuned, self.kept = tuned, kept
        self.register_buffer("keep", torch.as_tensor(keep).bool().clone())
        self.register_buffer("cols", torch.as_tensor(cols, dtype=torch.int64).clone())
        for p in self.kept.parameters():
            p.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        kept = self.kept(x.index_select(-1, self.cols.to(x.device)))
        return torch.where(self.keep.to(x.device), kept, self.tuned(x))


def keep_joints(tuned: nn.Module, kept: nn.Module, keep: torch.Tensor,
                cols: torch.Tensor | list[int]) -> nn.Module:  # fmt: skip
    """``tuned`` with ``kept``'s action on the joints of ``keep`` (:class:`KeptJoints`), member
    by member for an ensemble (:class:`ActorMean`), so that phase 3 fine-tunes each member on
    its own objective as it does without the kept joints."""
    pairs = [KeptJoints(t, k, keep, cols)
             for t, k in zip(members(tuned), members(kept), strict=True)]  # fmt: skip
    return pairs[0] if len(pairs) == 1 else ActorMean(pairs)


def members(net: nn.Module) -> list[nn.Module]:
    """The actors of an :class:`ActorMean`, or ``[net]``."""
    return list(net.members) if isinstance(net, ActorMean) else [net]


def make_actor_net(
    in_dim: int, action_dim: int, cfg: ModelConfig, standardize: bool = False
) -> nn.Module:
    """The deterministic part of the actor: input -> action mean. With ``standardize`` the
    net starts with a :class:`Standardize` layer (statistics set by the caller); with a solver
    prior (``cfg.prior``) it is a :class:`PriorResidual` whose correction starts at zero; with
    ``cfg.ensemble > 1`` an :class:`ActorMean` of that many such actors."""
    k = int(getattr(cfg, "ensemble", 1))
    if k > 1:
        return ActorMean([_actor_net(in_dim, action_dim, cfg, standardize) for _ in range(k)])
    return _actor_net(in_dim, action_dim, cfg, standardize)


def _actor_net(in_dim: int, action_dim: int, cfg: ModelConfig, standardize: bool) -> nn.Module:
    net = mlp(in_dim, action_dim, cfg.hidden_size, cfg.num_layers)
    if standardize:
        net = nn.Sequential(Standardize(torch.zeros(in_dim), torch.ones(in_dim)), *net)
    io = PolicyIO.of(cfg)
    if io.has_prior:
        replace = bool(getattr(cfg, "prior_replace", False))
        if not replace:  # the correction starts at zero: the actor starts as the solver
            with torch.no_grad():
                net[-1].weight.zero_()
                net[-1].bias.zero_()
        frame_dim = (in_dim - (action_dim if io.closed_loop else 0)) // (io.history + 1)
        filt = None
        if getattr(cfg, "prior_filter", False):
            filt = PriorFilter(action_dim, io.history, frame_dim, io.noise_input)
        correction = getattr(cfg, "prior_correction", True)
        gate = float(getattr(cfg, "prior_gate", 0.0)) if io.noise_input else 0.0
        k = int(getattr(cfg, "prior_familiar", 0))
        familiar = PoseFamiliarity.empty(action_dim, k) if k > 0 else None  # fitted by phase 2
        return PriorResidual(net, action_dim, cfg.prior_bound, filt, correction, gate,
                             frame_dim, replace, familiar)  # fmt: skip
    return net


def base_net(net: nn.Module) -> nn.Sequential:
    """The MLP of one actor network (inside a :class:`PriorResidual`, or the network itself;
    an :class:`ActorMean`'s members each have theirs: :func:`members`)."""
    return net.net if isinstance(net, PriorResidual) else net


def make_policy(actor_net: nn.Module, action_dim: int, cfg: ModelConfig):
    """The Gaussian policy of PPO: ``N(actor_net(obs), exp(log_std))`` with a
    state-independent log-std initialised at ``cfg.init_log_std``; ``obs`` is the key of the
    model's actor input (``z_skel`` for the paper's actor, see :class:`PolicyIO`). Under
    deterministic exploration (evaluation, inference) it outputs the mean."""
    from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule
    from torchrl.modules import IndependentNormal, ProbabilisticActor

    scale = AddStateIndependentNormalScale(action_dim, init_value=cfg.init_log_std)
    module = TensorDictModule(
        nn.Sequential(actor_net, scale), in_keys=[PolicyIO.of(cfg).key], out_keys=["loc", "scale"]
    )
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


def actor_from_state(state: dict[str, Any]) -> tuple[Any, nn.Module]:
    """(the Gaussian policy, its deterministic network) of a policy state (``phase2.pt``'s,
    ``phase3.pt``'s or :func:`~c3po.policies.deployed.policy_state`'s), with its trained
    weights; a phase-3 state with ``"kept"`` (``phase3.keep_arms``: the phase-2 actor's input
    size and options) holds a :class:`KeptJoints` actor."""
    s = state
    cfg = ModelConfig(**s["model"])
    standardize = s.get("standardize", False)
    net = make_actor_net(s["actor_in"], s["action_dim"], cfg, standardize=standardize)
    kept = s.get("kept")
    if kept is not None:  # the buffers' values come with the weights below
        old = make_actor_net(kept["actor_in"], s["action_dim"], ModelConfig(**kept["model"]),
                             standardize=standardize)  # fmt: skip
        net = keep_joints(net, old, torch.zeros(s["action_dim"], dtype=torch.bool),
                          torch.zeros(kept["actor_in"], dtype=torch.int64))  # fmt: skip
    policy = make_policy(net, s["action_dim"], cfg)
    policy.load_state_dict(s["policy"])
    return policy, net
