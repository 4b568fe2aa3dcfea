"""The One Euro filter, the filtered baselines and their tuning on training scenes."""

from __future__ import annotations

import json
import math

import pytest
import torch

from c3po.baselines import make_method
from c3po.baselines.one_euro import (
    OneEuroFilter,
    OneEuroMethod,
    OneEuroParams,
    one_euro,
    smoothing_factor,
    tuned_params,
)
from c3po.evaluate.methods import build_method, get_method
from c3po.robots import load_robot


def test_smoothing_factor_is_the_first_order_low_pass_of_the_cutoff():
    # alpha = 1 / (1 + rate / (2 pi f)); at f = rate / (2 pi) it is one half
    assert float(smoothing_factor(20 / (2 * math.pi))) == pytest.approx(0.5)
    assert float(smoothing_factor(1.0)) == pytest.approx(1 / (1 + 20 / (2 * math.pi)))


def test_step_response_without_beta_is_an_exponential_approach():
    params = OneEuroParams(min_cutoff=1.0, beta=0.0)
    x = torch.cat([torch.zeros(5), torch.ones(30)])
    y = one_euro(x, params)
    alpha = float(smoothing_factor(1.0))
    k = torch.arange(1, 31, dtype=torch.float32)
    assert torch.allclose(y[:5], torch.zeros(5))
    assert torch.allclose(y[5:], 1 - (1 - alpha) ** k, atol=1e-6)


def test_beta_cuts_the_lag_on_fast_motion():
    x = torch.cat([torch.zeros(5), torch.ones(30)])  # a 1 m jump: fast motion
    slow = one_euro(x, OneEuroParams(1.0, 0.0))
    fast = one_euro(x, OneEuroParams(1.0, 10.0))

    def lag(y):  # frames after the jump until 90 % of it is reached
        return int(torch.nonzero(y[5:] >= 0.9)[0])

    assert lag(fast) < lag(slow) / 3
    assert lag(slow) == math.ceil(math.log(0.1) / math.log(1 - float(smoothing_factor(1.0)))) - 1


def test_jitter_on_a_slow_signal_is_reduced():
    gen = torch.Generator().manual_seed(0)
    t = torch.arange(400, dtype=torch.float32) * 0.05
    truth = 0.1 * torch.sin(2 * math.pi * 0.1 * t)  # slow motion: 0.1 Hz, 10 cm amplitude
    noisy = truth + 0.02 * torch.randn(400, generator=gen)  # 2 cm white jitter
    y = one_euro(noisy, OneEuroParams(1.0, 0.5))

    def rms(e):
        return float(e[20:].pow(2).mean().sqrt())

    assert rms(y - truth) < 0.5 * rms(noisy - truth)
    assert rms(y.diff()) < 0.3 * rms(noisy.diff())  # frame-to-frame jitter


def test_on_faster_motion_beta_trades_smoothing_for_less_lag():
    gen = torch.Generator().manual_seed(0)
    t = torch.arange(400, dtype=torch.float32) * 0.05
    truth = 0.2 * torch.sin(2 * math.pi * 0.3 * t)  # 0.3 Hz: a 1 Hz cutoff lags visibly
    noisy = truth + 0.02 * torch.randn(400, generator=gen)

    def rms(e):
        return float(e[20:].pow(2).mean().sqrt())

    fixed = one_euro(noisy, OneEuroParams(1.0, 0.0))
    adaptive = one_euro(noisy, OneEuroParams(1.0, 0.5))
    assert rms(fixed - truth) > rms(noisy - truth)  # the lag costs more than the jitter
    assert rms(adaptive - truth) < 0.8 * rms(fixed - truth)


def test_the_filter_is_causal():
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(60, 25, 3, generator=gen)
    changed = x.clone()
    changed[40:] += 5.0 * torch.randn(20, 25, 3, generator=gen)
    params = OneEuroParams(2.0, 3.0)
    a, b = one_euro(x, params), one_euro(changed, params)
    assert torch.equal(a[:40], b[:40])
    assert not torch.allclose(a[40:], b[40:])


