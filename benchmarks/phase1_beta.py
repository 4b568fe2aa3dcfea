"""Phase-1 measurements behind docs/phase1.md: reconstruction, denoising and latent statistics
for several KL weights (beta) and with or without input standardisation.

    python benchmarks/phase1_beta.py                      # NAO, paper settings, default data
    python benchmarks/phase1_beta.py robot=baxter budget=quick --betas 0 0.01 --json out.json

Positional ``key=value`` arguments are recipe overrides (as for ``c3po train nao``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("overrides", nargs="*", metavar="key=value")
    parser.add_argument("--recipe", default="nao")
    parser.add_argument("--betas", nargs="+", type=float, default=[0.0, 1e-3, 1e-2])
    parser.add_argument(
        "--normalize", choices=("off", "on", "both"), default="both",
        help="train on raw features, standardised ones, or both",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, default=None, help="write the rows to this file")
    args = parser.parse_args(argv)

    from c3po.errors import C3POError
    from c3po.phase1 import measure
    from c3po.recipe import load_recipe
    from c3po.robots import load_robot

    try:
        recipe = load_recipe(args.recipe, args.overrides)
        robot = load_robot(recipe.robot)
        norms = {"off": (False,), "on": (True,), "both": (False, True)}[args.normalize]
        rows = measure(recipe, robot, betas=args.betas, normalize=norms)
    except C3POError as exc:
        print(f"phase1_beta: error: {exc}", file=sys.stderr)
        return 2
    cols = ("beta", "normalize", "skeleton_err_cm", "robot_err_deg", "denoise_noisy_cm",
            "denoise_filtered_cm", "denoise_noisy_arm_cm", "denoise_filtered_arm_cm",
            "train_seconds")  # fmt: skip
    print(f"robot={robot.name} epochs={recipe.phase1.epochs} seed={recipe.seed}")
    print(" | ".join(cols))
    for row in rows:
        print(" | ".join(f"{row.get(c, float('nan')):.4g}" for c in cols))
        print("    robot latent mean:", row["robot_latent_mean"])
        print("    robot latent std: ", row["robot_latent_std"])
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
