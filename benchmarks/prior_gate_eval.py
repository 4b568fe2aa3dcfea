"""A run's solver-prior actor scored with another correction gate than it was trained with
(``phase2.model.prior_gate``, docs/phase2.md, "Gated correction"): what the gate alone does to a
trained actor, on the frames ``c3po compare`` scores.

    python benchmarks/prior_gate_eval.py RUN_DIR --robot nao --gate 1.5 --data FILE
        [--frames 12000] [--no-correction]

``--gate 0`` applies the correction always, ``--no-correction`` leaves the filtered solver
alone. Prints ``c3po compare``'s table for the method ``gated`` (reached and commanded poses).
"""

from __future__ import annotations

import argparse
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--robot", required=True)
    parser.add_argument("--gate", type=float, required=True, help="cm (0: ungated)")
    parser.add_argument("--data", required=True)
    parser.add_argument("--frames", type=int, default=12000)
    parser.add_argument("--no-correction", action="store_true")
    args = parser.parse_args()

    from c3po.cli import main as cli
    from c3po.evaluate.methods import register_method
    from c3po.policies.actor import PriorResidual
    from c3po.policies.deployed import policy_method

    def gated(robot, run):
        method = policy_method(run.path, robot)
        actors = [m for m in method.inference.modules() if isinstance(m, PriorResidual)]
        if not actors or actors[0].filter is None or not actors[0].filter.noise:
            raise SystemExit(f"{args.run}: not a filtered noise-input solver-prior actor")
        for actor in actors:
            actor.gate = args.gate
            actor.correction = not args.no_correction
        return method

    register_method("gated", gated, "the run's policy with the gate given", requires="phase2")
    return cli(["compare", "--robot", args.robot, "--run", args.run, "--methods", "gated",
                "--data", args.data, "--frames", str(args.frames), "--no-contacts"])  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