def test_batched_equals_one_coordinate_at_a_time_and_chunks_equal_the_whole():
    gen = torch.Generator().manual_seed(2)
    x = torch.cumsum(0.05 * torch.randn(50, 25, 3, generator=gen), 0)
    params = OneEuroParams(1.5, 2.0, 0.7)
    whole = one_euro(x, params)
    single = one_euro(x[:, 7, 2], params)
    assert torch.allclose(whole[:, 7, 2], single, atol=1e-6)
    f = OneEuroFilter(params)
    chunked = torch.cat([f.filter(x[:17]), f.filter(x[17:])])
    assert torch.equal(chunked, whole)
    f.reset()
    assert torch.equal(f.filter(x[17:])[0], x[17])  # a reset starts from the sample itself


@pytest.mark.parametrize(
    "kwargs", [{"min_cutoff": 0.0}, {"d_cutoff": -1.0}, {"beta": -0.1}, {"min_cutoff": math.nan}]
)
def test_bad_parameters_are_refused(kwargs):
    with pytest.raises(ValueError, match="one euro filter"):
        OneEuroParams(**kwargs)


def test_filtered_method_is_the_base_method_on_the_filtered_skeleton():
    from c3po.evaluate.protocol import protocol_stream

    robot = load_robot("nao")
    stream = protocol_stream(None, 60)
    params = OneEuroParams(1.0, 3.0)
    method = OneEuroMethod(make_method("analytic", robot), params)
    assert method.name == "analytic_1e" and not method.closed_loop
    expected = make_method("analytic", robot)(one_euro(stream.raw, params))
    assert torch.allclose(method(stream.raw), expected)
    method.reset()  # state forgotten: the same output again
    assert torch.allclose(method(stream.raw), expected)
    assert method.info()["min_cutoff"] == 1.0 and method.info()["beta"] == 3.0


def test_registry_entries_read_the_tuned_parameters():
    from c3po.baselines.one_euro import _tuned_table

    table = _tuned_table()
    assert table["split"] == "train"  # tuned on training scenes, never on test
    assert table["command"].startswith("python -m c3po.evaluate.tune_one_euro")
    for robot, methods in (("nao", ("analytic", "ik")), ("baxter", ("ik",)), ("c3po", ("ik",))):
        for base in methods:
            entry = table["robots"][robot][base]
            assert tuned_params(robot, base) == OneEuroParams(
                entry["min_cutoff"], entry["beta"], entry["d_cutoff"]
            )
    nao = load_robot("nao")
    for base in ("analytic", "ik"):
        method = build_method(f"{base}_1e", nao)
        assert isinstance(method, OneEuroMethod) and method.name == f"{base}_1e"
        assert method.params == tuned_params("nao", base) and method.info()["tuned"] is True
    assert not get_method("analytic_1e").applies(load_robot("baxter"))  # no closed form
    assert tuned_params("no_such_robot", "ik") is None


def test_tuning_picks_the_best_grid_point_on_the_training_split(tmp_path):
    from c3po.evaluate.protocol import protocol_stream
    from c3po.evaluate.scoring import per_frame_reward, play
    from c3po.evaluate.tune_one_euro import tune, write_table

    robot = load_robot("nao")
    stream = protocol_stream(None, 80, split="train")
    result = tune(robot, "analytic", stream, min_cutoffs=(0.5, 8.0), betas=(0.0,))
    assert [g["min_cutoff"] for g in result["grid"]] == [0.5, 8.0]
    best = max(result["grid"], key=lambda g: g["reward_clean"])
    assert (result["min_cutoff"], result["reward_clean"]) == (
        best["min_cutoff"],
        best["reward_clean"],
    )
    # Each grid point is the reached (servo) reward vs the clean skeleton of the filtered method.
    method = OneEuroMethod(make_method("analytic", robot), OneEuroParams(0.5, 0.0))
    reached = play(robot, method(stream.raw), "servo")
    value = float(per_frame_reward(robot, stream.clean, reached).mean())
    assert result["grid"][0]["reward_clean"] == pytest.approx(value, abs=1e-6)
    path = tmp_path / "one_euro.json"
    write_table({"nao": {"analytic": result}}, "python -m c3po.evaluate.tune_one_euro x", 80, path)
    stored = json.loads(path.read_text())
    assert stored["robots"]["nao"]["analytic"]["min_cutoff"] == result["min_cutoff"]
    assert "grid" not in stored["robots"]["nao"]["analytic"] and stored["frames"] == 80
