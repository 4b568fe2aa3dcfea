"""Throughput of the phase-2 environment: env frames per second with random actions.

``python -m c3po.envs.bench [--robot nao] [--num-envs 8 16 64] [--sim servo kinematic]``
prints one line per setting, for the base :class:`RetargetEnv` (joint-target actions) and for
the full training chain of :func:`make_env` (latent actions through the frozen decoder, skeleton
encoding, filtered reward, cyclic state, normalisation, reward scaling). Each figure is the
best of ``--repeats`` rollouts of ``--steps`` steps (random actions from the action spec,
TorchRL's ``rollout``), N env frames per step. The phase-1 networks are freshly initialised
(their weights do not change the cost).
"""

from __future__ import annotations

import argparse
import time

import torch

from c3po.envs.factory import make_env
from c3po.envs.retarget import RetargetEnv
from c3po.networks import robot_vae, skeleton_vae
from c3po.phase1 import Phase1Models
from c3po.robots import load_robot
from c3po.threads import torch_threads


def frames_per_second(env, steps: int, repeats: int) -> float:
    """Best env frames/s over ``repeats`` random-action rollouts of ``steps`` steps."""
    env.rollout(5, break_when_any_done=False)  # warm up
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        env.rollout(steps, break_when_any_done=False)
        best = max(best, steps * env.batch_size.numel() / (time.perf_counter() - start))
    return best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m c3po.envs.bench", description=__doc__)
    parser.add_argument("--robot", default="nao")
    parser.add_argument("--num-envs", type=int, nargs="+", default=[8, 16, 32, 64])
    parser.add_argument("--sim", nargs="+", default=["servo", "kinematic"])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args(argv)

    robot = load_robot(args.robot)
    frames = torch.randn(2000, 25, 3, generator=torch.Generator().manual_seed(0))
    scenes = torch.arange(2000) // 100
    models = Phase1Models(skeleton_vae(), robot_vae(robot.n), False, torch.zeros(7), torch.ones(7))
    print(f"robot {robot.name}, {args.steps} steps x best of {args.repeats}, env frames/s")
    with torch_threads(args.threads):
        for sim in args.sim:
            for n in args.num_envs:
                base = RetargetEnv(robot, frames, scenes, num_envs=n, sim=sim, seed=0)
                full = make_env(
                    robot, models, frames, scenes, num_envs=n, sim=sim, reward_scaling=True,
                    seed=0,
                )  # fmt: skip
                fb = frames_per_second(base, args.steps, args.repeats)
                ff = frames_per_second(full, args.steps, args.repeats)
                print(f"{sim:<9} N={n:<3} base env {fb:8.0f}   full chain {ff:8.0f}", flush=True)


if __name__ == "__main__":
    main()
