"""A trained policy against the best baseline on synthetic and on real motion (docs/results.md,
"Real motion: the policy against the solvers").

    python benchmarks/generalisation.py --robot nao --run NAME=RUN_DIR [--run ...]
        [--sets DIR] [--out DIR] [--validation [--held-out [ACTOR]]]

For each run and each test set, ``c3po compare`` scores the run's policy (reached poses against
the clean motion, and the commanded ones); the baselines (analytic where the robot has the closed
form, IK, and there IK restarted from the closed form, ``ik_reseeded``) are scored once per robot
and set and kept in ``OUT``. The sets are those of
``benchmarks/real_motion.sh build SETS`` (HDM05 held-out actor, HDM05 held-out categories, CMU
dance; kinect and clean) and the embedded synthetic test split. ``--validation`` scores the
validation sets instead, the sets recipes are chosen on, so the test sets stay unseen while
choosing: ``hdm05_val_{kinect,clean}`` (actor mm's motion of the training classes; the default
mix trains on mm, so for its runs this column measures a training actor, and only runs on
``heldout/mix.npz`` below see mm as a new person) and ``workspace_{kinect,clean}`` (the
arm-workspace source's held-out performers: arm motion over the whole workspace, which the
default mix does not train on).
``--held-out`` adds ``heldout/categories_{kinect,clean}`` (``benchmarks/real_motion.sh heldout``):
for runs trained on ``heldout/mix.npz``, which holds neither actor mm nor those two categories,
so that every validation column is motion the run never saw. ``--held-out ACTOR`` (bd, bk or dg;
``benchmarks/real_motion.sh heldout SETS ACTOR``) scores runs trained on
``heldout_ACTOR/mix.npz`` on that actor instead of mm. Prints one Markdown table: policy
/ best baseline per set and condition, then each run's mean over the real-motion rows (the
figure a recipe change is chosen on: docs/results.md, "The gated correction").
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

TEST_SETS = ("hdm05_subjects", "hdm05_categories", "cmu_dance")
VALIDATION_SETS = ("hdm05_val", "workspace")
HELD_OUT_SETS = ("heldout/categories",)  # benchmarks/real_motion.sh heldout
CONDITIONS = ("kinect", "clean")
FRAMES = 12000


def compare(robot: str, data: str | None, methods: str, run: str | None = None,
            frames: int = FRAMES) -> dict:  # fmt: skip
    """``c3po compare``'s JSON for ``methods`` on ``data`` (None: the synthetic test split)."""
    cmd = ["c3po", "compare", "--robot", robot, "--methods", methods, "--frames", str(frames),
           "--no-contacts", "--no-progress", "--json"]  # fmt: skip
    if data is not None:
        cmd += ["--data", data]
    if run is not None:
        cmd += ["--run", run]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def cached(path: Path, make) -> dict:
    if path.is_file():
        return json.loads(path.read_text())
    result = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result))
    return result


def figures(result: dict, method: str) -> tuple[float, float]:
    """(reached, commanded) reward against the clean motion."""
    m = result["methods"][method]
    return m["reward"]["clean"]["mean"], m["commanded"]["reward"]["clean"]["mean"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", required=True)
    parser.add_argument("--run", action="append", default=[], metavar="NAME=RUN_DIR")
    parser.add_argument("--sets", default="runs/real-motion")
    parser.add_argument("--out", default="runs/generalisation")
    parser.add_argument("--validation", action="store_true")
    parser.add_argument("--held-out", nargs="?", const="mm", default=None, metavar="ACTOR",
                        help="with --validation: the held-out categories too (runs trained on "
                             "heldout/mix.npz); another ACTOR than mm: the sets of "
                             "heldout_ACTOR/, that actor's instead of mm's")  # fmt: skip
    parser.add_argument("--frames", type=int, default=FRAMES,
                        help=f"at most this many frames of a set (default {FRAMES:,})")  # fmt: skip
    parser.add_argument("--synthetic-data", default=None,
                        help="the synthetic set whose test split is scored (default: embedded)")  # fmt: skip
    args = parser.parse_args()
    robot, out, sets = args.robot, Path(args.out), Path(args.sets)
    from c3po.baselines.analytic import GEOMETRIES  # the robots with a closed-form solver

    baselines = "analytic,ik" if robot in GEOMETRIES else "ik"
    # scored and kept apart from the two above, so that earlier OUT folders stay valid
    extra = ("ik_reseeded",) if robot in GEOMETRIES else ()
    if args.synthetic_data is None:  # the embedded set, named: a run on a mix has its own split
        from c3po.data.default import default_dataset

        args.synthetic_data = str(default_dataset())
    rows = [("synthetic", "", args.synthetic_data)]
    names = VALIDATION_SETS if args.validation else TEST_SETS
    if args.held_out:
        if not args.validation:
            parser.error("--held-out: give --validation too")
        names += HELD_OUT_SETS
        if args.held_out != "mm":  # benchmarks/real_motion.sh heldout OUT ACTOR
            folder = f"heldout_{args.held_out}"
            names = tuple(f"{folder}/actor" if n == "hdm05_val" else n for n in names)
            names = tuple(n.replace("heldout/", f"{folder}/") for n in names)
    rows += [(s, c, str(sets / f"{s}_{c}.npz")) for s in names for c in CONDITIONS]
    runs = [r.split("=", 1) for r in args.run]
    head = "| test set | condition | frames | best baseline (reached / commanded) |"
    head += "".join(f" {name} (reached / commanded) |" for name, _ in runs)
    print(head)
    print("|---|---|---:|---:|" + "---:|" * len(runs))
    real: dict[str, list[float]] = {run_name: [] for run_name, _ in runs}
    for name, cond, data in rows:
        tag = (f"{name}_{cond}" if cond else name).replace("/", "_")
        base = cached(out / f"{robot}_{tag}_baselines.json",
                      lambda data=data: compare(robot, data, baselines, None, args.frames))  # fmt: skip
        for method in extra:
            more = cached(out / f"{robot}_{tag}_{method}.json",
                          lambda data=data, m=method: compare(robot, data, m, None,
                                                              args.frames))  # fmt: skip
            base["methods"].update(more["methods"])
        best = max(base["methods"], key=lambda m: figures(base, m)[0])
        b_reached, b_cmd = figures(base, best)
        cells = []
        for run_name, run_dir in runs:
            res = cached(out / f"{robot}_{tag}_{run_name}.json",
                         lambda data=data, run_dir=run_dir: compare(robot, data, "policy", run_dir,
                                                                    args.frames))  # fmt: skip
            p_reached, p_cmd = figures(res, "policy")
            if cond:
                real[run_name].append(p_reached)
            mark = "**" if p_reached >= b_reached else ""
            cells.append(f"{mark}{p_reached:.3f}{mark} / {p_cmd:.3f}")
        print(f"| {name} | {cond or '-'} | {base['frames']:,} | {best} {b_reached:.3f} / "
              f"{b_cmd:.3f} | " + " | ".join(cells) + " |", flush=True)  # fmt: skip
    for run_name, values in real.items():
        print(f"\n{run_name}: mean of the {len(values)} real-motion rows, reached "
              f"{sum(values) / len(values):.4f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
