"""The device path: networks, losses and rollouts on the recipe's ``device``, the simulation
on the CPU, evaluation and checkpoints on the CPU. Each test runs on the CPU and, where a GPU
is present, on CUDA too (benchmarks/gpu_check.sh runs them there)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from c3po.policies.phase1_models import untrained_models
from c3po.robots import load_robot
from c3po.train import phase2
from c3po.train.recipe import load_recipe, phase_config

# the CUDA variants exist only where a GPU does: a CPU machine runs (and reports) the CPU ones
DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
TINY = [
    "phase2.env.num_envs=2", "phase2.ppo.frames_per_batch=64", "phase2.ppo.minibatch_size=32",
    "phase2.ppo.epochs=1", "phase2.model.hidden_size=32", "phase2.model.num_layers=1",
]  # fmt: skip


def _ctx(device, *extra):
    recipe = load_recipe("nao-paper", [*TINY, f"device={device}", *extra])
    return SimpleNamespace(recipe=recipe, robot=load_robot("nao")), phase_config(recipe, 2)


@pytest.mark.parametrize("device", DEVICES)
def test_ppo_update_runs_on_the_device_and_the_simulation_on_the_cpu(device):
    ctx, cfg = _ctx(device, "value=mc3")
    models = untrained_models(ctx.robot, 0)
    parts = phase2.make_ppo_parts(ctx, cfg, models, seed=0, device=device)
    assert parts.env.device == torch.device("cpu")
    assert {p.device.type for p in parts.policy.parameters()} == {torch.device(device).type}
    collector = phase2.make_collector(ctx, cfg, models, parts, total_frames=64, device=device)
    data = next(iter(collector))
    collector.shutdown()
    assert data.device.type == torch.device(device).type and data.batch_size == (2, 32)
    before = [p.detach().clone() for p in parts.policy.parameters()]
    stats = phase2._ppo_update(data, parts.loss, parts.optim, parts.buffer, parts.policy,
                               parts.critic, cfg.ppo)  # fmt: skip
    assert all(isinstance(v, float) for v in stats.values())
    assert any(not torch.equal(a, b) for a, b in zip(before, parts.policy.parameters(),
                                                     strict=True))  # fmt: skip
    cpu = phase2.on_cpu(parts.policy)
    assert {p.device.type for p in cpu.parameters()} == {"cpu"}
    assert (cpu is parts.policy) == (device == "cpu")  # a copy only off the CPU


@pytest.mark.parametrize("device", DEVICES)
def test_bfloat16_autocast_trains_the_float32_parameters(device):
    """``phase2.ppo.autocast=bfloat16``: the losses' forward in bfloat16, the parameters,
    gradients and Adam in float32; the losses agree with float32 to bfloat16's precision."""
    ctx, cfg = _ctx(device, "phase2.ppo.autocast=bfloat16")
    models = untrained_models(ctx.robot, 0)
    torch.manual_seed(0)
    parts = phase2.make_ppo_parts(ctx, cfg, models, seed=0, device=device)
    collector = phase2.make_collector(ctx, cfg, models, parts, total_frames=64, device=device)
    data = next(iter(collector))
    collector.shutdown()
    with torch.no_grad():
        parts.loss.value_estimator(data)
        full = parts.loss(data)
        with phase2.autocast(cfg.ppo, device):
            half = parts.loss(data)
    assert half["loss_critic"].dtype == torch.float32  # the loss reduces in float32
    assert float(half["loss_critic"]) == pytest.approx(float(full["loss_critic"]), rel=0.05)
    phase2._ppo_update(data, parts.loss, parts.optim, parts.buffer, parts.policy, parts.critic,
                       cfg.ppo)  # fmt: skip
    assert {p.dtype for p in parts.policy.parameters()} == {torch.float32}
    assert all(torch.isfinite(p).all() for p in parts.policy.parameters())


@pytest.mark.parametrize("device", DEVICES)
def test_direct_actor_trains_on_the_device_and_returns_on_the_cpu(device):
    from c3po.train.phase2_direct import fit_direct

    ctx, cfg = _ctx(device, "phase2.direct.epochs=1", "phase2.direct.window=4",
                    "phase2.model.actor_input=keypoints", "phase2.model.action=joints")  # fmt: skip
    ctx.progress, ctx.logger, ctx.seed = False, None, 0
    net = fit_direct(ctx, cfg, untrained_models(ctx.robot, 0), log=False)
    assert {p.device.type for p in net.parameters()} == {"cpu"}
    assert all(torch.isfinite(p).all() for p in net.parameters())


@pytest.mark.parametrize("device", DEVICES)
def test_phase1_trainer_moves_each_epoch_to_the_model(device):
    from c3po.policies.networks import robot_vae
    from c3po.train.phase1 import VAETrainer

    vae = robot_vae(14).to(device)
    trainer = VAETrainer(vae, lr=1e-3, weight_decay=0.0, batch_size=32, beta=0.0)
    q = torch.rand(100, 14)  # on the CPU, as the prepared data
    first = trainer.epoch(q, torch.Generator().manual_seed(0))
    for _ in range(5):
        last = trainer.epoch(q, torch.Generator().manual_seed(0))
    assert last["mse"] < first["mse"]
