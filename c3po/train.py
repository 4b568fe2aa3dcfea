"""``c3po train``: one run of a recipe (run folder, resolved recipe, phase dispatch, resume).

A run folder holds ``recipe.yaml`` (the resolved recipe), one final checkpoint per phase
(``phase<N>.pt``), the metrics (``metrics/scalars/*.csv`` with the CSV logger) and
``summary.json``. Phases run in order; each is a function ``run(ctx) -> dict`` registered in
:data:`PHASE_RUNNERS` (adding a phase is one entry there and one function). With
``resume=true`` a phase whose final checkpoint exists and was made with the same settings is
skipped and its stored figures are reused.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from c3po.atomic import write_text
from c3po.errors import C3POError, InputFileError

# phase number -> "module:function" of its runner (imported when the phase runs).
PHASE_RUNNERS: dict[int, str] = {1: "c3po.phase1:run"}
PHASE_TITLES = {1: "latent manifolds", 2: "mapping policy, PPO", 3: "direct-teaching fine-tuning"}


@dataclass
class RunContext:
    """Everything a phase runner needs: the resolved recipe, folders, robot, logger, seed."""

    recipe: Any  # resolved OmegaConf DictConfig
    run_dir: Path
    robot: Any  # c3po.robots.Robot
    logger: Any = None
    progress: bool = True
    results: dict[int, dict] = field(default_factory=dict)  # figures of the phases run so far

    @property
    def seed(self) -> int:
        return int(self.recipe.seed)

    def checkpoint_path(self, phase: int) -> Path:
        return self.run_dir / f"phase{phase}.pt"

    def fingerprint(self, phase: int) -> dict[str, Any]:
        """The recipe settings phase ``phase``'s result depends on (its own and earlier ones)."""
        from c3po.recipe import to_dict

        cfg = to_dict(self.recipe)
        out = {"robot": cfg["robot"], "data": cfg["data"], "seed": cfg["seed"]}
        for p in range(1, phase + 1):
            group = dict(cfg[f"phase{p}"])
            group.pop("num_threads", None)  # speed only, not the result
            out[f"phase{p}"] = group
        return out

    def save_phase(self, phase: int, state: dict, summary: dict) -> Path:
        """Write phase ``phase``'s final checkpoint, tagged with its fingerprint and figures."""
        from c3po.checkpoint import save_checkpoint
        from c3po.recipe import to_dict

        return save_checkpoint(
            self.checkpoint_path(phase),
            kind=f"phase{phase}",
            robot=self.robot.name,
            joint_names=list(self.robot.joint_names),
            recipe=to_dict(self.recipe),
            state=state,
            extra={"fingerprint": self.fingerprint(phase), "summary": summary},
        )


def phase_runner(phase: int) -> Callable[[RunContext], dict]:
    """The runner function of ``phase``; a clear error for phases not in this version."""
    if phase not in PHASE_RUNNERS:
        have = ", ".join(str(p) for p in sorted(PHASE_RUNNERS))
        raise C3POError(
            f"phase {phase} ({PHASE_TITLES.get(phase, '?')}) is not available yet in this "
            f"version of c3po (available: {have}); run with phases=[{have}]"
        )
    module, func = PHASE_RUNNERS[phase].split(":")
    return getattr(importlib.import_module(module), func)


def default_run_dir(recipe) -> Path:
    return Path("runs") / f"{recipe.name}-s{recipe.seed}"


def completed_phase(ctx: RunContext, phase: int) -> dict | None:
    """The stored figures of ``phase`` if its final checkpoint is valid for this recipe."""
    from c3po.checkpoint import load_checkpoint

    path = ctx.checkpoint_path(phase)
    if not path.is_file():
        return None
    try:
        ckpt = load_checkpoint(
            path, kind=f"phase{phase}", robot=ctx.robot.name, joint_names=ctx.robot.joint_names
        )
    except C3POError as exc:
        print(f"c3po: phase {phase}: not resuming from {path}: {exc}", file=sys.stderr)
        return None
    if ckpt.extra.get("fingerprint") != ctx.fingerprint(phase):
        print(
            f"c3po: phase {phase}: {path} was made with other settings; rerunning", file=sys.stderr
        )
        return None
    return dict(ckpt.extra.get("summary", {}))


