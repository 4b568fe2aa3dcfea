"""The ensemble of seeds (``phase2.model.ensemble``): the actor commands the mean of ``k``
actors of the same options, each trained by phase 2 from a seed of its own; the first is the
actor a single-seed run trains, the others differ; the saved policy reloads, fine-tunes and
exports as one actor."""

from __future__ import annotations

import shutil

import pytest
import torch

from c3po.policies.actor import (
    ActorMean,
    KeptJoints,
    PriorResidual,
    actor_from_state,
    make_actor_net,
)
from c3po.policies.model_config import ModelConfig
from c3po.utils.errors import C3POError


def test_the_mean_of_the_members_and_its_state_reload():
    cfg = ModelConfig(actor_input="keypoints", action="joints", prior="auto", history=1,
                      ensemble=3, hidden_size=8, num_layers=1)  # fmt: skip
    net = make_actor_net(2 * 19, 4, cfg)
    assert isinstance(net, ActorMean) and len(net.members) == 3
    assert all(isinstance(m, PriorResidual) for m in net.members)
    for i, m in enumerate(net.members):  # three different corrections
        with torch.no_grad():
            m.net[-1].bias.fill_(float(i))
    x = torch.randn(5, 38)
    mean = torch.stack([m(x) for m in net.members]).mean(0)
    torch.testing.assert_close(net(x), mean)
    torch.testing.assert_close(net(x), x[:, :4] + 1.0)  # the corrections 0, 1, 2 averaged
    with pytest.raises(ValueError, match="two members"):
        ActorMean([net.members[0]])


def test_the_recipe_refuses_an_ensemble_it_cannot_train():
    from c3po.train.recipe import load_recipe

    assert load_recipe("nao").phase2.model.ensemble == 1  # the default recipe's
    with pytest.raises(C3POError, match="phase2.model.ensemble"):
        load_recipe("nao", ["phase2.model.ensemble=0"])
    with pytest.raises(C3POError, match="phase2.model.ensemble.*direct"):
        load_recipe("nao-paper", ["phase2.model.ensemble=2"])


def test_an_ensemble_run_trains_its_members_from_their_own_seeds(tmp_path):
    """Member 0 is the actor of the same run with one seed, weight for weight; member 1 differs;
    phase 3 fine-tunes both (widened to the hands' inputs); the saved policy's ONNX file computes
    what torch computes."""
    from c3po.deploy.export import check_onnx, export_onnx, load_step
    from c3po.policies.checkpoint import load_checkpoint
    from c3po.robots import load_robot
    from c3po.train.recipe import load_recipe
    from c3po.train.run import train

    single, ens = tmp_path / "single", tmp_path / "ensemble"
    train(load_recipe("nao", ["budget=smoke", "phases=[1,2]", f"run_dir={single}"]),
          progress=False)  # fmt: skip
    ens.mkdir()
    shutil.copy(single / "phase1.pt", ens / "phase1.pt")  # the same phase 1
    train(load_recipe("nao", ["budget=smoke", "phase2.model.ensemble=2", "resume=true",
                              f"run_dir={ens}"]), progress=False)  # fmt: skip
    nao = load_robot("nao")
    state = lambda run, phase: load_checkpoint(run / f"phase{phase}.pt").state  # noqa: E731
    _, one = actor_from_state(state(single, 2))
    _, two = actor_from_state(state(ens, 2))
    assert isinstance(two, ActorMean) and len(two.members) == 2
    first, second = (dict(m.named_parameters()) for m in two.members)
    for name, p in one.named_parameters():
        torch.testing.assert_close(first[name], p, rtol=0, atol=0)
    assert (first["net.1.weight"] - second["net.1.weight"]).abs().max() > 1e-3
    _, tuned = actor_from_state(state(ens, 3))
    assert isinstance(tuned, ActorMean) and len(tuned.members) == 2
    for before, after in zip(two.members, tuned.members, strict=True):
        assert isinstance(after, KeptJoints)  # NAO's phase 3 keeps each member's arms
        after = after.tuned
        assert after.net[1].in_features > before.net[1].in_features  # the hands' inputs
        assert after.familiar is not None and bool(after.familiar.fitted)
        torch.testing.assert_close(after.familiar.centers, before.familiar.centers)
    step = load_step(ens, nao)
    assert check_onnx(step, export_onnx(step, tmp_path / "p.onnx", nao)) < 1e-4


def test_phase3_fine_tunes_each_member_on_its_own_objective():
    """Each member moves as it would fine-tuned alone (Adam's steps do not depend on the loss's
    scale, so the mean of the members' losses moves each one as its own loss would); under the
    objective of their mean a member's step would depend on the other member."""
    import copy
    from types import SimpleNamespace

    from c3po.train.phase3 import _train_direct

    gen = torch.Generator().manual_seed(0)
    x, target = torch.randn(32, 4, generator=gen), torch.randn(32, 3, generator=gen)
    taught = SimpleNamespace(obs=lambda rows: x[rows], space=lambda reward, q: q,
                             target=lambda reward, rows: target[rows])  # fmt: skip
    cfg3 = SimpleNamespace(actor_lr=1e-2, frames_per_batch=16, retain_servo=False,
                           reward="joint", teacher_noise=0.0, retain=0.0)  # fmt: skip

    def fine_tune(nets):
        net = nets[0] if len(nets) == 1 else ActorMean(nets)
        _train_direct(SimpleNamespace(seed=0, logger=None, robot=None), cfg3,
                      SimpleNamespace(actor_net=net), taught, torch.arange(32), list(nets),
                      None, 5, 10, lambda frames: None, SimpleNamespace(update=lambda n: None))  # fmt: skip

    torch.manual_seed(0)
    a, b = torch.nn.Linear(4, 3), torch.nn.Linear(4, 3)
    alone_a, alone_b, start_a = copy.deepcopy(a), copy.deepcopy(b), copy.deepcopy(a)
    fine_tune([a, b])
    fine_tune([alone_a])
    fine_tune([alone_b])
    torch.testing.assert_close(a.weight, alone_a.weight, rtol=0, atol=1e-5)
    torch.testing.assert_close(b.weight, alone_b.weight, rtol=0, atol=1e-5)
    assert (a.weight - start_a.weight).abs().max() > 1e-3  # it did move
