"""The phase-2 value estimators: n-step MC returns (paper Eq. 12) and the registry by name."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE, TD0Estimator, TDLambdaEstimator

from c3po.objectives import ESTIMATOR_NAMES, parse_value_shortcut
from c3po.objectives.value import (
    ESTIMATORS,
    VALID_KEY,
    NStepMCEstimator,
    configure_estimator,
    make_value_estimator,
    nstep_mc_return,
)
from c3po.utils.errors import C3POError

D = 3  # critic input size in these tests


def _col(values, dtype=torch.float32) -> torch.Tensor:
    return torch.tensor(values, dtype=dtype).unsqueeze(-1)


def _reference(reward, done, terminated, n, gamma):
    """Plain-loop Eq. 12 on one [T] sequence: (G, cut_short) lists."""
    T = len(reward)
    returns, cut = [], []
    for t in range(T):
        g, m, last = 0.0, 0, t
        for k in range(n):
            if t + k >= T:
                break
            g += gamma**k * reward[t + k]
            m, last = m + 1, t + k
            if done[t + k]:
                break
        returns.append(g)
        cut.append(m < n and not terminated[last])
    return returns, cut


def _rollout(batch, key="z_skel", reward=None, done=None, terminated=None, seed=0) -> TensorDict:
    """A rollout tensordict of batch shape ``batch`` (time last) with critic inputs at root
    and under "next"."""
    gen = torch.Generator().manual_seed(seed)
    shape = (*batch, 1)
    reward = torch.rand(shape, generator=gen) if reward is None else reward
    done = torch.zeros(shape, dtype=torch.bool) if done is None else done
    terminated = done.clone() if terminated is None else terminated
    return TensorDict(
        {
            key: torch.randn(*batch, D, generator=gen),
            "next": {
                key: torch.randn(*batch, D, generator=gen),
                "reward": reward,
                "done": done,
                "terminated": terminated,
            },
        },
        batch_size=batch,
    )


def _linear_critic(key: str = "z_skel", out_key: str = "state_value") -> TensorDictModule:
    """V(x) = sum(x) + 0.5: easy to recompute by hand."""
    lin = nn.Linear(D, 1)
    with torch.no_grad():
        lin.weight.fill_(1.0)
        lin.bias.fill_(0.5)
    return TensorDictModule(lin, in_keys=[key], out_keys=[out_key])


def _v(x: torch.Tensor) -> torch.Tensor:
    return x.sum(-1, keepdim=True) + 0.5


# --- the return of Eq. 12 ------------------------------------------------------------------


def test_one_step_return_is_the_reward():
    reward = _col([0.3, -1.0, 2.0, 0.5])
    ret, cut = nstep_mc_return(
        reward, torch.zeros_like(reward, dtype=torch.bool), n_steps=1, gamma=0.98
    )
    torch.testing.assert_close(ret, reward)
    assert not cut.any()  # a one-reward window is never short


def test_three_step_return_without_done():
    reward = _col([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    ret, cut = nstep_mc_return(reward, torch.zeros(6, 1, dtype=torch.bool), n_steps=3, gamma=0.5)
    # G_t = r_t + r_{t+1} / 2 + r_{t+2} / 4; the last two windows run out of rollout
    torch.testing.assert_close(ret, _col([2.75, 4.5, 6.25, 8.0, 8.0, 6.0]))
    assert cut.squeeze(-1).tolist() == [False, False, False, False, True, True]


def test_termination_in_the_middle_cuts_the_sum_exactly():
    reward = _col([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    done = _col([0, 0, 1, 0, 0, 0], torch.bool)
    ret, cut = nstep_mc_return(reward, done, done, n_steps=3, gamma=0.5)
    # the window of t=1 ends after r_2 (done at 2): 2 + 3/2; the window of t=0 just fits
    torch.testing.assert_close(ret, _col([2.75, 3.5, 3.0, 8.0, 8.0, 6.0]))
    # ended by a termination: exact returns, not cut short
    assert cut.squeeze(-1).tolist() == [False, False, False, False, True, True]


def test_truncation_in_the_middle_cuts_the_sum_and_marks_it_short():
    reward = _col([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    done = _col([0, 0, 1, 0, 0, 0], torch.bool)
    ret, cut = nstep_mc_return(reward, done, torch.zeros_like(done), n_steps=3, gamma=0.5)
    torch.testing.assert_close(ret, _col([2.75, 3.5, 3.0, 8.0, 8.0, 6.0]))
    assert cut.squeeze(-1).tolist() == [False, True, True, False, True, True]


def test_horizon_longer_than_the_rollout():
    reward = _col([1.0, 1.0, 1.0, 1.0])
    done = torch.zeros(4, 1, dtype=torch.bool)
    ret, cut = nstep_mc_return(reward, done, n_steps=10, gamma=0.5)
    torch.testing.assert_close(ret, _col([1.875, 1.75, 1.5, 1.0]))
    assert cut.all()
    # if the rollout ends on a termination, all these sums are complete
    done[-1] = True
    _, cut = nstep_mc_return(reward, done, done, n_steps=10, gamma=0.5)
    assert not cut.any()


def test_bootstrap_completes_only_the_cut_short_windows():
    reward = _col([1.0, 2.0, 3.0, 4.0])
    done = _col([0, 1, 0, 0], torch.bool)  # a truncation at t=1
    v_next = _col([10.0, 20.0, 30.0, 40.0])
    ret, cut = nstep_mc_return(
        reward, done, torch.zeros_like(done), n_steps=2, gamma=0.5, next_state_value=v_next
    )
    # t=0: complete (1 + 2/2); t=1: r_1 + V(s'_1)/2; t=2: complete; t=3: r_3 + V(s'_3)/2
    torch.testing.assert_close(ret, _col([2.0, 2.0 + 10.0, 5.0, 4.0 + 20.0]))
    assert cut.squeeze(-1).tolist() == [False, True, False, True]


def test_batch_rows_match_each_row_alone_and_the_plain_loop():
    gen = torch.Generator().manual_seed(3)
    N, T, n, gamma = 4, 11, 3, 0.9
    reward = torch.randn(N, T, 1, generator=gen)
    done = torch.zeros(N, T, 1, dtype=torch.bool)
    done[0, 4] = done[1, 1] = done[1, 7] = done[2, 9] = True  # row 3: no done
    terminated = done.clone()
    terminated[1, 7] = False  # one truncation
    ret, cut = nstep_mc_return(reward, done, terminated, n_steps=n, gamma=gamma)
    for i in range(N):
        row_ret, row_cut = nstep_mc_return(
            reward[i], done[i], terminated[i], n_steps=n, gamma=gamma
        )
        torch.testing.assert_close(ret[i], row_ret)
        assert torch.equal(cut[i], row_cut)
        ref_ret, ref_cut = _reference(
            reward[i, :, 0].tolist(), done[i, :, 0].tolist(), terminated[i, :, 0].tolist(), n, gamma
        )
        torch.testing.assert_close(ret[i, :, 0], torch.tensor(ref_ret))
        assert cut[i, :, 0].tolist() == ref_cut
    # time as the first dimension gives the same numbers
    ret_t, cut_t = nstep_mc_return(
        reward.transpose(0, 1), done.transpose(0, 1), terminated.transpose(0, 1),
        n_steps=n, gamma=gamma, time_dim=0,
    )  # fmt: skip
    torch.testing.assert_close(ret_t.transpose(0, 1), ret)
    assert torch.equal(cut_t.transpose(0, 1), cut)


# --- NStepMCEstimator ----------------------------------------------------------------------


@pytest.mark.parametrize("key", ["z_skel", "cyclic_state"])
def test_advantage_is_return_minus_value_for_both_critic_inputs(key):
    N, T, n, gamma = 3, 7, 3, 0.98
    done = torch.zeros(N, T, 1, dtype=torch.bool)
    done[1, 2] = True  # a termination in env 1
    td = _rollout((N, T), key=key, done=done)
    est = NStepMCEstimator(value_network=_linear_critic(key), gamma=gamma, n_steps=n)
    est(td)
    G, cut = nstep_mc_return(td["next", "reward"], done, done, n_steps=n, gamma=gamma)
    V = _v(td[key])
    valid = ~cut.squeeze(-1)
    assert td[VALID_KEY].shape == (N, T) and torch.equal(td[VALID_KEY], valid)
    # the last n-1 steps of every env are left out, the rest are exact
    assert valid[:, : T - n + 1].all() and not valid[:, T - n + 1 :].any()
    torch.testing.assert_close(td["value_target"][valid], G[valid])
    torch.testing.assert_close(td["advantage"][valid], (G - V)[valid])
    torch.testing.assert_close(td["advantage"][~valid], torch.zeros_like(V[~valid]))
    torch.testing.assert_close(td["value_target"][~valid], V[~valid])
    torch.testing.assert_close(td["state_value"], V)


def test_flat_rollout_and_custom_keys():
    T = 6
    reward = _col([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    td = _rollout((T,), reward=reward)
    td.rename_key_(("next", "reward"), ("next", "r2"))
    critic = _linear_critic(out_key="v")
    est = NStepMCEstimator(value_network=critic, gamma=0.5, n_steps=3, tail="truncate")
    est.set_keys(reward="r2", value="v", advantage="adv", value_target="ret")
    est(td)
    torch.testing.assert_close(td["ret"], _col([2.75, 4.5, 6.25, 8.0, 8.0, 6.0]))
    torch.testing.assert_close(td["adv"], td["ret"] - _v(td["z_skel"]))
    assert VALID_KEY not in td.keys()  # only tail="mask" writes the mask


def test_time_dimension_named_or_given():
    td = _rollout((3, 8), seed=5)
    td["next", "done"][2, 3] = True
    td["next", "terminated"][2, 3] = True
    est = NStepMCEstimator(value_network=_linear_critic(), gamma=0.9, n_steps=3)
    ref = est(td.clone())
    # the same rollout stored time-first, found by the dimension name or by time_dim
    flipped = td.transpose(0, 1).contiguous()
    flipped.names = ["time", None]
    out = est(flipped.clone())
    torch.testing.assert_close(out["value_target"].transpose(0, 1), ref["value_target"])
    assert torch.equal(out[VALID_KEY].transpose(0, 1), ref[VALID_KEY])
    flipped.names = [None, None]
    out = NStepMCEstimator(value_network=_linear_critic(), gamma=0.9, n_steps=3, time_dim=0)(
        flipped
    )
    torch.testing.assert_close(out["advantage"].transpose(0, 1), ref["advantage"])
    # value_estimate returns the plain return, the shorter sum on the tail
    G, _ = nstep_mc_return(td["next", "reward"], td["next", "done"], n_steps=3, gamma=0.9)
    torch.testing.assert_close(est.value_estimate(td), G)


def test_bootstrap_tail_reads_the_next_critic_input():
    T, n, gamma = 5, 3, 0.5
    td = _rollout((T,), reward=_col([1.0, 2.0, 3.0, 4.0, 5.0]))
    est = NStepMCEstimator(value_network=_linear_critic(), gamma=gamma, n_steps=n, tail="bootstrap")
    est(td)
    v_end = _v(td["next", "z_skel"][-1]).item()  # V of the observation after the last step
    expected = [2.75, 4.5, 6.25, 4.0 + 2.5 + 0.25 * v_end, 5.0 + 0.5 * v_end]
    torch.testing.assert_close(td["value_target"], _col(expected))


def test_value_target_is_detached_even_from_a_trainable_critic():
    td = _rollout((2, 6))
    # critic inputs that carry gradients (e.g. from an encoder) at both t and t+1
    td["z_skel"].requires_grad_(True)
    td["next", "z_skel"].requires_grad_(True)
    critic = _linear_critic()
    for tail in ("mask", "truncate", "bootstrap"):
        data = td.clone(False)
        NStepMCEstimator(value_network=critic, n_steps=3, tail=tail)(data)
        assert not data["value_target"].requires_grad and not data["advantage"].requires_grad
        data = td.clone(False)
        NStepMCEstimator(value_network=critic, n_steps=3, tail=tail, differentiable=True)(data)
        assert not data["value_target"].requires_grad  # the target never carries gradients
        assert data["advantage"].requires_grad  # ...the advantage does, through V(s_t)
    assert all(p.requires_grad for p in critic.parameters())  # the critic is left trainable


def test_bad_options_raise_one_line_errors():
    with pytest.raises(C3POError, match="n_steps must be an integer >= 1"):
        NStepMCEstimator(value_network=None, n_steps=0)
    with pytest.raises(C3POError, match="tail must be one of mask, truncate, bootstrap"):
        NStepMCEstimator(value_network=None, tail="drop")
    with pytest.raises(C3POError, match=r"gamma must be in \(0, 1\]"):
        make_value_estimator("gae", value_network=None, gamma=1.5)
    with pytest.raises(C3POError, match="unknown value estimator 'td1': expected one of td0, gae"):
        make_value_estimator("td1", value_network=None)


# --- with ClipPPOLoss ----------------------------------------------------------------------


def _ppo(key: str = "z_skel") -> ClipPPOLoss:
    torch.manual_seed(0)
    body = nn.Sequential(nn.Linear(D, 4), NormalParamExtractor())
    actor = ProbabilisticActor(
        TensorDictModule(body, in_keys=["z_skel"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"],
        distribution_class=TanhNormal,
        return_log_prob=True,
    )
    critic = ValueOperator(nn.Linear(D, 1), in_keys=[key])
    return ClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=0.2,
        entropy_coeff=5e-3,
        critic_coeff=1.0,
        normalize_advantage=True,
    )


def _ppo_rollout(loss: ClipPPOLoss, key: str, N: int = 2, T: int = 6) -> TensorDict:
    done = torch.zeros(N, T, 1, dtype=torch.bool)
    done[0, 2] = True
    td = _rollout((N, T), key=key, done=done)
    if key != "z_skel":
        td["z_skel"] = torch.randn(N, T, D)
    with torch.no_grad():
        loss.actor_network(td)
    assert "action_log_prob" in td.keys()
    return td


@pytest.mark.parametrize("key", ["z_skel", "cyclic_state"])
@pytest.mark.parametrize("name", ESTIMATOR_NAMES)
def test_every_registry_name_runs_inside_clip_ppo(name, key):
    loss = _ppo(key)
    est = configure_estimator(loss, name, gamma=0.98, lmbda=0.95, n_steps=3)
    assert loss.value_estimator is est and isinstance(est, ESTIMATORS[name])
    td = _ppo_rollout(loss, key)
    loss.value_estimator(td)
    for out in ("advantage", "value_target"):
        assert td[out].shape == (2, 6, 1) and torch.isfinite(td[out]).all()
        assert not td[out].requires_grad
    losses = loss(td)
    for part in ("loss_objective", "loss_critic", "loss_entropy"):
        assert torch.isfinite(losses[part])
    losses["loss_critic"].backward()  # the critic still trains on those targets
    assert any(p.grad is not None for p in loss.critic_network.parameters())


def test_registry_builds_torchrl_estimators_with_paper_defaults():
    critic = _linear_critic()
    gae = make_value_estimator("gae", value_network=critic)
    assert isinstance(gae, GAE) and gae.gamma.item() == pytest.approx(0.98)
    assert gae.lmbda.item() == pytest.approx(0.95)
    assert isinstance(make_value_estimator("tdlambda", value_network=critic), TDLambdaEstimator)
    td0 = make_value_estimator("td0", value_network=critic, gamma=0.5)
    assert isinstance(td0, TD0Estimator)
    mc = make_value_estimator("mc", value_network=critic, n_steps=5, lmbda=0.3)  # lmbda unused
    assert isinstance(mc, NStepMCEstimator) and mc.n_steps == 5 and mc.tail == "mask"
    # TD(0) is Eq. 3's one-step target r + gamma V(s')
    td = _rollout((5,))
    td0(td)
    expected = td["next", "reward"] + 0.5 * _v(td["next", "z_skel"])
    torch.testing.assert_close(td["value_target"], expected)


def test_make_value_estimator_accepts_the_class_or_an_instance():
    loss = _ppo()
    td = _ppo_rollout(loss, "z_skel")
    loss.make_value_estimator(
        NStepMCEstimator, value_network=loss.critic_network, gamma=0.5, n_steps=2
    )
    a = td.clone()
    loss.value_estimator(a)
    loss.make_value_estimator(
        NStepMCEstimator(value_network=loss.critic_network, gamma=0.5, n_steps=2)
    )
    b = td.clone()
    loss.value_estimator(b)
    torch.testing.assert_close(a["value_target"], b["value_target"])
    r = td["next", "reward"]
    G, _ = nstep_mc_return(r, td["next", "done"], n_steps=2, gamma=0.5)
    valid = a[VALID_KEY]
    torch.testing.assert_close(a["value_target"][valid], G[valid])


def test_clip_ppo_leaves_masked_steps_out_of_the_critic_loss():
    loss = _ppo()
    loss.loss_critic_type = "l2"
    configure_estimator(loss, "mc", n_steps=3)
    td = _ppo_rollout(loss, "z_skel")
    loss.value_estimator(td)
    valid = td[VALID_KEY]
    assert 0 < valid.sum() < valid.numel()
    with torch.no_grad():
        v = loss.critic_network(td.clone())["state_value"]
        expected = (td["value_target"] - v).pow(2)[valid].mean()
        got = loss(td)["loss_critic"]
    torch.testing.assert_close(got, expected)


# --- names ---------------------------------------------------------------------------------


def test_value_shortcuts():
    assert parse_value_shortcut("mc3") == ("mc", 3)
    assert parse_value_shortcut("mc1") == ("mc", 1)
    assert parse_value_shortcut("gae") == ("gae", None)
    assert parse_value_shortcut("td0") == ("td0", None)
    for bad in ("mc0", "mcx", "td2"):
        with pytest.raises(C3POError, match="expected one of td0, gae, tdlambda, mc or mcN"):
            parse_value_shortcut(bad)
    assert tuple(ESTIMATORS) == ESTIMATOR_NAMES == ("td0", "gae", "tdlambda", "mc")


def test_estimator_names_import_without_torchrl():
    code = (
        "import sys; from c3po.objectives.names import ESTIMATOR_NAMES; "
        "import c3po.objectives; assert 'torchrl' not in sys.modules, 'torchrl imported'; "
        "print(','.join(ESTIMATOR_NAMES))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "td0,gae,tdlambda,mc"
