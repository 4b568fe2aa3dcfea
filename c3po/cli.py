"""The ``c3po`` console script: dispatches to the subcommand modules in :mod:`c3po.commands`.

Contract (README.md, "A tour of the command line"): a subcommand that reports figures accepts
``--json`` and then prints exactly one JSON object as the last line of stdout
(:func:`c3po.commands.output.emit_json`); bad input exits with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from c3po import __version__
from c3po.commands import COMMANDS
from c3po.utils.errors import C3POError


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors follow the one-line ``c3po: error:`` contract."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(
            2, f"c3po: error: {self.prog}: {' '.join(message.split())} (see {self.prog} --help)\n"
        )


def build_parser() -> argparse.ArgumentParser:
    """The ``c3po`` parser with the subcommands of this build (see :mod:`c3po.commands`)."""
    parser = _Parser(
        prog="c3po", description="Human-to-robot motion retargeting with reinforcement learning."
    )
    parser.add_argument("--version", action="version", version=f"c3po {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"c3po.commands.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    # argparse ends a ``key=value ...`` positional list at the first option, so in
    # ``c3po train nao --no-progress seed=1`` the overrides after the option come back unparsed.
    if extra and isinstance(getattr(args, "overrides", None), list):
        if any(item.startswith("-") for item in extra):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.overrides.extend(extra)
    elif extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        status = args.func(args)
    except C3POError as exc:
        print(f"c3po: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("c3po: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stderr.close()
        return 0
    return int(status or 0)


if __name__ == "__main__":
    sys.exit(main())
