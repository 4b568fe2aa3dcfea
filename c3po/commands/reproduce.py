"""``c3po reproduce fig5|table2``: train the paper's ablation grid and write its figure/table."""

from __future__ import annotations

import argparse

from c3po.train.grid import LAUNCHERS
from c3po.train.reproduce import EXPERIMENTS, FIG7_REWARDS, METRICS, PAPER_ROBOTS, ROBOTS


def paper_robot(name: str) -> str:
    """``--robot``'s value in its canonical spelling (any case: ``NAO`` is ``nao``); an unknown
    name is a usage error that suggests the closest robot with a paper recipe."""
    import difflib

    if name.lower() in ROBOTS:
        return name.lower()
    close = difflib.get_close_matches(name.lower(), ROBOTS, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    raise argparse.ArgumentTypeError(
        f"invalid choice: {name!r} (choose from {', '.join(ROBOTS)}: the robots with a paper "
        f"recipe){hint}"
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "reproduce",
        help="train and report the paper's Fig. 5 (ablation curves) or Table II (estimators)",
        description="fig5: the four network variants (raw/filtered reward skeleton x "
        "acyclic/cyclic critic, paper Sec. V-A) per robot, a PNG of the evaluation reward "
        "against the training frames, mean over seeds with a one-std band. table2: the value "
        "estimators td0, gae, mc1, mc3, mc5 on the filtered, cyclic variant (Sec. V-B), a "
        "Markdown table of mean reward and population std beside the paper's. Runs use the "
        "<robot>-paper recipes and train through `c3po grid` under --root: finished runs are "
        "skipped, so running again (or --no-train) only rebuilds the figure or table. "
        "Trailing key=value overrides apply to every run (and name its folder). fig7: "
        "phase-3 fine-tuning (Sec. V-C) of one phase-2 run per robot with the latent and the "
        "joint-space reward, a PNG of the phase-3 reward, the phase-2 reward kept, and the "
        "wrist and head errors against the fine-tuning frames (in-process, under "
        "<out>/fig7/<robot>).",
    )
    p.add_argument("experiment", choices=EXPERIMENTS, help="fig5, table2 or fig7")
    p.add_argument(
        "overrides", nargs="*", default=[], metavar="key=value",
        help="recipe overrides for every run (e.g. phase2.frames=50000)",
    )  # fmt: skip
    p.add_argument(
        "--robot", action="append", choices=ROBOTS, metavar="NAME", type=paper_robot,
        help=f"a robot (repeat for several; default the paper's: {', '.join(PAPER_ROBOTS)})",
    )  # fmt: skip
    p.add_argument(
        "--budget", default="quick", choices=("smoke", "quick", "paper"),
        help="training length: smoke (seconds), quick (200k phase-2 frames, default), "
        "paper (the paper's 1M)",
    )  # fmt: skip
    p.add_argument("--seeds", type=int, default=3, help="seeds per run, 0..K-1 (default 3)")
    p.add_argument(
        "--metric", default="filtered", choices=METRICS,
        help="the skeleton the reward is scored against (default filtered, the paper's Eq. 6)",
    )  # fmt: skip
    p.add_argument("--out", default="runs/reproduce", help="output folder (default runs/reproduce)")
    p.add_argument("--root", help="the runs' grid folder (default <out>/runs)")
    p.add_argument(
        "--no-train", action="store_true",
        help="train nothing: build the figure or table from the finished runs under --root",
    )  # fmt: skip
    p.add_argument("--launcher", choices=LAUNCHERS, default="basic", help="as in c3po grid")
    p.add_argument("--jobs", type=int, help="parallel processes of --launcher joblib")
    p.add_argument(
        "--rewards", default=",".join(FIG7_REWARDS),
        help="fig7: the phase-3 rewards, comma-separated (latent, joint, unseen; default "
        "latent,joint)",
    )  # fmt: skip
    p.add_argument("--recipe", help="fig7: the recipe of the runs (default: the robot's own)")
    p.add_argument(
        "--run", help="fig7: fine-tune this finished phase-2 run folder (one --robot) instead "
        "of training one",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print what was written as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json, note
    from c3po.train.reproduce import reproduce

    result = reproduce(
        args.experiment, args.robot or PAPER_ROBOTS, budget=args.budget, seeds=args.seeds,
        out=args.out, root=args.root, train=not args.no_train, launcher=args.launcher,
        jobs=args.jobs, metric=args.metric, extra=args.overrides,
        rewards=[r for r in args.rewards.split(",") if r], recipe=args.recipe, run=args.run,
    )  # fmt: skip
    missing = result["runs"] - result["finished"]
    if missing:
        note(f"{missing} of the {result['runs']} runs are not finished; left out")
    if args.experiment == "table2":
        print(result["markdown"])
        print(f"table: {result['table']}")
    elif args.experiment == "fig7":
        for robot, d in result["curves"].items():
            for reward, fig in d["runs"].items():
                b, a = fig["before"], fig["after"]
                print(f"{robot} {reward}: " + ", ".join(
                    f"{k} {b[k]:.3f} -> {a[k]:.3f}" for k in
                    ("reward", "eval_reward_raw", "eval_reward_clean", "wrist_deg", "head_deg")
                    if k in b and k in a))  # fmt: skip
        print(f"figure: {result['png']}")
    else:
        print(f"figure: {result['png']}")
    print(f"data: {result['data']} (runs under {result['root']})")
    if args.json:
        shown = {k: v for k, v in result.items() if k != "markdown"}
        emit_json(shown)
    return 1 if result["failed"] else 0
