"""``c3po bench``: measure the performance figures (throughput of each stage of the pipeline)."""

from __future__ import annotations

import argparse
import inspect

DESCRIPTION = (
    "Measure the performance figures of this machine, one area at a time: synthetic data "
    "generation, data preparation, robot kinematics and simulation, Phase-1 training, the "
    "Phase-2 environment and training, the baselines (analytic, IK, oracle) and the deployed "
    "policy's inference (latency at batch 1 and batched throughput: torch, the plain step "
    "function, torch.jit, the ONNX file under onnxruntime). Rates are medians over repeats, printed one figure per line; areas that are not "
    "part of this build are skipped. The figures are measurements, never test assertions; "
    "docs/baselines.md and docs/robots.md quote them."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``c3po bench`` to the subcommand parsers."""
    from c3po.bench import AREAS, ON_REQUEST

    p = subparsers.add_parser(
        "bench", help="measure the performance figures", description=DESCRIPTION
    )
    p.add_argument("--only", action="append", default=None, choices=AREAS, metavar="AREA",
                   help=f"run only this area (repeatable): {', '.join(AREAS)} "
                        f"({', '.join(ON_REQUEST)}: only when named)")  # fmt: skip
    p.add_argument("--quick", action="store_true", help="fewer repeats, smaller sizes")
    p.add_argument("--device", choices=("cpu", "cuda"), default=None,
                   help="where the areas that train networks put them (phase2: the networks, "
                        "loss and rollouts; the simulation stays on the CPU)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``c3po bench``: run the areas asked for, print each figure, then the JSON object."""
    from c3po.bench import ON_REQUEST, available
    from c3po.commands.output import emit_json
    from c3po.utils.errors import C3POError

    benches = available()
    wanted = args.only or [a for a in benches if a not in ON_REQUEST]
    missing = [a for a in wanted if a not in benches]
    if missing:
        raise C3POError(
            f"--only: benchmark area {missing[0]!r} is not part of this build "
            f"(have {', '.join(benches)})"
        )
    if args.device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise C3POError("--device cuda: CUDA is not available on this machine")
    results = {}
    for area in wanted:
        kwargs = {}
        if args.device is not None and "device" in inspect.signature(benches[area]).parameters:
            kwargs["device"] = args.device
        figures = benches[area](quick=args.quick, **kwargs)
        results[area] = figures
        for key, value in figures.items():
            print(f"{area:>10}  {key:<40} {value:>14.4g}")
    if args.json:
        emit_json(results)
    return 0
