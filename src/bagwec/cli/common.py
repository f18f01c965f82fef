"""Helpers shared by the CLI subcommands: scenario argument, JSON output, figure files.

Every ``--plot`` option (``rao``, ``fit``, ``trajectory``) takes its file through
`plot_path`: an existing folder is an error, a name without a suffix gets ``.png``, an
unknown suffix is an error; the command then prints the path the figure was written to.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bagwec.config.jsonsafe import dumps

__all__ = ["add_scenario_argument", "print_json", "plot_path"]


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional ``scenario`` argument (a case TOML file) to a subcommand parser."""
    parser.add_argument("scenario", type=Path, metavar="SCENARIO",
                        help="case file, e.g. scenarios/case_M.toml")


def print_json(obj, file=None) -> None:
    """Print an object as indented strict JSON (`bagwec.config.jsonsafe.to_jsonable`: what
    is accepted; NaN and infinities print as null)."""
    print(dumps(obj, indent=2), file=sys.stdout if file is None else file)


def plot_path(value, option: str = "--plot") -> Path:
    """The figure file a ``--plot`` option writes, checked before anything is computed.

    Parameters
    ----------
    value : str or Path
        The option's value.
    option : str
        The option, for messages.

    Returns
    -------
    Path
        ``value``, with ``.png`` appended if it has no suffix.

    Raises
    ------
    ValueError
        If it is an existing folder or its suffix is not a format matplotlib writes.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    text = str(value)
    path = Path(text)
    if path.is_dir():
        raise ValueError(f"{option} = {text!r}: is an existing folder; give the figure file "
                         f"to write, e.g. {path / 'figure.png'}")
    if not path.suffix:
        path = Path(text.rstrip(".") + ".png")
    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in formats:
        raise ValueError(f"{option} = {text!r}: suffix {path.suffix!r} is not a figure format; "
                         f"must be one of {', '.join('.' + f for f in sorted(formats))} (none: "
                         ".png)")
    if path.is_dir():
        raise ValueError(f"{option} = {text!r}: {path} is an existing folder; give the figure "
                         "file to write")
    return path


def export_platforms(args) -> tuple:
    """The ``--platforms`` of ``export-fmu`` / ``export-ssp``, checked before any expensive
    work: ``--database`` only with ``--hydro bem``, every platform known and its compiler
    present. Raises ValueError naming the option."""
    if args.hydro not in (None, "bem") and args.database is not None:
        raise ValueError(f"--database: only with --hydro bem, got --hydro {args.hydro}")
    from bagwec.fmu.export import PLATFORMS, platform_compiler

    platforms = tuple(p.strip() for p in args.platforms.split(",") if p.strip())
    for p in platforms:
        if p not in PLATFORMS:
            raise ValueError(f"--platforms: {p!r} is not one of {', '.join(PLATFORMS)}")
        platform_compiler(p)  # a missing cross-compiler fails before the assembly
    return platforms
