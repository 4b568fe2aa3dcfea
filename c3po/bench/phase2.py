"""Phase-2 training benchmarks: PPO frames/s end to end, and what makes it fast (docs/bench.md).

:func:`run` (``c3po bench --only phase2``): training frames/s of PPO with the recipe's settings
(the paper's, Sec. V: 3x512 actor and critic, rollouts of 2048 frames, 5 epochs of minibatches
of 64, GAE, cyclic critic, filtered reward, 8 environments), split into collection frames/s
(the collector stepping the training environment with the policy) and update frames/s (the
rollout's frames over the time of :func:`c3po.train.phase2._ppo_update`), and the total; medians
over the timed rollouts, after one warm-up rollout and update. The periodic evaluation is not
counted. The same figures follow for the multi-process collectors (``multi_sync`` with 2
workers, ``async`` with 1; ``phase2.collector``), each with its ratio to the recipe's.
Targets: 1,000 frames/s end to end (aim 1,700).

:func:`run_choices` (``c3po bench --only phase2_choices``): the settings that decide the speed,
each as a ratio of two variants measured in the same run (rates alone swing on a shared
machine): torch threads for the update, fused against foreach Adam, ``ClipPPOLoss``'s
``functional``, 8 against 32 environments for the collection, and ``torch.compile`` of the
actor and critic MLPs.

The pieces are :func:`c3po.train.phase2.train_ppo`'s own: :func:`c3po.train.phase2.make_ppo_parts`,
:func:`c3po.train.phase2.make_collector` and :func:`c3po.train.phase2._ppo_update`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import torch

from c3po.bench.env import RECIPE, bench_context, load_bench_recipe, phase1_models
from c3po.utils.threads import torch_threads

OPTIMIZERS = ("fused", "foreach", "forloop")


@dataclasses.dataclass
class Trainer:
    """The parts of one PPO run (:func:`c3po.train.phase2.make_ppo_parts`) with its settings."""

    cfg: Any  # Phase2Config
    env: Any
    policy: Any
    critic: Any
    loss: Any
    optim: torch.optim.Optimizer
    buffer: Any
    ctx: Any = None  # what the collector's worker environments are built from
    models: Any = None

    def update(self, data: Any) -> dict[str, float]:
        """One PPO update on a rollout (:func:`c3po.train.phase2._ppo_update`)."""
        from c3po.train.phase2 import _ppo_update

        return _ppo_update(
            data, self.loss, self.optim, self.buffer, self.policy, self.critic, self.cfg.ppo
        )

    def collector(self, count: int) -> Any:
        """The recipe's collector (:func:`c3po.train.phase2.make_collector`) for ``count`` rollouts."""
        from c3po.train.phase2 import make_collector

        frames = self.cfg.ppo.frames_per_batch
        return make_collector(self.ctx, self.cfg, self.models, self, total_frames=count * frames,
                              device=self.ctx.recipe.device)  # fmt: skip

    def batches(self, count: int) -> Iterator[tuple[Any, float]]:
        """``count`` rollouts of the collector, each with the seconds this process waited for
        it (with ``async`` collectors the workers collect during the caller's update)."""
        collector = self.collector(count)
        try:
            start = time.perf_counter()
            for data in collector:
                seconds = time.perf_counter() - start
                yield data, seconds
                collector.update_policy_weights_()
                start = time.perf_counter()
        finally:
            collector.shutdown()


def make_optimizer(trainer: Trainer, kind: str) -> torch.optim.Adam:
    """Adam over the policy and the critic with the recipe's rates: ``fused`` (as
    :func:`c3po.train.phase2.train_ppo`), ``foreach`` (torch's default on CUDA) or ``forloop``
    (one parameter at a time, torch's default on CPU)."""
    from c3po.train.phase2 import _optimizer

    ppo = trainer.cfg.ppo
    groups = [
        {"params": trainer.policy.parameters(), "lr": ppo.actor_lr},
        {"params": trainer.critic.parameters(), "lr": ppo.critic_lr},
    ]
    if kind == "fused":
        return _optimizer(groups, ppo.adam_eps, torch.device("cpu"))
    if kind == "foreach":
        return torch.optim.Adam(groups, eps=ppo.adam_eps, foreach=True)
    if kind == "forloop":
        return torch.optim.Adam(groups, eps=ppo.adam_eps, foreach=False)
    raise ValueError(f"optimizer: expected one of {OPTIMIZERS}, got {kind!r}")


