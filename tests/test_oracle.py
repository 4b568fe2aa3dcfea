"""The oracle: never below another method on the same frame, inside limits, reports convergence."""

from __future__ import annotations

import pytest
import torch

from c3po.baselines import make_method
from c3po.baselines.oracle import Oracle, arm_joint_masks
from c3po.evaluate import per_frame_reward, protocol_stream
from c3po.robots import load_robot


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    from c3po.data.prepare import prepare
    from c3po.data.synth import generate_dataset

    root = tmp_path_factory.mktemp("oracle_data")
    generate_dataset(root / "raw", scenes_per_class=8, seed=5, clean=True)
    prepare(root / "raw", root / "data.npz", seed=5)
    return protocol_stream(root / "data.npz", frames=60)


@pytest.mark.parametrize("name", ["nao", "c3po"])
def test_oracle_is_the_per_frame_ceiling(name, frames):
    robot = load_robot(name)
    x = frames.raw
    oracle = Oracle(robot, reseed_frames=16)
    q = oracle(x)
    lim = robot.limits
    assert (q >= lim[:, 0] - 1e-6).all() and (q <= lim[:, 1] + 1e-6).all()
    best = per_frame_reward(robot, x, q)
    others = ["ik"] + (["analytic"] if name == "nao" else [])
    for other in others:
        r = per_frame_reward(robot, x, make_method(other, robot)(x))
        assert (best >= r - 1e-4).all(), (other, float((r - best).max()))
    info = oracle.info()
    assert info["reward_mean"] == pytest.approx(float(best.mean()), abs=1e-5)
    assert 0.0 <= info["spread_mean"] <= info["spread_max"] <= 0.5
    assert info["reseed_gap_mean"] < 0.05


def test_init_is_never_lost_and_arms_are_disjoint():
    robot = load_robot("baxter")
    left, right = arm_joint_masks(robot)
    assert (
        left.sum() == 5 and right.sum() == 5
    )  # s0 s1 e0 e1 w0 move LE, LW and not (left & right).any()
    gen = torch.Generator().manual_seed(0)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q_true = lo + (hi - lo) * torch.rand(8, robot.n, generator=gen)
    target = robot.keypoints(q_true)
    oracle = Oracle(robot, starts=1, iters=1, polish_iters=0, reseed_frames=0, continuation=False)
    q, reward, _ = oracle.fit(target, init=q_true)
    assert (reward > 1 - 1e-5).all()  # the exact answer was a candidate and is kept


@pytest.mark.parametrize("name", ["nao", "baxter"])
def test_search_alone_recovers_reachable_directions(name):
    robot = load_robot(name)
    gen = torch.Generator().manual_seed(1)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    q_true = lo + (hi - lo) * torch.rand(24, robot.n, generator=gen)
    oracle = Oracle(robot, closed_form=False, continuation=False, neighbour_rounds=1)
    q, reward, spread = oracle.fit(robot.keypoints(q_true))
    # Random starts alone find the exact pose on most frames; the rest end a few degrees off
    # in another basin, which is why the default oracle adds deterministic starts.
    assert float(reward.median()) > 0.9999 and float(reward.mean()) > 0.97, reward
    assert (spread >= 0).all()
