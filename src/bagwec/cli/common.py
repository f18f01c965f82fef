"""Helpers shared by the CLI subcommands: scenario argument, JSON output."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bagwec.config.jsonsafe import dumps

__all__ = ["add_scenario_argument", "print_json"]


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional ``scenario`` argument (a case TOML file) to a subcommand parser."""
    parser.add_argument("scenario", type=Path, metavar="SCENARIO",
                        help="case file, e.g. scenarios/case_M.toml")


def print_json(obj, file=None) -> None:
    """Print an object as indented strict JSON (`bagwec.config.jsonsafe.to_jsonable`: what
    is accepted; NaN and infinities print as null)."""
    print(dumps(obj, indent=2), file=sys.stdout if file is None else file)