def make_loss(trainer: Trainer, functional: bool = False, **estimator: Any) -> Any:
    """The training loss (:func:`c3po.train.phase2.make_loss`) of the trainer's networks."""
    from c3po.train.phase2 import make_loss as phase2_loss

    return phase2_loss(trainer.policy, trainer.critic, trainer.cfg.ppo, functional, **estimator)


def make_trainer(
    recipe: Any,
    models: Any = None,
    *,
    num_envs: int | None = None,
    optimizer: str = "fused",
    functional: bool = False,
    compile_nets: bool = False,
    seed: int = 0,
) -> Trainer:
    """The PPO parts of a run of ``recipe`` (:func:`c3po.train.phase2.make_ppo_parts`, CPU), with
    untrained phase-1 networks unless ``models`` are given; networks initialised from ``seed``.
    ``optimizer`` and ``functional`` as :func:`make_optimizer` and :func:`make_loss`;
    ``compile_nets`` wraps the actor and critic MLPs in ``torch.compile``."""
    from c3po.train.phase2 import make_ppo_parts, quiet_torchrl
    from c3po.train.recipe import phase_config

    quiet_torchrl()
    cfg = phase_config(recipe, 2)
    ctx = bench_context(recipe)
    models = models if models is not None else phase1_models(ctx.robot, seed=seed)
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        parts = make_ppo_parts(ctx, cfg, models, seed=seed, num_envs=num_envs,
                               device=recipe.device)  # fmt: skip
    fields = {f.name: getattr(parts, f.name) for f in dataclasses.fields(parts)}
    trainer = Trainer(cfg, **fields, ctx=ctx, models=models)
    if compile_nets:
        head = trainer.policy.module[0].module  # Sequential(actor MLP, log-std scale)
        head[0] = torch.compile(head[0])
        trainer.critic.module = torch.compile(trainer.critic.module)
    if functional or compile_nets:  # a loss on the compiled networks
        trainer.loss = make_loss(trainer, functional)
    if optimizer != "fused":
        trainer.optim = make_optimizer(trainer, optimizer)
    return trainer


