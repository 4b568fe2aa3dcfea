"""``c3po grid RECIPE [key=a,b ...]``: a grid of training runs through Hydra's multirun."""

from __future__ import annotations

import argparse

from c3po.train.grid import LAUNCHERS


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "grid",
        help="train a grid of runs through Hydra's multirun (e.g. the paper's ablations)",
        description="Train every combination of the key=value overrides (a,b sweeps a key, as "
        "Hydra's multirun does; range(0,3) too) on RECIPE, one run folder per job under --root "
        "(<root>/<recipe>/<overrides>-s<seed>). Runs of one robot and seed share one phase-1 "
        "training (<root>/phase1/), and a job whose run is finished is skipped, so a grid run "
        "again only trains what is missing. Keys starting with 'hydra' go to Hydra itself "
        "(hydra.launcher.partition=cpu). Example: c3po grid nao-paper "
        "ablation=raw_acyclic,filtered_cyclic seed=0,1 budget=smoke. docs/reproduce.md has "
        "the launchers (basic, joblib, SLURM).",
    )
    p.add_argument(
        "recipe", metavar="RECIPE",
        help="recipe name or .yaml path; several as a,b (e.g. nao-paper,baxter-paper)",
    )  # fmt: skip
    p.add_argument(
        "overrides", nargs="*", default=[], metavar="key=value",
        help="recipe overrides, a,b to sweep a key (seed=0,1,2 value=mc1,mc3)",
    )  # fmt: skip
    p.add_argument("--root", default="runs/grid", help="the grid's folder (default runs/grid)")
    p.add_argument(
        "--launcher", default="basic", metavar="|".join(LAUNCHERS),
        help="basic: one job after the other here; joblib: parallel local processes; "
        "slurm: a SLURM job array (pip install 'c3po[slurm]'); or the name of your own "
        "launcher/<name>.yaml in --config-dir",
    )  # fmt: skip
    p.add_argument("--jobs", type=int, help="parallel processes of --launcher joblib (default 2)")
    p.add_argument(
        "--config-dir", metavar="DIR",
        help="a folder of Hydra configs searched before the packaged ones (your own "
        "launcher/<name>.yaml, e.g. a copy of the packaged SLURM example)",
    )  # fmt: skip
    p.add_argument(
        "--no-share-phase1", action="store_true",
        help="train phase 1 in each run folder instead of once per robot and seed",
    )  # fmt: skip
    p.add_argument(
        "--dry-run", action="store_true", help="list the jobs and their run folders, train nothing"
    )
    p.add_argument("--json", action="store_true", help="print the jobs as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from c3po.commands.output import emit_json
    from c3po.train.grid import check_grid, expand, hydra_overrides, job_run_dir, run_grid

    recipes = [name for name in args.recipe.split(",") if name]
    share = not args.no_share_phase1
    if args.dry_run:
        hydra_overrides(
            recipes, args.overrides, args.root, args.launcher, args.jobs, share, args.config_dir
        )
        jobs = expand(recipes, args.overrides)
        check_grid(jobs)
        rows = [
            {"recipe": r, "overrides": o, "run_dir": str(job_run_dir(r, o, args.root))}
            for r, o in jobs
        ]
        for row in rows:
            print(f"{row['recipe']} {' '.join(row['overrides'])} -> {row['run_dir']}")
        print(f"{len(rows)} jobs (dry run: nothing trained)")
        if args.json:
            emit_json({"jobs": rows, "dry_run": True})
        return 0
    results = run_grid(
        recipes, args.overrides, args.root, launcher=args.launcher, jobs=args.jobs,
        share_phase1=share, config_dir=args.config_dir,
    )  # fmt: skip
    print("\n| status | run folder | seconds |\n|---|---|---:|")
    for r in results:
        where = r.run_dir or f"{r.recipe} {' '.join(r.overrides)}: {r.error}"
        print(f"| {r.status} | {where} | {r.seconds:.1f} |")
    counts = {s: sum(r.status == s for r in results) for s in ("trained", "skipped", "failed")}
    print(", ".join(f"{n} {s}" for s, n in counts.items()) + f" (grid folder: {args.root})")
    if args.json:
        emit_json({"jobs": [r.to_dict() for r in results], **counts})
    return 1 if counts["failed"] else 0
