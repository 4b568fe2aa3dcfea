"""Robot benchmarks: torch keypoint kinematics and the batched servo simulation (NAO).

The kinematics figures run on one torch thread (:func:`c3po.utils.threads.torch_threads`, as Phase 1
does), the setting that measures the same on an idle and on a loaded machine; their names end
in ``_1thread``.
"""

from __future__ import annotations

import torch

from c3po.bench import median_rate
from c3po.robots.sim import SIM_MODES
from c3po.utils.threads import torch_threads

ROBOT = "nao"


def run(quick: bool = False) -> dict[str, float]:
    """``keypoints`` poses/s at batch 4096 on one thread (forward, and forward + backward),
    servo and kinematic robot-steps/s at batch 1 and 64, and the measured step response."""
    from c3po.robots import load_robot, step_response

    robot = load_robot(ROBOT)
    repeats = 3 if quick else 7
    gen = torch.Generator().manual_seed(0)
    q = robot.random_q(4096, generator=gen)
    figures: dict[str, float] = {}

    def forward() -> int:
        with torch.no_grad():
            robot.keypoints(q)
        return len(q)

    qg = q.clone().requires_grad_(True)

    def forward_backward() -> int:
        robot.keypoints(qg).sum().backward()
        return len(qg)

    # One torch thread, as Phase 1 trains: with the default thread count the intra-op threads
    # spin against other processes on a loaded machine (145k poses/s measured, against 700k on
    # one thread), so the figure would measure the machine's load, not the kinematics.
    with torch_threads(1):
        figures["keypoints_poses_per_s_b4096_1thread"] = median_rate(forward, repeats, warmup=2)
        figures["keypoints_grad_poses_per_s_b4096_1thread"] = median_rate(
            forward_backward, repeats, warmup=2
        )

    steps = 10 if quick else 40
    for sim_mode in SIM_MODES:
        for batch in (1, 64):
            sim = robot.simulator(batch=batch, sim=sim_mode, seed=0)
            targets = robot.clamp(torch.randn(steps, batch, robot.n, generator=gen))

            def rollout(sim=sim, targets=targets, batch=batch) -> int:
                for target in targets:
                    sim.step(target)
                return batch * len(targets)

            figures[f"{sim_mode}_robot_steps_per_s_b{batch}"] = median_rate(
                rollout, repeats, warmup=1
            )
    figures["servo_step_response_0p5rad"] = step_response(robot, 0.5)
    figures["servo_step_response_0p02rad"] = step_response(robot, 0.02)
    return figures
