"""The ``bagwec`` command line: a thin layer over library functions.

Subcommands live in `bagwec.cli.commands` (one module each, listed in
`bagwec.cli.commands.COMMANDS`); modules that do not exist yet are skipped.
Errors in the input (`ScenarioError`, `ValueError`) print ``bagwec: error: <message>`` to
stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from bagwec import __version__
from bagwec.cli.commands import COMMANDS
from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["main", "build_parser", "add_scenario_argument", "print_json"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="bagwec", description="Submerged air-bag wave energy converter model.")
    parser.add_argument("--version", action="version", version=f"bagwec {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module_name = f"bagwec.cli.{name}"
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name == module_name:
                continue  # not written yet
            raise
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        status = func(args)
    except ValueError as exc:  # includes ScenarioError and FieldValueError
        print(f"bagwec: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: stop at once, no traceback, the shell's 128 + SIGINT
        print("bagwec: interrupted", file=sys.stderr)
        return 130
    return 0 if status is None else int(status)


if __name__ == "__main__":
    sys.exit(main())
