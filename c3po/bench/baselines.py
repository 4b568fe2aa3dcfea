"""Baseline benchmarks (docs/baselines.md): frames/s of each non-learned method on NAO.

Inputs are the first test frames of the embedded synthetic set in protocol order, so warm
starts see real motion. The analytic solver and the oracle are batched (one call for all
frames); IK runs frame by frame, warm-started, as it would live. ``*_latency_ms`` is one frame.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from c3po.robots import Robot

from c3po.bench import median_rate

ROBOT = "nao"


def reachable_sequence(
    robot: Robot, waypoints: int = 26, per_segment: int = 20, seed: int = 0
) -> torch.Tensor:
    """Skeletons ``[T, 25, 3]`` whose arms are the robot's own keypoints along a smooth path.

    The path joins random in-limit joint vectors linearly, one per second at 20 Hz, so every
    target is reachable and arm scaling is exact: the IK's error is then its own.
    """
    from c3po.objectives.reward import arm_skeleton

    gen = torch.Generator().manual_seed(seed)
    w = robot.random_q(waypoints, generator=gen)
    steps = torch.linspace(0, 1, per_segment)[:, None]
    q = torch.cat([w[i] + (w[i + 1] - w[i]) * steps for i in range(waypoints - 1)])
    with torch.no_grad():
        return arm_skeleton(robot.keypoints(q))


def run(quick: bool = False) -> dict[str, float]:
    """Frames/s of analytic (batched and batch 1), IK (3 iterations/frame) and the oracle, and
    IK's mean elbow/wrist error to its arm-scaled targets on test frames and on reachable ones."""
    from c3po.baselines import make_method
    from c3po.evaluate import protocol_stream
    from c3po.robots import load_robot

    robot = load_robot(ROBOT)
    frames = protocol_stream(frames=1000 if quick else 3000).raw
    repeats = 3 if quick else 5
    figures: dict[str, float] = {}

    analytic = make_method("analytic", robot)

    def analytic_batch() -> int:
        analytic.reset()
        with torch.no_grad():
            analytic(frames)
        return len(frames)

    single = frames[:200]

    def analytic_single() -> int:
        analytic.reset()
        with torch.no_grad():
            for frame in single:
                analytic(frame[None])
        return len(single)

    figures["analytic_fps_batched"] = median_rate(analytic_batch, repeats, warmup=1)
    figures["analytic_latency_ms"] = 1e3 / median_rate(analytic_single, repeats, warmup=1)

    ik = make_method("ik", robot)
    ik_frames = frames[: 300 if quick else 1000]

    def ik_run() -> int:
        ik.reset()
        ik(ik_frames)
        return len(ik_frames)

    figures["ik_fps"] = median_rate(ik_run, repeats, warmup=1)
    ik_run()
    figures["ik_tracking_err_mm"] = 1e3 * ik.info()["tracking_err_m_mean"]
    reach = reachable_sequence(robot, waypoints=8 if quick else 26)
    ik.reset()
    ik(reach)
    figures["ik_reachable_err_mm"] = 1e3 * ik.info()["tracking_err_m_mean"]

    oracle = make_method("oracle", robot, reseed_frames=0)
    oracle_frames = frames[: 100 if quick else 500]
    start = time.perf_counter()
    oracle(oracle_frames)
    figures["oracle_fps"] = len(oracle_frames) / (time.perf_counter() - start)
    return figures
