"""``c3po compare``: every method on the same test frames, one Markdown table, a noise plot."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from c3po.evaluate import EvalStream, RunInfo
    from c3po.robots import Robot

DEFAULT_SIGMAS = (0.0, 0.01, 0.02, 0.04, 0.08)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po compare`` to the subcommand parsers."""
    from c3po.commands.eval import add_protocol_arguments

    p = subparsers.add_parser(
        "compare", help="compare policy / analytic / IK / oracle on the same frames"
    )
    p.add_argument("--robot", default=None, metavar="NAME|PATH",
                   help="robot (default: the run's robot)")  # fmt: skip
    p.add_argument("--run", default=None, metavar="DIR",
                   help="a training run: adds its policy when it has one, and its phase-1 "
                   "filter for the filtered reward")  # fmt: skip
    p.add_argument("--methods", default=None, metavar="A,B,...",
                   help="methods to compare (default: policy if the run has one, analytic "
                   "where the robot has a closed form, ik, oracle)")  # fmt: skip
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write the noise-robustness plot (reward vs clean against extra noise)")  # fmt: skip
    p.add_argument("--noise", default=None, metavar="S1,S2,...",
                   help=f"noise levels in metres (default with --plot: "
                   f"{','.join(str(s) for s in DEFAULT_SIGMAS)})")  # fmt: skip
    p.add_argument("--noise-frames", type=int, default=1000,
                   help="frames per noise level (default 1000)")  # fmt: skip
    add_protocol_arguments(p)
    p.set_defaults(func=run)


def default_methods(robot: Robot, info: RunInfo | None) -> list[str]:
    """The policy (when the run has a loadable one), analytic (NAO, Pepper), ik and oracle."""
    from c3po.baselines.analytic import has_closed_form

    names = []
    if info is not None and info.phase2 is not None:
        try:
            from c3po.phase2 import policy_method  # noqa: F401
        except ImportError:
            print(
                f"note: {info.path}: phase-2 policy not available in this run; comparing baselines"
            )
        else:
            names.append("policy")
    if has_closed_form(robot):
        names.append("analytic")
    return names + ["ik", "oracle"]


def parse_sigmas(text: str | None) -> list[float]:
    """Noise levels (m) of ``--noise``; the defaults when it is not given."""
    from c3po.errors import C3POError

    if text is None:
        return list(DEFAULT_SIGMAS)
    try:
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise C3POError(f"--noise: not a comma-separated list of numbers: {text!r}") from None
    if not values or any(v < 0 or not math.isfinite(v) for v in values):
        raise C3POError(f"--noise: levels must be finite and >= 0, got {text!r}")
    return values


def run(args: argparse.Namespace) -> int:
    """``c3po compare``: the table, the noise sweep and plot on request, the JSON object."""
    from c3po.cli import emit_json
    from c3po.commands.eval import METHOD_CHOICES, evaluate_one, resolve
    from c3po.errors import C3POError

    if args.plot is not None and not args.plot.lower().endswith(".png"):
        raise C3POError(f"--plot: {args.plot}: expected a .png file name")
    # Check every option before the (slower) robot and data loading.
    sigmas = parse_sigmas(args.noise) if (args.plot or args.noise) else None
    if sigmas is not None and args.noise_frames < 1:
        raise C3POError(f"--noise-frames: must be at least 1, got {args.noise_frames}")
    names = None
    if args.methods is not None:
        names = [m.strip() for m in args.methods.split(",") if m.strip()]
        if not names:
            raise C3POError(f"--methods: no method named in {args.methods!r}")
        unknown = [m for m in names if m not in METHOD_CHOICES]
        if unknown:
            raise C3POError(
                f"--methods: unknown method {unknown[0]!r} (have {', '.join(METHOD_CHOICES)})"
            )
    robot, stream, info = resolve(args)
    if names is None:
        names = default_methods(robot, info)

    results = {}
    for name in names:
        results[name] = evaluate_one(name, robot, stream, info, args)
    table = markdown_table(results)
    print(table)
    out = {
        "robot": robot.name,
        "frames": len(stream),
        "mode": "kinematic" if args.kinematic else "servo",
        "low_pass": args.low_pass,
        "data": stream.source,
        "methods": results,
        "table": table,
    }
    if sigmas is not None:
        noise = noise_sweep(names, robot, stream, info, args, sigmas)
        out["noise"] = noise
        print()
        print(noise_table(noise))
        if args.plot:
            write_plot(noise, args.plot, robot.name)
            print(f"wrote {args.plot}")
    if args.json:
        emit_json(out)
    return 0