def median(values: Sequence[float]) -> float:
    """The median (the upper one of an even count, as :func:`c3po.bench.median_rate`)."""
    ordered = sorted(values)
    return ordered[len(ordered) // 2]


def train_rates(trainer: Trainer, rollouts: int, warmup: int = 1) -> dict[str, list[float]]:
    """Collection, update and total frames/s of each of ``rollouts`` rollouts + updates after
    ``warmup`` untimed ones, as the training loop runs them."""
    rates: dict[str, list[float]] = {"collect": [], "update": [], "total": []}
    for i, (data, collect_s) in enumerate(trainer.batches(warmup + rollouts)):
        start = time.perf_counter()
        trainer.update(data)
        update_s = time.perf_counter() - start
        if i >= warmup:
            frames = data.numel()
            rates["collect"].append(frames / collect_s)
            rates["update"].append(frames / update_s)
            rates["total"].append(frames / (collect_s + update_s))
    return rates


# the multi-process collectors the phase2 area measures against the recipe's (kind, workers)
COLLECTORS: tuple[tuple[str, int], ...] = (("multi_sync", 2), ("async", 1))


def run(
    quick: bool = False,
    *,
    rollouts: int | None = None,
    rounds: int = 1,
    recipe: str = RECIPE,
    overrides: Sequence[str] = (),
    collectors: Sequence[tuple[str, int]] = COLLECTORS,
    device: str | None = None,
) -> dict[str, float]:
    """``phase2_collect_frames_per_s``, ``phase2_update_frames_per_s`` and
    ``phase2_frames_per_s`` of the recipe's collector (medians over ``rollouts`` rollouts +
    updates in each of ``rounds`` rounds), the minutes the recipe's phase-2 frames would take
    at that rate (evaluation not counted), and the same three rates of each multi-process
    collector of ``collectors`` (``phase2_{kind}_*``; collection = rollout frames over the
    seconds the training process waited for the rollout) with its end-to-end ratio to the
    recipe's (``phase2_{kind}_over_{recipe's kind}``). Each round runs every collector in turn
    (a fresh one, after one warm-up rollout + update, so that the workers' start is not
    counted), so that a change of the machine's load hits them alike. ``device``: the recipe's
    ``device`` for the networks, the loss and the rollouts (the simulation stays on the CPU)."""
    from c3po.train.recipe import phase_config

    if device is not None:
        overrides = [*overrides, f"device={device}"]
    rec = load_bench_recipe(recipe, overrides)
    rollouts = rollouts or (1 if quick else 3)
    base = phase_config(rec, 2).collector
    kinds = [(base.kind, base.workers)] + [c for c in collectors if c[0] != base.kind]
    rates: dict[str, dict[str, list[float]]] = {}
    cfg = None
    for _ in range(rounds):
        for kind, workers in kinds:
            setting = [f"phase2.collector.kind={kind}", f"phase2.collector.workers={workers}"]
            trainer = make_trainer(load_bench_recipe(recipe, [*overrides, *setting]))
            cfg = trainer.cfg
            with torch_threads(trainer.cfg.num_threads):
                torch.manual_seed(0)
                got = train_rates(trainer, rollouts)
            for name, values in got.items():
                rates.setdefault(kind, {}).setdefault(name, []).extend(values)
    mine = rates[base.kind]
    total = median(mine["total"])
    figures = {
        "phase2_collect_frames_per_s": median(mine["collect"]),
        "phase2_update_frames_per_s": median(mine["update"]),
        "phase2_frames_per_s": total,
        "phase2_recipe_frames_estimate_min": cfg.frames / total / 60,
    }
    for kind, _ in kinds[1:]:
        other = median(rates[kind]["total"])
        figures |= {
            f"phase2_{kind}_collect_frames_per_s": median(rates[kind]["collect"]),
            f"phase2_{kind}_update_frames_per_s": median(rates[kind]["update"]),
            f"phase2_{kind}_frames_per_s": other,
            f"phase2_{kind}_over_{base.kind}": other / total,
        }
    return figures


# --------------------------------------------------------------------------------------------
# The choices


def compare(variants: dict[str, Callable[[], float]], repeats: int) -> dict[str, float]:
    """Median rate of each variant over ``repeats`` rounds; the variants alternate within each
    round, so that a change of the machine's load hits them alike."""
    rates: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            rates[name].append(fn())
    return {name: median(values) for name, values in rates.items()}


def ratio_figures(metric: str, rates: dict[str, float], base: str) -> dict[str, float]:
    """``{metric}_{variant}`` for every variant and ``{metric}_{variant}_over_{base}``."""
    out = {f"{metric}_{name}": rate for name, rate in rates.items()}
    for name, rate in rates.items():
        if name != base:
            out[f"{metric}_{name}_over_{base}"] = rate / rates[base]
    return out


def update_rate(trainer: Trainer, data: Any, threads: int | None = None) -> float:
    """Frames/s of one PPO update of ``data`` on ``threads`` torch threads."""
    with torch_threads(threads):
        start = time.perf_counter()
        trainer.update(data)
        return data.numel() / (time.perf_counter() - start)


def collect_rate(trainer: Trainer, rollouts: int) -> float:
    """Median collection frames/s over ``rollouts`` rollouts after a warm-up one."""
    return median([data.numel() / s for data, s in trainer.batches(rollouts + 1)][1:])


def bare_update_rate(trainer: Trainer, data: Any) -> float:
    """Frames/s of the same update written in plain torch, without TorchRL's loss, replay
    buffer or TensorDict: per epoch GAE over the rollout (TorchRL's functional
    ``generalized_advantage_estimate``, the critic on all frames), then minibatches without
    replacement of the same networks with the clipped objective, the value and entropy terms,
    normalised advantages, gradient clipping and fused Adam. The floor the TorchRL update
    could reach on this machine."""
    from torchrl.objectives.value.functional import generalized_advantage_estimate

    from c3po.envs.factory import ACTOR_KEY
    from c3po.train.phase2 import CRITIC_KEYS, _optimizer

    ppo = trainer.cfg.ppo
    actor = trainer.policy.module[0].module  # z_skel -> (loc, scale)
    critic = trainer.critic.module
    key = CRITIC_KEYS[trainer.cfg.model.critic]
    state, next_state = data[key], data["next", key]
    reward, done = data["next", "reward"], data["next", "done"]
    terminated = data["next", "terminated"]
    z, action = data[ACTOR_KEY].reshape(-1, data[ACTOR_KEY].shape[-1]), data["action"]
    action = action.reshape(-1, action.shape[-1])
    params = list(actor.parameters()) + list(critic.parameters())
    optim = _optimizer([{"params": params, "lr": ppo.actor_lr}], ppo.adam_eps, torch.device("cpu"))
    gen = torch.Generator().manual_seed(0)
    start = time.perf_counter()
    with torch.no_grad():
        old = torch.distributions.Normal(*actor(z)).log_prob(action).sum(-1)
    flat_state = state.reshape(-1, state.shape[-1])
    for _ in range(ppo.epochs):
        with torch.no_grad():
            advantage, target = generalized_advantage_estimate(
                ppo.gamma, ppo.lmbda, critic(state), critic(next_state), reward, done, terminated
            )
        advantage, target = advantage.reshape(-1), target.reshape(-1)
        for rows in torch.randperm(len(z), generator=gen).split(ppo.minibatch_size):
            dist = torch.distributions.Normal(*actor(z[rows]))
            ratio = (dist.log_prob(action[rows]).sum(-1) - old[rows]).exp()
            adv = advantage[rows]
            adv = (adv - adv.mean()) / adv.std().clamp_min(1e-6)
            clipped = ratio.clamp(1 - ppo.clip_epsilon, 1 + ppo.clip_epsilon)
            objective = -torch.minimum(ratio * adv, clipped * adv).mean()
            value = critic(flat_state[rows]).squeeze(-1)
            loss_critic = ppo.critic_coeff * (value - target[rows]).pow(2).mean()
            entropy = dist.entropy().sum(-1).mean()
            total = objective + loss_critic - ppo.entropy_coeff * entropy
            optim.zero_grad(set_to_none=True)
            total.backward()
            torch.nn.utils.clip_grad_norm_(params, ppo.max_grad_norm)
            optim.step()
    return len(z) / (time.perf_counter() - start)


def gae_figures(trainer: Trainer, data: Any, repeats: int, update_rate: float) -> dict:
    """Seconds of one advantage pass over the rollout (the value estimator, no gradient) and
    the share of the update the ``epochs`` passes take (``_ppo_update`` recomputes the
    advantage before each epoch, as TorchRL's PPO example does)."""

    def one_pass() -> float:
        start = time.perf_counter()
        with torch.no_grad():
            trainer.loss.value_estimator(data)
        return 1.0 / (time.perf_counter() - start)

    seconds = 1.0 / compare({"gae": one_pass}, max(repeats, 3))["gae"]
    update_s = data.numel() / update_rate
    return {"gae_pass_s": seconds, "update_gae_share": trainer.cfg.ppo.epochs * seconds / update_s}


def run_choices(
    quick: bool = False,
    *,
    repeats: int | None = None,
    rollouts: int | None = None,
    recipe: str = RECIPE,
    overrides: Sequence[str] = (),
    compile_nets: bool = True,
) -> dict[str, float]:
    """The rates of the variants of each choice and their ratios to the recipe's choice
    (``*_over_*``): updates of one rollout (after a warm-up update), collection over fresh
    rollouts. ``compile_nets=False`` leaves out ``torch.compile`` (its first update compiles
    for several seconds)."""
    rec = load_bench_recipe(recipe, overrides)
    repeats = repeats or (1 if quick else 3)
    rollouts = rollouts or (1 if quick else 2)
    torch.manual_seed(0)
    trainer = make_trainer(rec)
    threads = trainer.cfg.num_threads
    figures: dict[str, float] = {}
    with torch_threads(threads):
        data, _ = next(iter(trainer.batches(1)))
        trainer.update(data)  # warm-up: Adam's state, the first minibatches
        optims = {"fused": trainer.optim, **{k: make_optimizer(trainer, k) for k in OPTIMIZERS[1:]}}
        losses = {"nonfunctional": trainer.loss, "functional": make_loss(trainer, True)}

        def variant(n_threads: int = threads, optim: str = "fused", loss: str = "nonfunctional"):
            def fn() -> float:
                trainer.optim, trainer.loss = optims[optim], losses[loss]
                return update_rate(trainer, data, n_threads)

            return fn

        r = compare({"threads1": variant(1), "threads2": variant(2)}, repeats)
        figures |= ratio_figures("update_frames_per_s", r, "threads1")
        r = compare({k: variant(optim=k) for k in OPTIMIZERS}, repeats)
        figures |= ratio_figures("update_frames_per_s", r, "fused")
        r = compare({k: variant(loss=k) for k in losses}, repeats)
        figures |= ratio_figures("update_frames_per_s", r, "nonfunctional")
        shifted = {"unshifted": make_loss(trainer, shifted=False), "shifted": trainer.loss}
        r = compare({k: lambda k=k: _with_loss(trainer, shifted[k], data) for k in shifted},
                    repeats)  # fmt: skip
        figures |= ratio_figures("update_frames_per_s", r, "unshifted")
        r = compare({"float32": variant(), "bfloat16": lambda: _bfloat16_rate(trainer, data)},
                    repeats)  # fmt: skip
        figures |= ratio_figures("update_frames_per_s", r, "float32")
        r = compare(
            {"torchrl": variant(), "bare": lambda: bare_update_rate(trainer, data)}, repeats
        )
        figures |= ratio_figures("update_frames_per_s", r, "torchrl")
        figures |= gae_figures(trainer, data, repeats, r["torchrl"])
        trainer.optim, trainer.loss = optims["fused"], losses["nonfunctional"]
        r = {f"n{n}": collect_rate(make_trainer(rec, num_envs=n), rollouts) for n in (8, 32)}
        figures |= ratio_figures("collect_frames_per_s", r, "n8")
        if compile_nets:
            figures |= compile_figures(rec, data, repeats, rollouts)
    return figures


def _with_loss(trainer: Trainer, loss: Any, data: Any) -> float:
    """The update rate with ``loss`` in place of the trainer's (put back afterwards)."""
    mine, trainer.loss = trainer.loss, loss
    try:
        return update_rate(trainer, data)
    finally:
        trainer.loss = mine


def _bfloat16_rate(trainer: Trainer, data: Any) -> float:
    """The update rate with ``phase2.ppo.autocast=bfloat16`` (the recipe's networks)."""
    cfg = trainer.cfg
    trainer.cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, autocast="bfloat16"))
    try:
        return update_rate(trainer, data)
    finally:
        trainer.cfg = cfg


