"""iropro: teach a simulated Baxter by demonstration, reuse what it learnt with a planner.

Each area of the project registers its own subcommands (a module exposing
``register(subparsers)``); a subcommand's handler returns the exit code. A
``UserInputError`` becomes one line on stderr and its exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from iropro_drake.errors import UserInputError

# Modules that add subcommands; each defines register(subparsers) -> None.
COMMAND_MODULES = (
    "iropro_drake.station.cli",
    "iropro_drake.camera.cli",
    "iropro_drake.planning.cli",
    "iropro_drake.workcell.cli",
    "iropro_drake.web.cli",
    "iropro_drake.evaluation.cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="iropro", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as error:
            if error.name != name:
                raise
            continue
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    try:
        return int(args.handler(args) or 0)
    except UserInputError as error:
        print(f"iropro {args.command}: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
