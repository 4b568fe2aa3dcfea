"""Tune the One Euro filter of the filtered baselines on the TRAINING scenes, per robot.

``python -m c3po.evaluate.tune_one_euro --robot nao --robot baxter --robot c3po --write``
runs a small grid of (``min_cutoff``, ``beta``) at ``d_cutoff`` 1 Hz for every base method that
applies to the robot (``analytic`` where it has a closed form, ``ik``), scores each by the mean
reward (paper Eq. 6-7) of the reached poses (servo) against the clean skeleton on the first
``--frames`` training frames in class-interleaved order, and with ``--write`` stores the best
setting (and the command that produced it) in the packaged ``one_euro.json`` that the
``analytic_1e`` / ``ik_1e`` registry entries read. The test split is never used.
"""

from __future__ import annotations

import argparse
import itertools
import json
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from c3po.baselines.one_euro import PARAMS_FILE, OneEuroMethod, OneEuroParams

#: The grid searched by default: cutoffs at rest (Hz) and speed gains (Hz per m/s).
MIN_CUTOFFS: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
BETAS: tuple[float, ...] = (0.0, 1.0, 3.0, 10.0, 30.0, 100.0)
D_CUTOFF = 1.0
#: Training frames scored per grid point by default.
TUNE_FRAMES = 1000


def base_methods(robot: Any) -> list[str]:
    """The base methods that have a filtered variant for ``robot``."""
    from c3po.baselines.analytic import has_closed_form

    return (["analytic"] if has_closed_form(robot) else []) + ["ik"]


def tune(
    robot: Any,
    method: str,
    stream: Any,
    min_cutoffs: Sequence[float] = MIN_CUTOFFS,
    betas: Sequence[float] = BETAS,
    d_cutoff: float = D_CUTOFF,
    sim: str = "servo",
) -> dict[str, Any]:
    """Grid search of the filter in front of the baseline ``method`` on ``stream`` (an
    :class:`~c3po.evaluate.protocol.EvalStream` with a clean skeleton).

    Returns the best ``min_cutoff``, ``beta``, ``d_cutoff``, its ``reward_clean``, the
    unfiltered method's ``unfiltered_reward_clean`` and every grid point (``grid``).
    """
    from c3po.baselines import make_method
    from c3po.evaluate.scoring import per_frame_reward, play, run_method
    from c3po.utils.errors import C3POError

    if stream.clean is None:
        raise C3POError("tune_one_euro: the data has no clean skeleton (synthetic data only)")

    def reward(m: Any) -> float:
        commands, _, _ = run_method(m, stream.raw, latency_frames=0)
        return float(per_frame_reward(robot, stream.clean, play(robot, commands, sim)).mean())

    grid = []
    for mc, beta in itertools.product(min_cutoffs, betas):
        params = OneEuroParams(float(mc), float(beta), float(d_cutoff))
        value = reward(OneEuroMethod(make_method(method, robot), params))
        grid.append({"min_cutoff": params.min_cutoff, "beta": params.beta, "reward_clean": value})
    best = max(grid, key=lambda g: g["reward_clean"])
    return {
        "min_cutoff": best["min_cutoff"],
        "beta": best["beta"],
        "d_cutoff": float(d_cutoff),
        "reward_clean": best["reward_clean"],
        "unfiltered_reward_clean": reward(make_method(method, robot)),
        "grid": grid,
    }


def tune_robots(
    robots: Sequence[str],
    frames: int = TUNE_FRAMES,
    data: str | None = None,
    sim: str = "servo",
    min_cutoffs: Sequence[float] = MIN_CUTOFFS,
    betas: Sequence[float] = BETAS,
) -> dict[str, dict[str, Any]]:
    """:func:`tune` for every base method of every robot on the first ``frames`` TRAINING
    frames of ``data`` (default: the embedded synthetic set)."""
    from c3po.evaluate.protocol import protocol_stream
    from c3po.robots import load_robot

    stream = protocol_stream(data, frames, split="train")
    out: dict[str, dict[str, Any]] = {}
    for name in robots:
        robot = load_robot(name)
        out[robot.name] = {
            method: tune(robot, method, stream, min_cutoffs, betas, sim=sim)
            for method in base_methods(robot)
        }
    return out


def write_table(results: dict[str, dict[str, Any]], command: str, frames: int, path: Path) -> None:
    """Merge ``results`` into the parameter file at ``path`` (grid points left out)."""
    table = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    robots = table.setdefault("robots", {})
    for robot, methods in results.items():
        entry = robots.setdefault(robot, {})
        for method, r in methods.items():
            entry[method] = {k: v for k, v in r.items() if k != "grid"}
    table["command"] = command
    table["split"] = "train"
    table["frames"] = frames
    table["objective"] = "mean reward (Eq. 6-7) of the reached poses (servo) vs the clean skeleton"
    path.write_text(json.dumps(table, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; prints one line per grid optimum."""
    p = argparse.ArgumentParser(prog="python -m c3po.evaluate.tune_one_euro", description=__doc__)
    p.add_argument("--robot", action="append", required=True, help="robot name (repeatable)")
    p.add_argument("--frames", type=int, default=TUNE_FRAMES, help="training frames per point")
    p.add_argument("--data", default=None, help="prepared dataset (default: embedded synthetic)")
    p.add_argument("--write", action="store_true", help=f"store the optima in {PARAMS_FILE}")
    args = p.parse_args(argv)
    results = tune_robots(args.robot, args.frames, args.data)
    for robot, methods in results.items():
        for method, r in methods.items():
            print(
                f"{robot} {method}_1e: min_cutoff {r['min_cutoff']:g} beta {r['beta']:g} "
                f"d_cutoff {r['d_cutoff']:g}: reward clean {r['reward_clean']:.4f} "
                f"(unfiltered {r['unfiltered_reward_clean']:.4f})"
            )
    if args.write:
        argv_text = " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
        command = f"python -m c3po.evaluate.tune_one_euro {argv_text}"
        path = Path(__file__).with_name(PARAMS_FILE)
        write_table(results, command, args.frames, path)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