def markdown_table(results: dict) -> str:
    """One row per method: rewards of the reached and of the commanded poses, angle error,
    limit violations, self-collisions, smoothness and speed."""
    head = (
        "| method | raw | clean | filtered | commanded raw | commanded clean "
        "| angle err clean (deg) | limit viol. | self-coll. | acc rms (rad/s²) "
        "| frames/s | ms/frame |"
    )
    from c3po.commands.eval import format_stat

    def _pm(entry: dict[str, float] | None) -> str:
        return format_stat(entry, absent="-")

    rule = "|" + "|".join(["---"] + ["---:"] * 11) + "|"
    rows = [head, rule]
    for name, r in results.items():
        ang = r["angle_err_deg"].get("clean") or r["angle_err_deg"].get("raw")
        coll = r["self_collision"]
        cmd = r["commanded"]["reward"]
        rows.append(
            f"| {name} | {_pm(r['reward']['raw'])} | {_pm(r['reward']['clean'])} "
            f"| {_pm(r['reward']['filtered'])} | {_pm(cmd['raw'])} | {_pm(cmd['clean'])} "
            f"| {ang['mean']:.1f} | {r['limit_violations']['frames_frac']:.1%} "
            f"| {'-' if coll is None else format(coll['frames_frac'], '.1%')} "
            f"| {r['smoothness']['acc_rms']:.1f} | {r['fps']:.0f} | {r['latency_ms']:.2f} |"
        )
    return "\n".join(rows)


def noise_sweep(
    names: list[str],
    robot: Robot,
    stream: EvalStream,
    info: RunInfo | None,
    args: argparse.Namespace,
    sigmas: list[float],
) -> dict[str, Any]:
    """Reward against the clean skeleton (reached poses) per method as extra noise grows."""
    from c3po.commands.eval import make
    from c3po.errors import C3POError
    from c3po.evaluate import kinect_noise, per_frame_reward, play, run_method
    from c3po.metrics import low_pass

    base = stream.head(args.noise_frames)
    if base.clean is None:
        raise C3POError("noise sweep: the data has no clean skeleton to score against")
    mode = "kinematic" if args.kinematic else "servo"
    curves: dict[str, list[float]] = {name: [] for name in names}
    stds: dict[str, list[float]] = {name: [] for name in names}
    for k, sigma in enumerate(sigmas):
        noisy = kinect_noise(base.raw, sigma, seed=1000 + k)
        for name in names:
            method = make(name, robot, info)
            commands, _, _ = run_method(method, noisy, latency_frames=0)
            if args.low_pass is not None:
                commands = low_pass(commands, args.low_pass)
            reward = per_frame_reward(robot, base.clean, play(robot, commands, mode)).double()
            curves[name].append(float(reward.mean()))
            stds[name].append(float(reward.std(correction=0)))
    return {
        "sigmas_m": list(sigmas),
        "frames": len(base),
        "mode": mode,
        "reward_clean": curves,
        "reward_clean_std": stds,
        "noise_model": "Gaussian per joint in the torso frame; 1.5x at elbows, 2x wrists/hands",
    }


def noise_table(noise: dict) -> str:
    """Markdown table of the noise sweep: one row per method, one column per level."""
    sig = noise["sigmas_m"]
    head = "| method | " + " | ".join(f"σ={s * 100:g} cm" for s in sig) + " |"
    rule = "|" + "|".join(["---"] + ["---:"] * len(sig)) + "|"
    rows = [head, rule]
    for name, values in noise["reward_clean"].items():
        rows.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in values) + " |")
    return "\n".join(rows)


def write_plot(noise: dict, path: str, robot: str) -> None:
    """The noise-robustness figure, written atomically (temporary file, then rename)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from c3po.atomic import atomic_path

    sig_cm = [s * 100 for s in noise["sigmas_m"]]
    fig, ax = plt.subplots(figsize=(5.5, 3.8), dpi=120)
    for name, values in noise["reward_clean"].items():
        ax.plot(sig_cm, values, marker="o", label=name)
    ax.set_xlabel("extra per-joint noise σ (cm; 1.5x elbows, 2x wrists)")
    ax.set_ylabel("reward vs clean skeleton")
    ax.set_title(f"Noise robustness on {robot} ({noise['frames']} frames, {noise['mode']})")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)
