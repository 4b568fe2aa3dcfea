"""Phase-2 environment benchmarks: environment frames/s with random latent actions (docs/bench.md).

:func:`run` (``c3po bench --only env``): env frames/s (steps x N) of the training environment
as Phase 2 builds it (:func:`c3po.train.phase2.build_env`, i.e. :func:`c3po.envs.factory.make_env`
with the recipe's settings: servo simulation, filtered reward, cyclic state, observation
normalisation, latent action decoding), for N = 8, 32 and 64 environments, and of the base
:class:`~c3po.envs.retarget.RetargetEnv` alone (joint-target actions, no transform). Actions
are random draws from the action spec (TorchRL's ``rollout``); the skeletons are the embedded
data set's training split. The phase-1 networks are freshly initialised with the right shapes
unless a run folder is given: the weights do not change the cost. One torch thread, as
Phase 2 trains (``phase2.num_threads``). Target: 5,000 frames/s.

:func:`main` is the sweep over robots, simulation modes and N::

    python -m c3po.bench.env                                  # NAO, servo, N = 8 32 64
    python -m c3po.bench.env --robot baxter --sim servo kinematic --num-envs 8 64
"""

from __future__ import annotations

import argparse
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from c3po.bench import median_rate
from c3po.utils.threads import torch_threads

if TYPE_CHECKING:
    from c3po.policies.phase1_models import Phase1Models
    from c3po.robots import Robot

RECIPE = "nao-paper"
NUM_ENVS: tuple[int, ...] = (8, 32, 64)


def phase1_models(robot: Robot, run_dir: str | Path | None = None, seed: int = 0) -> Phase1Models:
    """The phase-1 networks of ``run_dir`` (its ``phase1.pt``), or untrained ones of the right
    shapes with the robot latent's statistics taken over random in-limit poses."""
    from c3po.policies.phase1_models import load_phase1, untrained_models

    if run_dir is not None:
        return load_phase1(Path(run_dir) / "phase1.pt", robot)
    return untrained_models(robot, seed)


def bench_context(recipe: Any) -> Any:
    """What :func:`c3po.train.phase2.build_env` reads of a run (its ``recipe`` and ``robot``), without
    a run folder."""
    from c3po.robots import load_robot

    return SimpleNamespace(recipe=recipe, robot=load_robot(recipe.robot))


def load_bench_recipe(name: str = RECIPE, overrides: list[str] | tuple[str, ...] = ()) -> Any:
    """A shipped recipe (its phase-2 settings are the paper's) with ``key=value`` overrides."""
    from c3po.train.recipe import load_recipe

    return load_recipe(name, list(overrides))


def rollout_rate(env: Any, steps: int, repeats: int, warmup: int = 1) -> float:
    """Median env frames/s over ``repeats`` random-action rollouts of ``steps`` steps."""

    def rollout() -> int:
        env.rollout(steps, break_when_any_done=False)
        return steps * env.batch_size.numel()

    return median_rate(rollout, repeats, warmup)


def run(
    quick: bool = False,
    *,
    num_envs: tuple[int, ...] = NUM_ENVS,
    steps: int | None = None,
    repeats: int | None = None,
    run_dir: str | Path | None = None,
    recipe: str = RECIPE,
) -> dict[str, float]:
    """``env_frames_per_s_n{N}`` (the training chain) and ``base_env_frames_per_s_n{N}`` (the
    base environment) for each N of ``num_envs``: medians over ``repeats`` rollouts."""
    from c3po.envs.retarget import RetargetEnv
    from c3po.train.phase1 import training_frames
    from c3po.train.phase2 import build_env
    from c3po.train.recipe import phase_config

    steps = steps or (25 if quick else 50)
    repeats = repeats or (3 if quick else 5)
    rec = load_bench_recipe(recipe)
    cfg = phase_config(rec, 2)
    ctx = bench_context(rec)
    models = phase1_models(ctx.robot, run_dir)
    frames = training_frames(rec)
    figures: dict[str, float] = {}
    with torch_threads(cfg.num_threads):
        for n in num_envs:
            env = build_env(ctx, cfg, models, seed=0, num_envs=n)
            figures[f"env_frames_per_s_n{n}"] = rollout_rate(env, steps, repeats)
            env.close()
        for n in num_envs:
            base = RetargetEnv(
                ctx.robot, frames["skeleton"], frames["scene"], frames["frame"], num_envs=n,
                sim=cfg.env.sim, seed=0,
            )  # fmt: skip
            figures[f"base_env_frames_per_s_n{n}"] = rollout_rate(base, steps, repeats)
            base.close()
    return figures


def main(argv: list[str] | None = None) -> int:
    """The environment sweep: one line per robot, simulation mode and N."""
    from c3po.robots.sim import SIM_MODES
    from c3po.utils.errors import C3POError

    parser = argparse.ArgumentParser(
        prog="python -m c3po.bench.env",
        description="Phase-2 environment frames/s, base environment and training chain.",
    )
    parser.add_argument("--recipe", default=RECIPE, help="robot recipe (default: nao)")
    parser.add_argument("--num-envs", type=int, nargs="+", default=list(NUM_ENVS))
    parser.add_argument("--sim", nargs="+", default=["servo"], choices=SIM_MODES)
    parser.add_argument("--steps", type=int, default=100, help="steps per rollout")
    parser.add_argument("--repeats", type=int, default=5, help="rollouts per figure (median)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    parser.add_argument("--run", default=None, help="run folder whose phase1.pt to use")
    args = parser.parse_args(argv)

    from c3po.envs.retarget import RetargetEnv
    from c3po.train.phase1 import training_frames
    from c3po.train.phase2 import build_env
    from c3po.train.recipe import phase_config

    try:
        rec = load_bench_recipe(args.recipe)
        ctx = bench_context(rec)
        models = phase1_models(ctx.robot, args.run)
        frames = training_frames(rec)
        cfg = phase_config(rec, 2)
    except C3POError as exc:
        parser.exit(2, f"{parser.prog}: error: {' '.join(str(exc).split())}\n")
    print(f"robot {ctx.robot.name}, {args.steps} steps, median of {args.repeats}, env frames/s")
    with torch_threads(args.threads):
        for sim in args.sim:
            cfg.env.sim = sim
            for n in args.num_envs:
                base = RetargetEnv(
                    ctx.robot, frames["skeleton"], frames["scene"], frames["frame"],
                    num_envs=n, sim=sim, seed=0,
                )  # fmt: skip
                full = build_env(ctx, cfg, models, seed=0, num_envs=n)
                fb = rollout_rate(base, args.steps, args.repeats)
                ff = rollout_rate(full, args.steps, args.repeats)
                print(f"{sim:<9} N={n:<3} base env {fb:8.0f}   full chain {ff:8.0f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
