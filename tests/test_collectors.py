"""Phase 2's collectors: the lean running normalisation, statistics shared across worker
processes, and TorchRL's multi-process collectors built from the recipe."""

from __future__ import annotations

import warnings

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import VecNormV2

from c3po.bench.env import load_bench_recipe
from c3po.bench.phase2 import make_trainer
from c3po.envs.factory import LeanVecNorm, obs_norm_state, share_obs_norm

TINY = (
    "phase2.ppo.frames_per_batch=32", "phase2.ppo.minibatch_size=16", "phase2.ppo.epochs=1",
    "phase2.model.hidden_size=16", "phase2.model.num_layers=1", "phase2.env.num_envs=4",
)  # fmt: skip


def _count(env) -> int:
    return int(obs_norm_state(env)["state_dict"]["_extra_state"]["count.-|-.z_skel"])


def _env(overrides, **kwargs):
    """The training environment of the paper recipe with ``overrides`` (untrained networks)."""
    from c3po.bench.env import bench_context, phase1_models
    from c3po.train.phase2 import build_env
    from c3po.train.recipe import phase_config

    recipe = load_bench_recipe("nao-paper", overrides)
    ctx = bench_context(recipe)
    return build_env(ctx, phase_config(recipe, 2), phase1_models(ctx.robot), seed=1, **kwargs)


def test_lean_vecnorm_is_vecnormv2_to_the_bit() -> None:
    """Same statistics and outputs as VecNormV2 (reduce_batch_dims), updating and frozen."""
    make = dict(in_keys=["a", "b"], decay=0.999, eps=1e-4, reduce_batch_dims=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref, lean = VecNormV2(**make), LeanVecNorm(**make)
    gen = torch.Generator().manual_seed(0)
    for step in range(60):
        if step == 40:
            ref.freeze(), lean.freeze()
        td = TensorDict(
            a=torch.randn(8, 7, generator=gen) * 3 + 1, b=torch.randn(8, 14, generator=gen),
            c=torch.randn(8, 2, generator=gen), batch_size=[8],
        )  # fmt: skip
        out_ref, out_lean = ref._step(td.clone(), td.clone()), lean._step(td.clone(), td.clone())
        for key in ("a", "b", "c"):
            assert torch.equal(out_ref[key], out_lean[key]), (step, key)
    mine, theirs = lean.state_dict()["_extra_state"], ref.state_dict()["_extra_state"]
    assert int(mine["count.-|-.a"]) == 40 * 8
    for key, value in theirs.items():
        assert torch.equal(value, mine[key]), key


def test_shared_statistics_are_one_set() -> None:
    """An environment attached to the shared statistics updates those the first one reports."""
    trainer = make_trainer(load_bench_recipe("nao-paper", TINY))
    shared = share_obs_norm(trainer.env)  # initialises them with one reset (4 frames)
    assert _count(trainer.env) == 4 and shared["data"].is_shared()
    other = _env(TINY, obs_norm_shared=shared)
    other.rollout(5, break_when_any_done=False)
    assert _count(trainer.env) == 4 + 4 + 5 * 4  # + the other's reset and 5 steps of 4 envs
    mine, theirs = obs_norm_state(trainer.env), obs_norm_state(other)
    for key, value in mine["state_dict"]["_extra_state"].items():
        assert torch.equal(value, theirs["state_dict"]["_extra_state"][key]), key


def test_multi_sync_collector_joins_the_workers_rollouts() -> None:
    """Two worker processes of 2 environments each: one [4, T] rollout per batch, as the
    single collector's, and the workers' steps land in the training process's statistics."""
    recipe = load_bench_recipe(
        "nao-paper", [*TINY, "phase2.collector.kind=multi_sync", "phase2.collector.workers=2"]
    )
    trainer = make_trainer(recipe)
    collector = trainer.collector(2)
    try:
        assert type(collector).__name__ == "MultiSyncCollector"
        before = None
        for data in collector:
            assert data.batch_size == torch.Size([4, 8])
            assert data.names[-1] == "time" and "action_log_prob" in data.keys()
            count = _count(trainer.env)
            if before is not None:
                assert count >= before + 32  # (+ the resets of scenes that ended)
            before = count
            trainer.update(data)
            collector.update_policy_weights_()
    finally:
        collector.shutdown()


@pytest.mark.parametrize(
    ("setting", "field"),
    [
        (["phase2.collector.workers=2"], "phase2.collector.workers"),
        (["phase2.collector.kind=multi_sync", "phase2.collector.workers=3"],
         "phase2.env.num_envs"),
        (["phase2.collector.kind=pool"], "phase2.collector.kind"),
    ],
)  # fmt: skip
def test_collector_settings_are_checked(setting, field) -> None:
    from c3po.utils.errors import C3POError

    with pytest.raises(C3POError, match=field.replace(".", r"\.")):
        load_bench_recipe("nao-paper", setting)
