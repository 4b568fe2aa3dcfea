"""``c3po train RECIPE [key=value ...]``: run the phases a recipe names."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    from c3po.train.recipe import CHOICES

    p = subparsers.add_parser(
        "train",
        help="run a recipe's phases (e.g. c3po train nao)",
        description="Run the phases of RECIPE (a name from `c3po recipes` or a .yaml path) and "
        "write a run folder with the resolved recipe, checkpoints, metrics and summary.json. "
        "Optional key=value overrides set any recipe key (phase1.epochs=3, "
        "phase2.ppo.gamma=0.99) or a shortcut: "
        f"budget={'|'.join(CHOICES['budget'])} (training length; smoke takes seconds), "
        f"ablation={'|'.join(CHOICES['ablation'])} (the reward's skeleton and the critic's "
        f"input, paper Fig. 5), value={'|'.join(CHOICES['value'])} (the value estimator; mcN "
        "is the N-step Monte-Carlo return, paper Eq. 12), and phases=[1,2] data=FILE seed=N "
        "run_dir=DIR logger=csv|wandb resume=true overwrite=true.",
    )
    p.add_argument("recipe", help="recipe name (see c3po recipes) or path to a recipe .yaml")
    p.add_argument(
        "overrides", nargs="*", default=[], metavar="key=value",
        help="optional recipe overrides",
    )  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.train.recipe import load_recipe
    from c3po.train.run import comparison_table, train

    recipe = load_recipe(args.recipe, args.overrides)
    summary = train(recipe, progress=not args.no_progress)
    for phase, figures in summary["phases"].items():
        shown = {k: v for k, v in figures.items() if isinstance(v, float)}
        print(f"phase {phase}: " + ", ".join(f"{k}={v:.4g}" for k, v in shown.items()))
    if "comparison" in summary:
        print("\nheld-out test frames, reward of the servoed robot (paper Eq. 7):")
        print(comparison_table(summary["comparison"], budget=str(recipe.budget)))
    print(f"run folder: {summary['run_dir']} ({summary['seconds']:.1f} s)")
    if args.json:
        emit_json(summary)
    return 0
