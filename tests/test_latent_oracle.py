"""The latent oracle: the best pose through a robot decoder, searched from random codes and
from the solvers' answers encoded by the robot encoder."""

from __future__ import annotations

import pytest
import torch

from c3po.baselines.latent_oracle import LatentOracle
from c3po.evaluate import per_frame_reward, protocol_stream
from c3po.policies.phase1_models import untrained_models
from c3po.robots import load_robot


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    from c3po.data.prepare import prepare
    from c3po.data.synth import generate_dataset

    root = tmp_path_factory.mktemp("latent_oracle_data")
    generate_dataset(root / "raw", scenes_per_class=4, seed=3, clean=True)
    prepare(root / "raw", root / "data.npz", seed=3)
    return protocol_stream(root / "data.npz", frames=48).raw


@pytest.mark.parametrize(("name", "solvers"), [("nao", ["analytic", "ik"]), ("baxter", ["ik"])])
def test_solver_starts_only_add_candidates(name, solvers, frames):
    robot = load_robot(name)
    models = untrained_models(robot, seed=1)
    kwargs = {"starts": 3, "iters": 15, "chunk": 20, "neighbour_rounds": 0}
    plain = LatentOracle(robot, models, solver_starts=False, **kwargs)
    seeded = LatentOracle(robot, models, **kwargs)
    q_plain, q_seeded = plain(frames), seeded(frames)
    lim = robot.limits
    assert (q_seeded >= lim[:, 0] - 1e-6).all() and (q_seeded <= lim[:, 1] + 1e-6).all()
    r_plain = per_frame_reward(robot, frames, q_plain)
    r_seeded = per_frame_reward(robot, frames, q_seeded)
    # the same random starts (same seed) plus the encoded solver answers: never worse per frame
    assert (r_seeded >= r_plain - 1e-5).all()
    assert seeded.info()["solver_starts"] == solvers and plain.info()["solver_starts"] == []
    assert seeded.info()["fitted_reward"] == pytest.approx(float(r_seeded.mean()), abs=1e-5)


def test_encode_is_the_standardised_encoder_mean(frames):
    robot = load_robot("nao")
    models = untrained_models(robot, seed=2)
    oracle = LatentOracle(robot, models, solver_starts=False)
    q = robot.random_q(5, generator=torch.Generator().manual_seed(0))
    u = oracle.encode(q)
    z = models.robot.latent(q)
    torch.testing.assert_close(models.robot_latent_mean + models.robot_latent_std * u, z)


def test_neighbour_rounds_never_lower_a_frame(frames):
    robot = load_robot("nao")
    models = untrained_models(robot, seed=4)
    kwargs = {"starts": 2, "iters": 10, "chunk": 16, "solver_starts": False}
    once = LatentOracle(robot, models, neighbour_rounds=0, **kwargs)(frames)
    rounds = LatentOracle(robot, models, neighbour_rounds=2, **kwargs)(frames)
    r_once, r_rounds = (per_frame_reward(robot, frames, q) for q in (once, rounds))
    assert (r_rounds >= r_once - 1e-5).all()
    assert float(r_rounds.mean()) > float(r_once.mean())  # a neighbour's basin helps somewhere
