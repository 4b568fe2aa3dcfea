"""The mean command of several runs' policies (an ensemble of seeds), scored by ``c3po compare``
on the frames it scores: whether averaging independently trained actors gains over each one
(docs/results.md, "The gated correction").

    python benchmarks/policy_mean.py RUN_DIR RUN_DIR [...] --robot nao [--data FILE]
        [--frames 12000]

Each run's policy runs its own solver, filter and correction on the stream; the method
``mean`` commands the mean of their commands. Prints ``c3po compare``'s table.
"""

from __future__ import annotations

import argparse
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--robot", required=True)
    parser.add_argument("--data", default=None, help="default: the synthetic test split")
    parser.add_argument("--frames", type=int, default=12000)
    args = parser.parse_args()
    if len(args.runs) < 2:
        parser.error("give at least two runs")

    import torch

    from c3po.baselines.base import Method
    from c3po.cli import main as cli
    from c3po.evaluate.methods import register_method
    from c3po.policies.deployed import policy_method

    class MeanOfPolicies(Method):
        name = "mean"

        def __init__(self, robot, members: list[Method]) -> None:
            super().__init__(robot)
            self.members = members
            self.sequential = any(m.sequential for m in members)

        def reset(self) -> None:
            for m in self.members:
                m.reset()

        def solve(self, skeletons: torch.Tensor) -> torch.Tensor:
            return torch.stack([m.solve(skeletons) for m in self.members]).mean(0)

    def mean(robot, run):
        return MeanOfPolicies(robot, [policy_method(r, robot) for r in args.runs])

    register_method("mean", mean, "the mean command of the runs' policies")
    cmd = ["compare", "--robot", args.robot, "--methods", "mean", "--frames", str(args.frames),
           "--no-contacts"]  # fmt: skip
    if args.data:
        cmd += ["--data", args.data]
    return cli(cmd)


if __name__ == "__main__":
    sys.exit(main())