def compile_figures(recipe: Any, data: Any, repeats: int, rollouts: int) -> dict[str, float]:
    """Update and collection rates with the actor and critic MLPs under ``torch.compile``
    against eager ones, the seconds of the first compiled update (the compilation, shorter
    where inductor's cache holds the graphs) and the number of graphs it compiled; then the
    update with the whole ``ClipPPOLoss`` compiled (``phase2.ppo.compile``) against the eager
    one, and its first update's seconds.

    Both use GAE without ``vmap``: TorchRL's GAE calls the critic under ``torch.func.vmap``,
    which a compiled module cannot run from eager code; dynamo then skips the compiled
    modules' wrapper frame for good and every compiled network silently runs eagerly."""
    from torch._dynamo.utils import counters

    eager = make_trainer(recipe)
    compiled = make_trainer(recipe, compile_nets=True)
    for trainer in (eager, compiled):
        trainer.loss = make_loss(trainer, deactivate_vmap=True)
        trainer.optim = make_optimizer(trainer, "fused")
    eager.update(data)
    graphs = counters["stats"]["unique_graphs"]
    start = time.perf_counter()
    compiled.update(data)
    first = time.perf_counter() - start
    graphs = counters["stats"]["unique_graphs"] - graphs
    r = compare(
        {
            "eager": lambda: update_rate(eager, data),
            "compiled": lambda: update_rate(compiled, data),
        },
        repeats,
    )
    c = {"eager": collect_rate(eager, rollouts), "compiled": collect_rate(compiled, rollouts)}
    # the whole loss, forward and backward (phase2.ppo.compile), against the recipe's eager one
    plain, whole = make_trainer(recipe), make_trainer(recipe)
    whole.loss.compile(dynamic=False)
    plain.update(data)
    start = time.perf_counter()
    whole.update(data)
    loss_first = time.perf_counter() - start
    loss_r = compare(
        {
            "eager": lambda: update_rate(plain, data),
            "loss_compiled": lambda: update_rate(whole, data),
        },
        repeats,
    )
    return {
        **ratio_figures("update_frames_per_s", r, "eager"),
        **ratio_figures("collect_frames_per_s", c, "eager"),
        "compile_first_update_s": first,
        "compile_graphs": float(graphs),  # 0: the networks ran eagerly after all
        "update_frames_per_s_loss_compiled_over_eager": loss_r["loss_compiled"] / loss_r["eager"],
        "compile_loss_first_update_s": loss_first,
    }