def _prepare_run_dir(recipe) -> Path:
    run_dir = Path(recipe.run_dir) if recipe.run_dir else default_run_dir(recipe)
    if run_dir.exists() and not run_dir.is_dir():
        raise C3POError(f"run_dir {run_dir} exists and is not a folder")
    holds_run = (run_dir / "summary.json").exists() or any(run_dir.glob("phase*.pt"))
    if holds_run and not (recipe.resume or recipe.overwrite):
        raise C3POError(
            f"run_dir {run_dir} already holds a run; pass resume=true to continue it, "
            "overwrite=true to replace it, or another run_dir"
        )
    run_dir.mkdir(parents=True, exist_ok=True)
    return run_dir


def _tags(recipe) -> list[str]:
    p2 = recipe.phase2
    estimator = p2.estimator + (str(p2.n_steps) if p2.estimator == "mc" else "")
    return [
        f"robot:{recipe.robot}",
        f"ablation:{p2.reward_skeleton}_{p2.critic}",
        f"value:{estimator}",
    ]


def train(recipe, *, progress: bool = True, echo: bool = True) -> dict[str, Any]:
    """Run the phases of a resolved recipe; returns the summary also written to summary.json."""
    import torch

    from c3po.checkpoint import package_versions
    from c3po.loggers import make_logger
    from c3po.recipe import to_dict, to_yaml
    from c3po.robots import load_robot

    runners = {p: phase_runner(p) for p in recipe.phases}  # fail before any work is done
    if recipe.device != "cpu" and not torch.cuda.is_available():
        raise C3POError(f"recipe key 'device': {recipe.device!r} is not available here")
    if recipe.data and not Path(recipe.data).is_file():
        raise InputFileError(recipe.data, "prepared dataset not found (recipe key 'data')")
    robot = load_robot(recipe.robot)
    run_dir = _prepare_run_dir(recipe)
    text = to_yaml(recipe)
    if echo:
        print(
            f"# c3po train: resolved recipe (saved to {run_dir / 'recipe.yaml'})\n{text}",
            flush=True,
        )
    write_text(run_dir / "recipe.yaml", text)

    logger = make_logger(
        recipe.logger,
        run_dir,
        group=recipe.name,
        tags=_tags(recipe),
        config=to_dict(recipe),
        wandb_options=to_dict(recipe.wandb),
    )
    ctx = RunContext(recipe=recipe, run_dir=run_dir, robot=robot, logger=logger, progress=progress)
    summary: dict[str, Any] = {
        "recipe": recipe.name,
        "robot": robot.name,
        "joint_names": list(robot.joint_names),
        "run_dir": str(run_dir),
        "seed": int(recipe.seed),
        "versions": package_versions(),
        "phases": {},
    }
    start = time.perf_counter()
    try:
        _run_phases(ctx, runners, summary, echo)
    finally:
        if recipe.logger == "wandb" and logger is not None:
            logger.experiment.finish()
    summary["seconds"] = round(time.perf_counter() - start, 3)
    write_text(run_dir / "summary.json", json.dumps(summary, indent=2, sort_keys=True))
    return summary


def _run_phases(ctx: RunContext, runners: dict, summary: dict, echo: bool) -> None:
    import torch

    recipe, run_dir = ctx.recipe, ctx.run_dir
    for phase, run in runners.items():
        t0 = time.perf_counter()
        figures = completed_phase(ctx, phase) if recipe.resume else None
        skipped = figures is not None
        if skipped:
            if echo:
                print(f"phase {phase}: final checkpoint valid, skipped", flush=True)
        else:
            torch.manual_seed(ctx.seed + 1000 * phase)
            figures = run(ctx)
        ctx.results[phase] = figures
        summary["phases"][str(phase)] = {
            **figures,
            "checkpoint": str(ctx.checkpoint_path(phase)),
            "skipped": skipped,
            "seconds": round(time.perf_counter() - t0, 3),
        }
        write_text(run_dir / "summary.json", json.dumps(summary, indent=2, sort_keys=True))
