"""``c3po bench``: the performance figures of every area (modules of :mod:`c3po.bench`)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench", help="measure the performance figures (data, robots, phase 1, baselines)"
    )
    p.add_argument("--only", action="append", default=None, help="run only this area (repeatable)")
    p.add_argument("--quick", action="store_true", help="fewer repeats, smaller sizes")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from c3po.bench import available
    from c3po.cli import emit_json
    from c3po.errors import C3POError

    benches = available()
    wanted = args.only or list(benches)
    unknown = [a for a in wanted if a not in benches]
    if unknown:
        raise C3POError(
            f"--only: unknown benchmark area {unknown[0]!r} (have {', '.join(benches)})"
        )
    results = {}
    for area in wanted:
        figures = benches[area](quick=args.quick)
        results[area] = figures
        for key, value in figures.items():
            print(f"{area:>10}  {key:<40} {value:>14.4g}")
    if args.json:
        emit_json(results)
    return 0
