"""``c3po reproduce fig5|table2``: the paper's ablation grid, trained and reported.

- **Fig. 5** (paper Sec. V-A): the four network variants, {raw, filtered} reward skeleton x
  {acyclic, cyclic} critic, per robot: the evaluation reward against the training frames
  (``phases.2.evals`` of each run's ``summary.json``), mean over seeds with a band of one
  population std across seeds.
- **Fig. 7** (paper Sec. V-C): phase-3 fine-tuning of one phase-2 run per robot with each
  phase-3 reward (latent, joint): the phase-3 reward on held-out taught frames, the phase-2
  evaluation reward (retention) and the wrist and head errors to the taught postures, against
  the fine-tuning frames.
- **Table II** (paper Sec. V-B): the value estimators {td0, gae, mc1, mc3, mc5} on the
  filtered, cyclic variant: the final policy's mean reward and population std on the held-out
  protocol frames, beside the paper's figures.

Both train through :mod:`c3po.train.grid` (the ``<robot>-paper`` recipes, the paper's configuration
written out in ``recipes/_paper.yaml``), so finished runs are skipped and ``train=False``
builds the figure or table from the runs already there. docs/reproduce.md has the commands.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from c3po.utils.atomic import write_text
from c3po.utils.errors import C3POError

EXPERIMENTS = ("fig5", "table2", "fig7")
#: The phase-3 rewards Fig. 7 compares: the paper's latent reward against the joint-space one
#: of its predecessor; ``unseen`` (beyond the paper) can be added with ``--rewards``.
FIG7_REWARDS = ("latent", "joint")
PAPER_ROBOTS = ("nao", "baxter", "c3po")  # the robots of Fig. 5 and Table II
ROBOTS = ("nao", "pepper", "baxter", "c3po")  # the robots with a <robot>-paper recipe
ABLATIONS = ("raw_acyclic", "raw_cyclic", "filtered_acyclic", "filtered_cyclic")
ESTIMATORS = ("td0", "gae", "mc1", "mc3", "mc5")
METRICS = ("filtered", "raw", "clean")
#: The estimator of the Fig. 5 runs: the paper configuration's, so that its filtered-cyclic
#: runs are Table II's gae runs (one training for both).
FIG5_VALUE = "gae"
#: Training frames between evaluations per budget (more points on the Fig. 5 curves than the
#: recipes' 100k; an evaluation-only option, so it never voids a finished run).
EVAL_EVERY = {"smoke": None, "quick": 20_000, "paper": 50_000}

#: Paper Table II: robot -> column -> (mean reward r-bar, population std sigma). Its "TD"
#: column (filtering; cyclic) is matched by our td0 (Eq. 3's one-step target) and by gae (what
#: the authors' code ran as "TD", docs/value_estimators.md); the paper has no Pepper row
#: (Pepper ran NAO's policy).
PAPER_TABLE2: dict[str, dict[str, tuple[float, float]]] = {
    "nao": {"td": (0.4463, 0.1578), "mc1": (0.5884, 0.1722), "mc3": (0.5911, 0.1725),
            "mc5": (0.5841, 0.1716)},
    "baxter": {"td": (0.2797, 0.1227), "mc1": (0.4574, 0.1633), "mc3": (0.4389, 0.1523),
               "mc5": (0.4535, 0.1647)},
    "c3po": {"td": (0.4207, 0.1543), "mc1": (0.4818, 0.1692), "mc3": (0.4969, 0.1769),
             "mc5": (0.4609, 0.1532)},
}  # fmt: skip
PAPER_COLUMN = {
    "td0": ("td", "TD (filtering; cyclic)"),
    "gae": ("td", "TD (filtering; cyclic)"),
    "mc1": ("mc1", "MC 1-step"),
    "mc3": ("mc3", "MC 3-steps"),
    "mc5": ("mc5", "MC 5-steps"),
}


@dataclass
class Run:
    """One run of an experiment: its robot, variant (ablation or estimator), seed, folder."""

    robot: str
    variant: str
    seed: int
    recipe: str
    overrides: list[str]
    run_dir: Path

    @property
    def done(self) -> bool:
        return (self.run_dir / "summary.json").is_file() and (self.run_dir / "phase2.pt").is_file()


@dataclass
class Plan:
    """The grid behind an experiment: recipes, sweep overrides and the runs they give."""

    experiment: str
    robots: list[str]
    recipes: list[str]
    overrides: list[str]
    runs: list[Run] = field(default_factory=list)


def check_options(experiment: str, robots: Sequence[str], seeds: int, metric: str) -> None:
    """One-line errors for the options of ``c3po reproduce``."""
    if experiment not in EXPERIMENTS:
        raise C3POError(f"experiment {experiment!r} is not one of {', '.join(EXPERIMENTS)}")
    for robot in robots:
        if robot not in ROBOTS:
            raise C3POError(f"--robot: {robot!r} is not one of {', '.join(ROBOTS)}")
    if seeds < 1:
        raise C3POError(f"--seeds: must be a positive number, got {seeds}")
    if metric not in METRICS:
        raise C3POError(f"--metric: {metric!r} is not one of {', '.join(METRICS)}")


def plan(
    experiment: str, robots: Sequence[str], budget: str, seeds: int, root: str | Path,
    extra: Sequence[str] = (),
) -> Plan:  # fmt: skip
    """The grid of ``experiment`` (``fig5`` or ``table2``) and its run folders under ``root``.

    ``extra``: further recipe overrides for every run (e.g. ``phase2.frames=4096``); they name
    the run folders too, so the same ``extra`` finds the same runs again.
    """
    from c3po.train.grid import expand, job_run_dir

    if experiment == "fig5":
        sweep = [f"ablation={','.join(ABLATIONS)}", f"value={FIG5_VALUE}"]
    else:
        sweep = ["ablation=filtered_cyclic", f"value={','.join(ESTIMATORS)}"]
    overrides = [f"budget={budget}", *sweep, f"seed={','.join(str(s) for s in range(seeds))}"]
    if EVAL_EVERY.get(budget):
        overrides.append(f"phase2.eval.every={EVAL_EVERY[budget]}")
    overrides += list(extra)
    recipes = [f"{robot}-paper" for robot in robots]
    out = Plan(experiment, list(robots), recipes, overrides)
    for recipe, job in expand(recipes, overrides):
        keys = dict(item.split("=", 1) for item in job)
        variant = keys["ablation"] if experiment == "fig5" else keys["value"]
        out.runs.append(
            Run(recipe.removesuffix("-paper"), variant, int(keys["seed"]), recipe, job,
                job_run_dir(recipe, job, root))
        )  # fmt: skip
    return out


def train_plan(p: Plan, root: str | Path, launcher: str = "basic", jobs: int | None = None) -> list:
    """Train the runs of ``p`` through the grid (finished ones are skipped)."""
    from c3po.train.grid import run_grid

    return run_grid(p.recipes, p.overrides, root, launcher=launcher, jobs=jobs)


def _summary(run: Run) -> dict[str, Any]:
    return json.loads((run.run_dir / "summary.json").read_text())


def _finished(p: Plan) -> list[Run]:
    done = [run for run in p.runs if run.done]
    if not done:
        raise C3POError(
            f"{p.experiment}: none of its {len(p.runs)} runs is finished (first: "
            f"{p.runs[0].run_dir}); train them (leave out --no-train) or pass the --root, "
            "--budget, --seeds and overrides they were trained with"
        )
    return done


# --------------------------------------------------------------------------------------------
# Fig. 5


def curves(p: Plan, metric: str = "filtered") -> dict[str, dict[str, dict[str, Any]]]:
    """robot -> ablation -> {frames, mean, std, seeds}: the evaluation curves of the finished
    runs, mean and population std over seeds (each seed's curve interpolated onto the first
    seed's evaluation frames, which are the same when the runs share a budget)."""
    import numpy as np

    key = f"eval/reward_{metric}"
    grouped: dict[tuple[str, str], list[Run]] = {}
    for run in _finished(p):
        grouped.setdefault((run.robot, run.variant), []).append(run)
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for (robot, ablation), runs in grouped.items():
        series = []
        for run in sorted(runs, key=lambda r: r.seed):
            evals = [e for e in _summary(run)["phases"]["2"]["evals"] if key in e]
            if evals:
                series.append(
                    (
                        np.array([e["frames"] for e in evals], float),
                        np.array([e[key] for e in evals]),
                    )
                )
        if not series:
            continue
        frames = series[0][0]
        ys = np.stack([np.interp(frames, x, y) for x, y in series])
        out.setdefault(robot, {})[ablation] = {
            "frames": frames.tolist(),
            "mean": ys.mean(0).tolist(),
            "std": ys.std(0).tolist(),
            "seeds": len(series),
        }
    return out


_STYLE = {
    "raw_acyclic": ("tab:gray", "raw; acyclic"),
    "raw_cyclic": ("tab:orange", "raw; cyclic"),
    "filtered_acyclic": ("tab:blue", "filtering; acyclic"),
    "filtered_cyclic": ("tab:red", "filtering; cyclic"),
}


def _frames_axis(ax: Any, label: str) -> None:
    """Label an x axis of frame counts, its ticks in thousands or millions (50k, 1M), so that
    six-digit ticks do not run into each other."""
    from matplotlib.ticker import FuncFormatter

    def short(value: float, _pos: int) -> str:
        for scale, unit in ((1e6, "M"), (1e3, "k")):
            if abs(value) >= scale:
                return f"{value / scale:g}{unit}"
        return f"{value:g}"

    ax.xaxis.set_major_formatter(FuncFormatter(short))
    ax.set_xlabel(label)


def plot_fig5(data: dict[str, dict[str, dict[str, Any]]], path: Path, metric: str) -> Path:
    """The Fig. 5 PNG: one panel per robot, one curve per ablation with its seed band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    robots = list(data)
    fig, axes = plt.subplots(
        1, len(robots), figsize=(max(5.5, 4.2 * len(robots)), 3.8), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    for ax, robot in zip(axes[0], robots, strict=True):
        for ablation in ABLATIONS:
            if ablation not in data[robot]:
                continue
            c = data[robot][ablation]
            x, m, s = (np.asarray(c[k]) for k in ("frames", "mean", "std"))
            color, label = _STYLE[ablation]
            ax.plot(x, m, color=color, label=f"{label} (n={c['seeds']})")
            ax.fill_between(x, m - s, m + s, color=color, alpha=0.2, linewidth=0)
        ax.set_title(robot)
        _frames_axis(ax, "training frames")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"evaluation reward, Eq. 6-7 ({metric})")
    axes[0][-1].legend(fontsize=8, loc="lower right")
    fig.suptitle("Paper Fig. 5 ablation: mean over seeds, band = 1 std", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------------------------
# Table II


def evaluate_run(run: Run, metric: str = "filtered") -> dict[str, float]:
    """The final policy of ``run`` on the held-out protocol frames with the run's evaluation
    settings: mean reward, population std and frame count against the ``metric`` skeleton."""
    from c3po.evaluate.session import compare_methods, open_session
    from c3po.train.recipe import load_recipe, phase_config

    p2 = phase_config(load_recipe(run.run_dir / "recipe.yaml"), 2)
    session = open_session(run=run.run_dir, frames=p2.eval.frames)
    result = compare_methods(
        ["policy"], session, sim=p2.env.sim, low_pass=p2.eval.lowpass, contacts=False
    )["policy"]
    stats = result["reward"][metric]
    if stats is None:
        raise C3POError(f"{run.run_dir}: no {metric!r} reward (the clean one needs synthetic data)")
    return {
        "mean": float(stats["mean"]),
        "std": float(stats["std"]),
        "frames": int(result["frames"]),
    }


def table(p: Plan, metric: str = "filtered") -> list[dict[str, Any]]:
    """Table II's rows: per robot and estimator, over the finished seeds, the mean reward
    (mean of the seeds' means), the population std of the per-frame rewards of all seeds
    pooled (the paper's sigma), the std of the seeds' means, and the paper's figures."""
    rows = []
    done = _finished(p)
    for robot in p.robots:
        for estimator in ESTIMATORS:
            runs = [r for r in done if r.robot == robot and r.variant == estimator]
            if not runs:
                continue
            stats = [evaluate_run(r, metric) for r in sorted(runs, key=lambda r: r.seed)]
            means = [s["mean"] for s in stats]
            mean = sum(means) / len(means)
            pooled = math.sqrt(
                sum(s["std"] ** 2 + (s["mean"] - mean) ** 2 for s in stats) / len(stats)
            )
            spread = math.sqrt(sum((m - mean) ** 2 for m in means) / len(means))
            column, title = PAPER_COLUMN[estimator]
            paper = PAPER_TABLE2.get(robot, {}).get(column)
            rows.append({
                "robot": robot, "estimator": estimator, "seeds": len(stats), "mean": mean,
                "std": pooled, "seed_std": spread, "frames": stats[0]["frames"],
                "paper_column": title if paper else None,
                "paper_mean": paper[0] if paper else None, "paper_std": paper[1] if paper else None,
                "runs": [str(r.run_dir) for r in runs],
            })  # fmt: skip
    return rows


def table_markdown(rows: Sequence[dict[str, Any]], metric: str, budget: str) -> str:
    """Table II as Markdown, ours beside the paper's."""

    def num(value: float | None) -> str:
        return "-" if value is None else f"{value:.4f}"

    lines = [
        f"Table II (paper Sec. V-B): filtering; cyclic, budget {budget}, reward of Eq. 6-7 "
        f"against the {metric} skeleton on the held-out frames. Ours: mean r-bar over seeds, "
        "sigma = population std of all frames of all seeds, and the std of the seeds' means.",
        "",
        "| robot | estimator | seeds | r-bar | sigma | seeds' std | paper column | paper r-bar | paper sigma |",
        "|---|---|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['robot']} | {r['estimator']} | {r['seeds']} | {num(r['mean'])} | "
            f"{num(r['std'])} | {num(r['seed_std'])} | {r['paper_column'] or '-'} | "
            f"{num(r['paper_mean'])} | {num(r['paper_std'])} |"
        )
    lines += [
        "",
        "The paper's TD column is matched by td0 (Eq. 3, the one-step target) and by gae (what "
        "the authors' code ran as TD); the paper has no Pepper row (Pepper ran NAO's policy).",
    ]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# The command's work


def reproduce(
    experiment: str, robots: Sequence[str] = PAPER_ROBOTS, budget: str = "quick", seeds: int = 3,
    out: str | Path = "runs/reproduce", root: str | Path | None = None, *, train: bool = True,
    launcher: str = "basic", jobs: int | None = None, metric: str = "filtered",
    extra: Sequence[str] = (), rewards: Sequence[str] = FIG7_REWARDS, recipe: str | None = None,
    run: str | Path | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Train (unless ``train=False``) and report ``experiment``; returns what it wrote.

    ``fig7`` (:func:`reproduce_fig7`) trains in-process, one robot after the other, and
    takes ``rewards`` and ``recipe``; the grid options do not apply to it.

    ``root`` (default ``<out>/runs``) holds the grid's runs. Writes ``<out>/fig5.png`` and
    ``fig5.json`` (the curves), or ``<out>/table2.md`` and ``table2.json`` (the rows).
    """
    from c3po.train.recipe import CHOICES

    robots = list(dict.fromkeys(robots)) or list(PAPER_ROBOTS)
    if experiment == "fig7":
        if budget not in CHOICES["budget"]:
            raise C3POError(f"--budget: {budget!r} is not one of {', '.join(CHOICES['budget'])}")
        return reproduce_fig7(robots, budget, out, train=train, extra=extra, rewards=rewards,
                              recipe=recipe, run=run)  # fmt: skip
    check_options(experiment, robots, seeds, metric)
    if budget not in CHOICES["budget"]:
        raise C3POError(f"--budget: {budget!r} is not one of {', '.join(CHOICES['budget'])}")
    out = Path(out)
    root = Path(root) if root is not None else out / "runs"
    p = plan(experiment, robots, budget, seeds, root, extra)
    failed = []
    if train:
        failed = [r.to_dict() for r in train_plan(p, root, launcher, jobs) if r.status == "failed"]
    result: dict[str, Any] = {
        "experiment": experiment, "robots": robots, "budget": budget, "seeds": seeds,
        "metric": metric, "root": str(root),
        "runs": len(p.runs), "finished": sum(r.done for r in p.runs), "failed": failed,
    }  # fmt: skip
    if experiment == "fig5":
        data = curves(p, metric)
        png = plot_fig5(data, out / "fig5.png", metric)
        write_text(out / "fig5.json", json.dumps({**result, "curves": data}, indent=2))
        result.update(png=str(png), data=str(out / "fig5.json"), curves=data)
    else:
        rows = table(p, metric)
        markdown = table_markdown(rows, metric, budget)
        write_text(out / "table2.md", markdown)
        write_text(out / "table2.json", json.dumps({**result, "rows": rows}, indent=2))
        result.update(table=str(out / "table2.md"), data=str(out / "table2.json"), rows=rows,
                      markdown=markdown)  # fmt: skip
    return result


# --------------------------------------------------------------------------------------------
# Fig. 7


#: (keys drawn solid then dashed, title) of each panel
FIG7_PANELS = (
    (("phase3/reward",), "phase-3 reward (held-out, Eq. 10)"),
    (("phase3/eval_reward_raw", "phase3/eval_reward_clean"),
     "phase-2 evaluation reward (raw; dashed: clean)"),
    (("phase3/wrist_deg",), "wrist error to the taught posture (deg)"),
    (("phase3/head_deg",), "head error to the taught posture (deg)"),
)  # fmt: skip


def reproduce_fig7(
    robots: Sequence[str], budget: str = "quick", out: str | Path = "runs/reproduce", *,
    train: bool = True, extra: Sequence[str] = (), rewards: Sequence[str] = FIG7_REWARDS,
    recipe: str | None = None, seed: int = 0, run: str | Path | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Paper Fig. 7 per robot: one phase-1/2 run (``<out>/fig7/<robot>/phase2``, the robot's
    recipe or ``recipe``; or the finished run folder ``run``, one robot), then one phase-3 run
    per reward on copies of it
    (``<out>/fig7/<robot>/<reward>``, sharing the taught postures). Finished runs are kept
    (``resume=true``). Writes ``<out>/fig7.png`` and ``fig7.json`` (every evaluation)."""
    from c3po.objectives import TEACHING_REWARDS
    from c3po.train.recipe import load_recipe
    from c3po.train.run import train as run_recipe

    bad = [r for r in rewards if r not in TEACHING_REWARDS]
    if bad or not rewards:
        raise C3POError(f"--rewards: expected some of {', '.join(TEACHING_REWARDS)}, got {bad}")
    out = Path(out)
    if run is not None and len(robots) != 1:
        raise C3POError("--run: give one --robot, the robot of that run")
    data: dict[str, dict[str, Any]] = {}
    for robot in robots:
        name = recipe or robot
        base = out / "fig7" / robot
        common = [f"budget={budget}", f"seed={seed}", "resume=true", *extra]
        phase2 = Path(run) if run is not None else base / "phase2"
        if run is not None and not (phase2 / "phase2.pt").is_file():
            raise C3POError(f"--run {phase2}: no phase2.pt there (a finished phase-2 run)")
        data[robot] = {"recipe": name, "runs": {}, "phase2_run": str(phase2)}
        if train and run is None:
            run_recipe(load_recipe(name, ["phases=[1,2]", f"run_dir={phase2}", *common]))
        for reward in rewards:
            run_dir = base / reward
            if train:
                _seed_phase3_run(phase2, run_dir, base)
                # the paper's comparison: each reward fine-tunes the whole actor, arms included
                run_recipe(load_recipe(name, ["phases=[3]", f"run_dir={run_dir}",
                                              f"phase3.reward={reward}", "phase3.keep_arms=false",
                                              *common]))  # fmt: skip
                gt = run_dir / "ground_truth.npz"
                if gt.is_file() and not (base / "ground_truth.npz").is_file():
                    shutil.copy(gt, base / "ground_truth.npz")
            summary = run_dir / "summary.json"
            if summary.is_file():
                phases = json.loads(summary.read_text()).get("phases", {})
                if "3" in phases:
                    data[robot]["runs"][reward] = phases["3"]
    png = plot_fig7(data, out / "fig7.png")
    result = {"experiment": "fig7", "robots": list(robots), "budget": budget,
              "rewards": list(rewards), "png": str(png), "data": str(out / "fig7.json"),
              "root": str(out / "fig7"), "runs": len(robots) * len(rewards),
              "finished": sum(len(d["runs"]) for d in data.values()), "failed": []}  # fmt: skip
    write_text(out / "fig7.json", json.dumps({**result, "robots_data": data}, indent=2))
    return {**result, "curves": data}


def _seed_phase3_run(phase2: Path, run_dir: Path, base: Path) -> None:
    """Start a phase-3 run folder from the phase-2 run (checkpoints, summary, and the taught
    postures once a first run made them)."""
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in ("phase1.pt", "phase2.pt", "summary.json"):
        if not (run_dir / name).exists():
            shutil.copy(phase2 / name, run_dir / name)
    for gt in (base / "ground_truth.npz", phase2 / "ground_truth.npz"):
        if gt.is_file() and not (run_dir / "ground_truth.npz").exists():
            shutil.copy(gt, run_dir / "ground_truth.npz")


def plot_fig7(data: dict[str, dict[str, Any]], path: Path) -> Path:
    """The Fig. 7 PNG: one row per robot, one panel per quantity of :data:`FIG7_PANELS`, one
    curve per phase-3 reward."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = list(data) or ["-"]
    fig, axes = plt.subplots(
        len(robots), len(FIG7_PANELS), figsize=(15, 3.2 * len(robots)), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    colors = {"latent": "tab:blue", "joint": "tab:red", "unseen": "tab:green"}
    for row, robot in zip(axes, robots, strict=True):
        runs = data.get(robot, {}).get("runs", {})
        for ax, (keys, title) in zip(row, FIG7_PANELS, strict=True):
            for reward, fig3 in runs.items():
                for key, style in zip(keys, ("-", "--"), strict=False):
                    points = [(e["frames"], e[key]) for e in fig3["evals"] if key in e]
                    if not points:
                        continue
                    x, y = zip(*points, strict=True)
                    label = f"{reward} reward" if style == "-" else None
                    ax.plot(x, y, style, marker=".", color=colors.get(reward), label=label)
            ax.set_title(f"{robot}: {title}", fontsize=9)
            _frames_axis(ax, "fine-tuning frames")
            ax.grid(alpha=0.3)
        row[0].legend(fontsize=8)
    fig.suptitle("Paper Fig. 7: fine-tuning by direct teaching, latent vs joint-space reward",
                 fontsize=10)  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
