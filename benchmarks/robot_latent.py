"""How much of the arm workspace a robot VAE covers on real motion: its latent oracle against
the joint-space oracle (docs/walls.md, "The robot latent on real motion").

    python benchmarks/robot_latent.py --recipe nao-paper \\
        --variant paper= \\
        --variant "covered=phase1.joint_coverage=1.0 phase1.robot_latent_dim=14 \\
                   phase1.frames_per_class=80000 phase1.lr=1e-3" \\
        --data runs/real-motion/hdm05_val_clean.npz --frames 1000

Each ``NAME=OVERRIDES`` variant trains the recipe's robot VAE alone (its phase-1 settings with
the overrides; the skeleton VAE plays no part in the latent oracle), then scores on the first
``--frames`` evenly spaced test frames of ``--data`` (the clean motion where the file has it):

- the latent oracle, and the same without the encoded solver starts (random codes and
  neighbours only);
- the reconstruction of the joint oracle's answer, ``psi_r(rho_r(q*))``;
- the robot VAE's error on held-out reference frames and on uniform arm postures.

The joint oracle's figure is computed once. Rewards are of the commanded poses (paper Eq. 7).
Prints one Markdown table.
"""

from __future__ import annotations

import argparse
import shlex
import time

import torch

from c3po.baselines.latent_oracle import LatentOracle
from c3po.baselines.oracle import Oracle
from c3po.data.prepared import load_prepared
from c3po.evaluate import per_frame_reward
from c3po.policies.networks import robot_vae
from c3po.policies.phase1_models import Phase1Models
from c3po.robots import load_robot
from c3po.train.phase1 import VAETrainer, latent_stats, robot_error_deg, robot_frames
from c3po.train.recipe import load_recipe


def scored_frames(path: str, count: int) -> torch.Tensor:
    test = load_prepared(path).test
    x = torch.as_tensor(test.clean if test.clean is not None else test.x, dtype=torch.float32)
    return x[torch.linspace(0, len(x) - 1, min(count, len(x))).round().long()]


def train_robot_vae(recipe, robot) -> tuple[Phase1Models, dict[str, float]]:
    cfg = recipe.phase1
    q_train, q_test = robot_frames(recipe, robot)
    torch.manual_seed(int(recipe.seed) + 1000)
    vae = robot_vae(robot.n, int(cfg.robot_latent_dim))
    trainer = VAETrainer.for_config(vae, cfg)
    t0 = time.perf_counter()
    for epoch in range(int(cfg.epochs)):
        trainer.epoch(q_train, torch.Generator().manual_seed(int(recipe.seed) * 1009 + epoch))
    uniform = robot.random_q(5000, generator=torch.Generator().manual_seed(5))
    figures = {
        "seconds": time.perf_counter() - t0,
        "frames": len(q_train),
        "reference_deg": robot_error_deg(vae, q_test),
        "uniform_arm_deg": robot_error_deg(vae, uniform, list(robot.groups["arm"])),
    }
    mean, std = latent_stats(vae, q_train)
    return Phase1Models(None, vae, False, mean, std), figures  # type: ignore[arg-type]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe", default="nao-paper")
    parser.add_argument("--variant", action="append", required=True, metavar="NAME=OVERRIDES")
    parser.add_argument("--data", required=True, help="a prepared file (its test split)")
    parser.add_argument("--frames", type=int, default=1000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    x = scored_frames(args.data, args.frames)
    robot = load_robot(load_recipe(args.recipe).robot)
    q_star = Oracle(robot)(x)
    joint = float(per_frame_reward(robot, x, q_star).mean())
    print(f"{len(x):,} test frames of {args.data}; joint-space oracle {joint:.3f}\n")
    print("| variant | robot frames | train s | reference error, deg | uniform arms, deg | "
          "latent oracle | without solver starts | psi_r(rho_r(q*)) |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, overrides in (v.split("=", 1) for v in args.variant):
        recipe = load_recipe(args.recipe, shlex.split(overrides))
        models, fig = train_robot_vae(recipe, robot)
        scores = []
        for solver_starts in (True, False):
            q = LatentOracle(robot, models, solver_starts=solver_starts)(x)
            scores.append(float(per_frame_reward(robot, x, q).mean()))
        with torch.no_grad():
            q_recon = robot.clamp(models.robot.reconstruct(q_star))
        recon = float(per_frame_reward(robot, x, q_recon).mean())
        print(
            f"| {name} | {fig['frames']:,} | {fig['seconds']:.0f} | {fig['reference_deg']:.2f} | "
            f"{fig['uniform_arm_deg']:.2f} | {scores[0]:.3f} | {scores[1]:.3f} | {recon:.3f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
