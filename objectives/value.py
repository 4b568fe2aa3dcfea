"""Phase-2 value estimators: the n-step Monte-Carlo return of paper Eq. 12 and a registry by name.

The paper (Sec. IV-E, Eq. 12) trains the phase-2 critic on the n-step Monte-Carlo return

    G_t = r_t + gamma r_{t+1} + ... + gamma^{n-1} r_{t+n-1}

with no bootstrap, and compares it with the one-step TD target of Eq. 3 (Sec. V-B, Table II).
:class:`NStepMCEstimator` implements Eq. 12 as a TorchRL :class:`ValueEstimatorBase`, so it plugs
into ``ClipPPOLoss.make_value_estimator`` like TorchRL's own estimators; :func:`make_value_estimator`
and :func:`configure_estimator` pick one of ``td0``, ``gae``, ``tdlambda`` and ``mc`` by the name a
recipe gives. Rewards follow TorchRL's layout: ``("next", "reward")[t]`` is the reward of the action
taken at step ``t`` (the paper's ``R_{t+1}``). See docs/value_estimators.md.
"""

from __future__ import annotations

from contextlib import nullcontext
from typing import Any

import torch
from tensordict import TensorDictBase, unravel_key
from tensordict.nn import TensorDictModuleBase, set_skip_existing
from torchrl.objectives.utils import hold_out_net
from torchrl.objectives.value import GAE, TD0Estimator, TDLambdaEstimator, ValueEstimatorBase

from c3po.objectives.names import (
    DEFAULT_GAMMA,
    DEFAULT_LMBDA,
    DEFAULT_N_STEPS,
    TAIL_MODES,
    check_estimator_name,
)
from c3po.utils.errors import C3POError

#: The entry where ``tail="mask"`` marks the steps whose n-step window is complete. It is the
#: validity mask TorchRL's losses already honour: ``ClipPPOLoss`` (``loss_mask_key="auto"``, the
#: default) drops the ``False`` steps from every ``loss_*`` mean and from advantage normalisation.
VALID_KEY = "shifted_valid"


def _check_n_steps(n_steps: Any) -> int:
    if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
        raise C3POError(f"value estimator 'mc': n_steps must be an integer >= 1, got {n_steps!r}")
    return n_steps


