"""``python -m c3po.pretrained``: build a pretrained policy file from a run, or list them.

``build RUN_DIR [--out FILE] [--frames N]`` writes the inference-only file of a finished
``c3po train`` run folder (default: this package's ``<robot>.pt``, the file ``c3po retarget``
and ``c3po stream`` use without ``--run``); ``list`` prints the shipped policies and their
figures. docs/retarget.md, "Pretrained policies".
"""

from __future__ import annotations

import argparse
import sys


def _parser() -> argparse.ArgumentParser:
    from c3po.pretrained import CHECK_FRAMES

    p = argparse.ArgumentParser(
        prog="python -m c3po.pretrained",
        description="Pretrained phase-2 policies shipped with c3po (docs/retarget.md).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser(
        "build",
        help="write the inference-only policy file of a finished run folder",
        description="Keep what the deployed policy needs from RUN_DIR's phase1.pt and "
        "phase2.pt (the VAEs, the actor, its observation statistics; no critic or optimiser), "
        "with the run's recipe and summary figures, and the policy's figures on the first "
        "--frames held-out frames.",
    )
    b.add_argument("run_dir", metavar="RUN_DIR", help="a finished c3po train run folder")
    b.add_argument("--out", default=None, metavar="FILE.pt",
                   help="the file to write (default: the package's <robot>.pt)")  # fmt: skip
    b.add_argument("--frames", type=int, default=CHECK_FRAMES, metavar="N",
                   help=f"held-out frames of the check figures (default {CHECK_FRAMES})")  # fmt: skip
    sub.add_parser("list", help="the shipped policies, their provenance and figures")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command; a :class:`~c3po.errors.C3POError` is one line on stderr, exit 2."""
    from c3po.errors import C3POError

    args = _parser().parse_args(argv)
    try:
        if args.command == "build":
            return _build(args)
        return _list()
    except C3POError as exc:
        print(f"c3po.pretrained: error: {exc}", file=sys.stderr)
        return 2


def _build(args: argparse.Namespace) -> int:
    from c3po.errors import C3POError
    from c3po.pretrained import build

    if args.frames < 1:
        raise C3POError(f"--frames: must be at least 1, got {args.frames}")
    out = build(args.run_dir, args.out, args.frames)
    from c3po.checkpoint import load_checkpoint

    check = load_checkpoint(out).extra["check"]
    clean = check["reached_clean"]
    print(
        f"{out}: {out.stat().st_size / 1e6:.2f} MB; on the first {check['frames']} held-out "
        f"frames: reached raw {check['reached_raw']:.4f}"
        + ("" if clean is None else f", clean {clean:.4f}")
        + f", commanded raw {check['commanded_raw']:.4f}"
    )
    return 0


def _list() -> int:
    from c3po.pretrained import available, describe, provenance

    names = available()
    if not names:
        print("no pretrained policy ships with this installation")
    for name in names:
        print(f"{name}: {describe(provenance(name))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
