"""The ``bagwec`` command line: a thin layer over library functions, with one error boundary.

Subcommands live in `bagwec.cli.commands` (one module each, listed in
`bagwec.cli.commands.COMMANDS`); modules that do not exist yet are skipped.

`main` is the one place where failures become messages and exit statuses (`EPILOG`, also
shown by ``bagwec --help``); no command catches them itself:

- 2, bad input: a `ValueError` raised by bagwec's own checks (`ScenarioError`,
  `FieldValueError`, `PathError`, ...: the message names the file, the key or option, the
  value and what is accepted), or a path that cannot be read or written (`OSError` of a
  missing file, a folder, a permission, a read-only file system);
- 1, a failed stage: any other exception (a numerical failure, a `ValueError` from a library
  such as scipy, a compiler error), reported as ``<command>: stage '<stage>' failed:
  <type>: <message> (in <function>; ...)``; the stage is the pipeline stage of the library
  layer the command called into (`STAGES`). Commands return 1 themselves for a failed check
  (a validation row, a run stopped at a validity limit);
- 130: Ctrl-C (`KeyboardInterrupt` anywhere): ``bagwec: interrupted``;
- 141: standard output closed early (`BrokenPipeError`, e.g. ``bagwec rao --json | head``):
  no message, as a tool killed by SIGPIPE; stdout is pointed at /dev/null so that Python's
  final flush stays quiet too.

Every message is one line ``bagwec: error: ...`` on stderr and no traceback; the global
``--debug`` flag (before or after the command) prints the traceback first.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import re
import signal
import subprocess
import sys
import traceback
import warnings

from bagwec import __version__
from bagwec.cli.commands import COMMANDS
from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["main", "build_parser", "add_scenario_argument", "print_json", "EXIT_OK",
           "EXIT_FAILED", "EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE", "EPILOG",
           "STAGES", "describe_failure"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141

EPILOG = """\
exit status:
  0    success
  1    a check failed (a validation row, a run stopped at a validity limit) or a stage
       failed (a numerical failure: the message names the stage)
  2    bad input: a scenario file, key or value, an option, or a path that cannot be read
       or written (the message names it and what would be accepted)
  130  interrupted (Ctrl-C): "bagwec: interrupted"
  141  standard output closed early (a broken pipe, e.g. "bagwec rao --json ... | head"):
       no message, as a tool killed by SIGPIPE

Errors print one line "bagwec: error: ..." on stderr; --debug adds the traceback."""

#: Library layer (module prefix) -> the pipeline stage reported when it fails; the first
#: matching prefix wins.
STAGES = (
    ("bagwec.config", "configuration"),
    ("bagwec.statics", "statics"),
    ("bagwec.hydro", "hydrodynamics"),
    ("bagwec.frequency", "linear model"),
    ("bagwec.timedomain.radiation", "radiation fit"),
    ("bagwec.timedomain.vectorfit", "radiation fit"),
    ("bagwec.timedomain.spectral", "radiation fit"),
    ("bagwec.timedomain.integrate", "time domain"),
    ("bagwec.timedomain.codegen", "time domain (compiled)"),
    ("bagwec.timedomain.waves", "time domain"),
    ("bagwec.timedomain.rng", "time domain"),
    ("bagwec.timedomain", "nonlinear model"),
    ("bagwec.fmu", "FMU"),
    ("bagwec.validation", "validation"),
    ("bagwec.plotting", "plots"),
)
#: errno of an OSError that is a bad path (status 2) rather than a failure of the machine.
PATH_ERRNOS = {errno.ENOENT, errno.EISDIR, errno.ENOTDIR, errno.EACCES, errno.EPERM,
               errno.EEXIST, errno.EROFS, errno.ENAMETOOLONG, errno.ELOOP}
_FRONT = ("bagwec.cli", "bagwec.workflow")  # the layers that call into the stages


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="bagwec", description="Submerged air-bag wave energy converter model.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"bagwec {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="print the traceback of an error (also after the command)")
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
    for sub in subparsers.choices.values():
        sub.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                         help="print the traceback of an error")
    return parser


def _module_of(frame) -> str:
    return str(frame.f_globals.get("__name__", ""))


def _frames(exc: BaseException):
    """(module, function) of the traceback's frames, outermost first."""
    return [(_module_of(f), f.f_code.co_name) for f, _ in traceback.walk_tb(exc.__traceback__)]


def _raised_by_bagwec(exc: BaseException) -> bool:
    frames = _frames(exc)
    return bool(frames) and frames[-1][0].startswith("bagwec.")


def _stage(frames, command: str) -> tuple[str, str]:
    """(stage, innermost bagwec function) of a failure."""
    ours = [(m, f) for m, f in frames if m.startswith("bagwec.")]
    where = f"{ours[-1][0]}.{ours[-1][1]}" if ours else "bagwec"
    for module, _ in ours:  # the outermost library frame: the stage the command called
        if module.startswith(_FRONT):
            continue
        for prefix, stage in STAGES:
            if module == prefix or module.startswith(prefix + "."):
                return stage, where
    return command or "bagwec", where