def _check_unit(name: str, value: Any, *, low_open: bool) -> float:
    """Check a discount-like factor: gamma in (0, 1], lambda in [0, 1]."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = float("nan")
    ok = (0.0 < x <= 1.0) if low_open else (0.0 <= x <= 1.0)
    if not ok:
        interval = "(0, 1]" if low_open else "[0, 1]"
        raise C3POError(f"value estimator: {name} must be in {interval}, got {value!r}")
    return x


def nstep_mc_return(
    reward: torch.Tensor,
    done: torch.Tensor,
    terminated: torch.Tensor | None = None,
    *,
    n_steps: int,
    gamma: float | torch.Tensor,
    next_state_value: torch.Tensor | None = None,
    time_dim: int = -2,
) -> tuple[torch.Tensor, torch.Tensor]:
    """n-step Monte-Carlo return of paper Eq. 12 over a rollout, vectorised over time.

    ``G_t = sum_{k<m_t} gamma^k r_{t+k}`` where the window ``m_t <= n_steps`` ends early after a
    step whose ``done`` is set (that step's reward is included) and at the end of the rollout.

    Args:
        reward: rewards ``[*B, T, *F]``; ``reward[t]`` is the reward of the action at step ``t``.
        done: end-of-trajectory flags after each step, broadcastable to ``reward``.
        terminated: true episode ends (``None``: every ``done`` is a termination).
            ``done & ~terminated`` is a truncation.
        n_steps: the horizon ``n`` of Eq. 12.
        gamma: the discount.
        next_state_value: ``V`` of the next observation after each step, broadcastable to
            ``reward``. When given, each cut-short window (see below) is completed with the
            bootstrap ``gamma^{m_t} V(s_{t+m_t})``.
        time_dim: the time dimension of the tensors.

    Returns:
        ``(returns, cut_short)``, both shaped like ``reward``. ``cut_short`` marks the windows
        that hold fewer than ``n_steps`` rewards and did not end on a termination: the last
        ``n - 1`` steps of the rollout and the steps just before a truncation. Their
        (unbootstrapped) return is a biased, shorter sum. Windows ended by a termination are
        exact (the episode has no further reward).
    """
    if terminated is None:
        terminated = done
    shape = torch.broadcast_shapes(reward.shape, done.shape, terminated.shape)
    r = reward.expand(shape).movedim(time_dim, -1)
    d = done.bool().expand(shape).movedim(time_dim, -1)
    term = terminated.bool().expand(shape).movedim(time_dim, -1)
    num_t = r.shape[-1]
    width = min(n_steps, num_t)
    # a window stops after a done step and after the last step of the rollout
    stop = d.to(torch.int32)
    stop[..., -1] = 1
    pad = (*r.shape[:-1], width - 1)
    windows_r = torch.cat([r, r.new_zeros(pad)], -1).unfold(-1, width, 1)  # [..., T, width]
    windows_s = torch.cat([stop, stop.new_ones(pad)], -1).unfold(-1, width, 1)
    included = (windows_s.cumsum(-1) - windows_s) == 0  # no stop strictly before offset k
    gamma = torch.as_tensor(gamma, dtype=r.dtype, device=r.device)
    discount = gamma ** torch.arange(width, dtype=r.dtype, device=r.device)
    returns = (windows_r * included * discount).sum(-1)
    length = included.sum(-1)  # m_t in 1..width
    last = torch.arange(num_t, device=r.device) + length - 1  # index of the last reward used
    cut_short = (length < n_steps) & ~term.gather(-1, last)
    if next_state_value is not None:
        v_next = next_state_value.expand(shape).movedim(time_dim, -1).gather(-1, last)
        returns = returns + torch.where(cut_short, gamma**length * v_next, 0.0)
    return returns.movedim(-1, time_dim), cut_short.movedim(-1, time_dim)


class NStepMCEstimator(ValueEstimatorBase):
    """n-step Monte-Carlo advantage of paper Eq. 12: ``A_t = G_t - V(s_t)``, target ``G_t``.

    ``G_t = sum_{k<n} gamma^k r_{t+k}`` with no bootstrap, cut after a ``done`` step. Works on
    ``[*B, T]`` tensordicts with time on ``time_dim`` (default: the dimension named ``"time"``,
    else the last), e.g. ``[N, T]`` collector batches and flat ``[T]`` rollouts. Keys are set with
    :meth:`set_keys` as for TorchRL's estimators.

    A window with fewer than ``n`` rewards that was not ended by a termination (the last
    ``n - 1`` steps of a rollout, the steps before a truncation) is handled by ``tail``:

    - ``"mask"`` (default): no bias. The step is marked ``False`` in ``"shifted_valid"``, its
      advantage is 0 and its value target is ``V(s_t)``; ``ClipPPOLoss`` leaves such steps out of
      its losses and of advantage normalisation.
    - ``"truncate"``: the shorter sum is used as is (biased low for positive rewards).
    - ``"bootstrap"``: the shorter sum plus ``gamma^m V(s_{t+m})``, on those steps only (reads
      the critic inputs under ``"next"``).

    ``n_steps=1`` gives ``G_t = r_t``, which is what the authors' released code computed for
    every "n-step" setting. Targets never carry gradients into the value network.

    Keyword Args:
        value_network: the critic, writing ``"state_value"`` (``None``: read it from the input).
        gamma: the discount (0.98 in the paper).
        n_steps: the horizon ``n``.
        tail: ``"mask"``, ``"truncate"`` or ``"bootstrap"``.
        time_dim: the time dimension of the input tensordict (``None``: as above).
        differentiable: let gradients flow from the advantage into ``V(s_t)``.
        skip_existing: passed to :func:`tensordict.nn.set_skip_existing` around the critic call.
        device: the device of the ``gamma`` buffer.
    """

    def __init__(
        self,
        *,
        value_network: TensorDictModuleBase | None,
        gamma: float = DEFAULT_GAMMA,
        n_steps: int = DEFAULT_N_STEPS,
        tail: str = "mask",
        time_dim: int | None = None,
        differentiable: bool = False,
        skip_existing: bool | None = None,
        device: torch.device | None = None,
    ) -> None:
        super().__init__(
            value_network=value_network,
            differentiable=differentiable,
            skip_existing=skip_existing,
            device=device,
        )
        if tail not in TAIL_MODES:
            raise C3POError(
                f"value estimator 'mc': tail must be one of {', '.join(TAIL_MODES)}, got {tail!r}"
            )
        self.n_steps = _check_n_steps(n_steps)
        self.tail = tail
        self.time_dim = time_dim
        gamma = (
            gamma if isinstance(gamma, torch.Tensor) else _check_unit("gamma", gamma, low_open=True)
        )
        self.register_buffer("gamma", torch.as_tensor(gamma, device=self._device))

    @property
    def in_keys(self) -> list:
        net_keys = list(getattr(self.value_network, "in_keys", []))
        keys = net_keys + [
            ("next", self.tensor_keys.reward),
            ("next", self.tensor_keys.done),
            ("next", self.tensor_keys.terminated),
        ]
        if self.tail == "bootstrap":
            keys += [("next", key) for key in net_keys]
        return [unravel_key(key) for key in keys]

    def _state_value(self, data: TensorDictBase, params: TensorDictBase | None) -> torch.Tensor:
        """``V`` on ``data`` (root or ``"next"``), written to the value key there."""
        key = self.tensor_keys.value
        net = self.value_network
        if net is None:
            value = data.get(key, None)
            if value is None:
                raise KeyError(f"no value network and no {key!r} entry in the input")
            return value
        data_in = data.select(*net.in_keys, key, strict=False)
        held = (
            params.to_module(net, preserve_module_state=False)
            if params is not None
            else hold_out_net(net)
        )
        with held:
            value = net(data_in).get(key)
        data.set(key, value)
        return value

    def _returns(
        self,
        tensordict: TensorDictBase,
        target_params: TensorDictBase | None,
        time_dim: int,
        next_value: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        reward = tensordict.get(("next", self.tensor_keys.reward))
        done = tensordict.get(("next", self.tensor_keys.done))
        terminated = tensordict.get(("next", self.tensor_keys.terminated), default=done)
        if self.tail == "bootstrap" and self.n_steps > 1 and next_value is None:
            next_value = self._state_value(tensordict.get("next"), target_params).detach()
        elif self.tail != "bootstrap":
            next_value = None
        return nstep_mc_return(
            reward,
            done,
            terminated,
            n_steps=self.n_steps,
            gamma=self.gamma,
            next_state_value=next_value,
            time_dim=time_dim,
        )

    def forward(
        self,
        tensordict: TensorDictBase,
        *,
        params: TensorDictBase | None = None,
        target_params: TensorDictBase | None = None,
        time_dim: int | None = None,
    ) -> TensorDictBase:
        """Write the advantage and value target (and, with ``tail="mask"``, the mask) in place.

        ``params``/``target_params`` are the (detached) critic parameters ``ClipPPOLoss`` passes
        for ``V(s_t)`` and for the bootstrap of ``tail="bootstrap"``.
        """
        if tensordict.batch_dims < 1:
            raise ValueError(
                f"NStepMCEstimator needs a tensordict with a time dimension, got batch size "
                f"{tuple(tensordict.batch_size)}"
            )
        skip = (
            set_skip_existing(self.skip_existing)
            if self.skip_existing is not None
            else nullcontext()
        )
        with skip, torch.set_grad_enabled(self.differentiable):
            if params is not None:
                params = params.detach()
                if target_params is None:
                    target_params = params
            time_dim = self._get_time_dim(time_dim, tensordict)
            value = self._state_value(tensordict, params)
            returns, cut_short = self._returns(tensordict, target_params, time_dim)
            if self.tail == "mask":
                value_target = torch.where(cut_short, value.detach(), returns)
                valid = ~cut_short.reshape(*tensordict.batch_size, -1).any(-1)
                tensordict.set(VALID_KEY, valid)
            else:
                value_target = returns
            tensordict.set(self.tensor_keys.advantage, value_target - value)
            tensordict.set(self.tensor_keys.value_target, value_target)
        return tensordict

    def value_estimate(
        self,
        tensordict: TensorDictBase,
        target_params: TensorDictBase | None = None,
        next_value: torch.Tensor | None = None,
        time_dim: int | None = None,
        **kwargs: Any,
    ) -> torch.Tensor:
        """The return ``G_t`` alone: the shorter sum on cut-short windows (bootstrapped there
        with ``tail="bootstrap"``); no mask is applied or written."""
        time_dim = self._get_time_dim(time_dim, tensordict)
        with torch.set_grad_enabled(self.differentiable):
            returns, _ = self._returns(tensordict, target_params, time_dim, next_value)
        return returns


#: Estimator classes by recipe name (the keys are :data:`ESTIMATOR_NAMES`, in that order).
ESTIMATORS: dict[str, type[ValueEstimatorBase]] = {
    "td0": TD0Estimator,
    "gae": GAE,
    "tdlambda": TDLambdaEstimator,
    "mc": NStepMCEstimator,
}


def make_value_estimator(
    name: str,
    *,
    value_network: TensorDictModuleBase | None,
    gamma: float = DEFAULT_GAMMA,
    lmbda: float = DEFAULT_LMBDA,
    n_steps: int = DEFAULT_N_STEPS,
    tail: str = "mask",
    **kwargs: Any,
) -> ValueEstimatorBase:
    """Build the estimator a recipe names (one of :data:`ESTIMATOR_NAMES`).

    ``td0``: TorchRL's TD(0), the one-step target ``r_t + gamma V(s_{t+1})`` of paper Eq. 3.
    ``gae``: TorchRL's GAE(gamma, lmbda), what the authors' code ran as "TD".
    ``tdlambda``: TorchRL's TD(lambda) return. ``mc``: :class:`NStepMCEstimator`.
    Arguments an estimator does not use (``lmbda`` for ``td0``/``mc``, ``n_steps`` and ``tail``
    for the TD family) are ignored, so a runner can pass every recipe field; ``kwargs`` go to the
    constructor (e.g. ``differentiable``, ``time_dim``). Targets are detached by default.
    An unknown name raises :class:`C3POError` listing the names.
    """
    check_estimator_name(name)
    gamma = _check_unit("gamma", gamma, low_open=True)
    if name == "mc":
        return NStepMCEstimator(
            value_network=value_network, gamma=gamma, n_steps=n_steps, tail=tail, **kwargs
        )
    if name == "td0":
        return TD0Estimator(gamma=gamma, value_network=value_network, **kwargs)
    lmbda = _check_unit("lmbda", lmbda, low_open=False)
    return ESTIMATORS[name](gamma=gamma, lmbda=lmbda, value_network=value_network, **kwargs)


# the loss keys an estimator shares with its loss (what TorchRL's own dispatch forwards)
_SHARED_KEYS = ("advantage", "value", "value_target", "reward", "done", "terminated")


def configure_estimator(
    loss: Any,
    name: str,
    *,
    gamma: float = DEFAULT_GAMMA,
    lmbda: float = DEFAULT_LMBDA,
    n_steps: int = DEFAULT_N_STEPS,
    tail: str = "mask",
    value_network: TensorDictModuleBase | None = None,
    **kwargs: Any,
) -> ValueEstimatorBase:
    """Install the named estimator on a TorchRL loss (e.g. ``ClipPPOLoss``) and return it.

    Builds it with :func:`make_value_estimator` on ``loss.critic_network`` (or ``value_network``),
    hands it to ``loss.make_value_estimator`` and copies the loss's tensor keys (advantage,
    value, value_target, reward, done, terminated) onto it, as TorchRL does for its own
    estimators, so a ``loss.set_keys(...)`` made before still holds.
    """
    if value_network is None:
        value_network = getattr(loss, "critic_network", None)
        if value_network is None:
            value_network = getattr(loss, "value_network", None)
    estimator = make_value_estimator(
        name,
        value_network=value_network,
        gamma=gamma,
        lmbda=lmbda,
        n_steps=n_steps,
        tail=tail,
        **kwargs,
    )
    loss.make_value_estimator(estimator)
    keys = {k: getattr(loss.tensor_keys, k) for k in _SHARED_KEYS if hasattr(loss.tensor_keys, k)}
    estimator.set_keys(**keys)
    return estimator
