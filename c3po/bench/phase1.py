"""Phase-1 benchmarks: throughput (``c3po bench --only phase1``) and the beta sweep.

:func:`run`: training frames per second of each VAE at the paper's batch size (128, Sec. IV-B),
batched encode+decode rates (inference, as Phase 2 uses the frozen networks), and the time 10
epochs over the default data sizes would take at the measured rates (target: both networks on
the default data in under 2 minutes).

:func:`beta_main`: the measurements behind docs/phase1.md (reconstruction, denoising and latent
statistics for several KL weights, with or without input standardisation), the command line of
``benchmarks/phase1_beta.py``::

    python benchmarks/phase1_beta.py                      # NAO, paper settings, default data
    python benchmarks/phase1_beta.py robot=baxter phase1.epochs=5 --betas 0 0.01 --json out.json

Positional ``key=value`` arguments are recipe overrides (as for ``c3po train nao``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# Default data sizes: ~40k training skeletons, 90 % of 6 x 20k robot frames.
SKELETON_FRAMES = 40_000
ROBOT_FRAMES = 108_000
EPOCHS = 10


def run(quick: bool = False) -> dict[str, float]:
    import torch

    from c3po.utils.threads import torch_threads

    torch.manual_seed(0)
    with torch_threads(1):  # as phase 1 trains (recipe key phase1.num_threads)
        return _measure(quick)


def _measure(quick: bool) -> dict[str, float]:
    import torch

    from c3po.bench import median_rate
    from c3po.policies.networks import robot_vae, skeleton_vae
    from c3po.train.phase1 import VAETrainer

    n = 2048 if quick else 8192
    repeats = 3 if quick else 5
    figures: dict[str, float] = {}
    for name, model, dim in (("skeleton", skeleton_vae(), 75), ("robot", robot_vae(14), 14)):
        trainer = VAETrainer(model, lr=1e-4, weight_decay=1e-6, batch_size=128, beta=0.0)
        x = torch.randn(n, dim)
        g = torch.Generator().manual_seed(0)

        def train_epoch(trainer=trainer, x=x, g=g) -> int:
            trainer.epoch(x, g)
            return x.shape[0]

        figures[f"{name}_train_frames_per_s"] = median_rate(train_epoch, repeats, warmup=1)
        batch = torch.randn(4096, dim)

        @torch.no_grad()
        def infer(model=model, batch=batch) -> int:
            model.reconstruct(batch)
            return batch.shape[0]

        figures[f"{name}_reconstruct_frames_per_s"] = median_rate(infer, repeats * 4, warmup=2)
    figures["phase1_default_estimate_s"] = EPOCHS * (
        SKELETON_FRAMES / figures["skeleton_train_frames_per_s"]
        + ROBOT_FRAMES / figures["robot_train_frames_per_s"]
    )
    return figures


BETA_COLUMNS = (
    "beta", "normalize", "skeleton_err_cm", "robot_err_deg", "denoise_noisy_cm",
    "denoise_filtered_cm", "denoise_noisy_arm_cm", "denoise_filtered_arm_cm", "train_seconds",
)  # fmt: skip


def beta_main(argv: list[str] | None = None, prog: str = "phase1_beta") -> int:
    """Train Phase 1 for each beta (and normalisation) and print the figures; exit status.

    Prints a table, then the rows as one JSON line; ``--json FILE`` also writes them to a file.
    Bad input (an unknown recipe key, a missing robot) is one ``PROG: error:`` line, status 2.
    """
    parser = argparse.ArgumentParser(
        prog=prog, description="Phase-1 figures for several KL weights (docs/phase1.md)."
    )
    parser.add_argument("overrides", nargs="*", metavar="key=value")
    parser.add_argument("--recipe", default="nao")
    parser.add_argument("--betas", nargs="+", type=float, default=[0.0, 1e-3, 1e-2])
    parser.add_argument(
        "--normalize", choices=("off", "on", "both"), default="both",
        help="train on raw features, standardised ones, or both",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, default=None, help="write the rows to this file")
    args = parser.parse_args(argv)

    from c3po.robots import load_robot
    from c3po.train.phase1 import measure
    from c3po.train.recipe import load_recipe
    from c3po.utils.errors import C3POError

    try:
        recipe = load_recipe(args.recipe, args.overrides)
        robot = load_robot(recipe.robot)
        norms = {"off": (False,), "on": (True,), "both": (False, True)}[args.normalize]
        rows = measure(recipe, robot, betas=args.betas, normalize=norms)
    except C3POError as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(f"robot={robot.name} epochs={recipe.phase1.epochs} seed={recipe.seed}")
    print(" | ".join(BETA_COLUMNS))
    for row in rows:
        print(" | ".join(f"{row.get(c, float('nan')):.4g}" for c in BETA_COLUMNS))
        print("    robot latent mean:", row["robot_latent_mean"])
        print("    robot latent std: ", row["robot_latent_std"])
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    print(json.dumps(rows))
    return 0