def _one_line(text: str) -> str:
    return re.sub(r"\s*\n\s*", " ", str(text)).strip()


def describe_failure(exc: BaseException, command: str = "") -> tuple[int, str]:
    """The exit status and the one-line message of an exception reaching the CLI.

    See the module docstring for the rules.
    """
    if isinstance(exc, ValueError) and (_raised_by_bagwec(exc) or "bagwec" in
                                        type(exc).__module__):
        return EXIT_BAD_INPUT, _one_line(exc)
    if isinstance(exc, OSError) and exc.errno in PATH_ERRNOS:
        names = " -> ".join(str(n) for n in (exc.filename, exc.filename2) if n is not None)
        return EXIT_BAD_INPUT, _one_line(f"{names or 'a path'}: {exc.strerror or exc}")
    stage, where = _stage(_frames(exc), command)
    text = str(exc) or "(no message)"
    if isinstance(exc, subprocess.CalledProcessError) and exc.stderr:
        tail = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) \
            else str(exc.stderr)
        text += " " + " ".join(tail.strip().splitlines()[-3:])
    if isinstance(exc, MemoryError):
        text = f"out of memory {text}"
    prefix = f"{command}: " if command else ""
    return EXIT_FAILED, _one_line(f"{prefix}stage '{stage}' failed: {type(exc).__name__}: "
                                  f"{text} (in {where}; run with --debug for the traceback)")


def _quiet_stdout() -> None:
    """Point stdout at /dev/null after a broken pipe (Python's final flush would complain)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # not a real file (tests: captured)
        pass


class _SigintWatch:
    """Remember a SIGINT while main runs (then raise KeyboardInterrupt, as Python does).

    Ctrl-C inside a C extension does not always come out as a KeyboardInterrupt: CasADi's
    argument conversion turns it into ``NotImplementedError: Wrong number or type of
    arguments``, the interpreter into ``SystemError: ... returned a result with an exception
    set``. Whatever comes out after a SIGINT is the interrupt.
    """

    def __init__(self):
        self.seen = False
        self.previous = None

    def __enter__(self):
        try:
            self.previous = signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread: no handler, Python's own behaviour
            self.previous = None
        return self

    def _handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        return False


def _interrupted(exc: BaseException) -> bool:
    """A KeyboardInterrupt in the exception's chain (see `_SigintWatch`)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _close_progress_bars() -> None:
    """Close the tqdm bars an exception left open: their last redraw (at exit) would
    otherwise land after the message, and the message on the bar's line."""
    tqdm = sys.modules.get("tqdm")
    for bar in list(getattr(getattr(tqdm, "tqdm", None), "_instances", ())):
        try:
            bar.close()
        except Exception:  # a bar in a bad state must not hide the error  # noqa: BLE001
            pass


def _interrupt(args) -> int:
    _close_progress_bars()
    if getattr(args, "debug", False):
        traceback.print_exc()
    print("bagwec: interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (`EPILOG`: 0, 1, 2, 130 or 141)."""
    with _SigintWatch() as sigint:
        return _main(argv, sigint)


@contextlib.contextmanager
def command_line_warnings(debug: bool = False):
    """Warnings shown as ``bagwec: warning: MESSAGE`` on stderr (with the category when it
    is not a plain UserWarning), like the CLI's errors; with ``--debug`` Python's own
    format (file and line). Each distinct warning once per command, as Python's default."""
    def show(message, category, filename, lineno, file=None, line=None):
        stream = sys.stderr if file is None else file
        kind = "" if category is UserWarning else f" ({category.__name__})"
        try:
            print(f"bagwec: warning: {message}{kind}", file=stream)
        except (OSError, ValueError):  # a closed stream must not turn a warning into an error
            pass

    with warnings.catch_warnings():
        if not debug:
            warnings.showwarning = show
        yield


def _main(argv, sigint: _SigintWatch) -> int:
    args = None
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        func = getattr(args, "func", None)
        if func is None:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        with command_line_warnings(getattr(args, "debug", False)):
            status = func(args)
        sys.stdout.flush()
        return EXIT_OK if status is None else int(status)
    except KeyboardInterrupt:
        return _interrupt(args)
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except Exception as exc:
        if sigint.seen or _interrupted(exc):
            return _interrupt(args)
        _close_progress_bars()
        status, message = describe_failure(exc, getattr(args, "command", "") or "")
        if getattr(args, "debug", False):
            traceback.print_exc()
        print(f"bagwec: error: {message}", file=sys.stderr)
        return status


if __name__ == "__main__":
    sys.exit(main())
