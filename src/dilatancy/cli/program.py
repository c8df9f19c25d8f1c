"""The ``dilatancy`` command: its subcommands by name, the parser, and the exit statuses.

Every failure the user can cause (bad or missing option, value out of range, a solve
that does not converge) prints one line ``dilatancy: error: ...`` and exits non-zero,
without a traceback.  A subcommand's module (and numpy, xarray, LAMMPS...) is imported
only when that subcommand runs: ``dilatancy --version`` and ``--help`` start at once.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from importlib import import_module
from typing import NoReturn

from dilatancy.errors import DilatancyError, MissingParameterError
from dilatancy.flows.registry import FLOWS

__all__ = ["COMMANDS", "EXIT_FAILURE", "EXIT_INTERRUPTED", "EXIT_USAGE", "build_parser", "main"]

EXIT_USAGE = 2
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it

#: The subcommands: name -> (module with ``add_arguments(parser, name)`` and
#: ``run(args)``, one line of help).  Every flow of the registry is a subcommand.
COMMANDS: dict[str, tuple[str, str]] = {
    **{name: ("dilatancy.cli.steady", text) for name, (_, text) in FLOWS.items()},
    "start-up": (
        "dilatancy.cli.start_up",
        "unsteady plane shear from rest: dilation and relaxation to steady",
    ),
    "sweep": ("dilatancy.cli.sweep", "a flow over a grid of parameters, summarised"),
    "fit": ("dilatancy.cli.fit", "fit a flow's parameters to a measured profile"),
    "compare": (
        "dilatancy.cli.compare",
        "fit several models to one profile: chi2, AIC, BIC, table and figure",
    ),
    "dem": ("dilatancy.cli.dem", "DEM simulations with LAMMPS (the dem extra)"),
    "figures": ("dilatancy.cli.figures", "the model curves of figures 2 and 3 of the paper"),
    "plot": (
        "dilatancy.cli.plot",
        "draw a profile, sweep, start-up or Couette-cell file (.nc or .csv)",
    ),
    "couette-cell": (
        "dilatancy.cli.couette_cell",
        "the 2-D axisymmetric Couette cell under gravity (NGSolve: the fem extra)",
    ),
}


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are a single line (no usage block)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> object:
        # Python 3.11's argparse takes "--" (the end of options) as the value of an
        # option that needs one and hands it an empty list; refuse it as a missing value.
        if action.nargs is None and action.option_strings and arg_strings in ([], ["--"]):
            self.error(f"argument {'/'.join(action.option_strings)}: expected one argument")
        return super()._get_values(action, arg_strings)


class UsageError(Exception):
    """A command line argparse refuses (exit status 2)."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of the ``dilatancy`` command: every subcommand with its options,
    or, with ``command``, that one alone (the others listed, their modules not imported;
    ``""``: none, for ``--version`` and ``--help``)."""
    from dilatancy import __version__

    parser = OneLineParser(
        prog="dilatancy",
        description="Non-local critical-state model with dilatancy (Dsouza & Nott 2020).",
        allow_abbrev=False,
    )
    parser.add_argument(
        "--version", action="version", version=f"dilatancy {__version__}", help="print the version"
    )
    sub = parser.add_subparsers(
        dest="command",
        required=True,
        parser_class=OneLineParser,
        metavar="{" + ",".join(COMMANDS) + "}",
    )
    for name, (module, text) in COMMANDS.items():
        subparser = sub.add_parser(name, help=text, allow_abbrev=False)
        if command is None or name == command:
            import_module(module).add_arguments(subparser, name)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand named on the command line (None before it is known)."""
    for token in argv:
        if not token.startswith("-"):
            return token if token in COMMANDS else None
    return None


def _terminate(signum: int, frame: object) -> NoReturn:
    raise SystemExit(128 + signum)


def _error(message: str) -> None:
    from dilatancy.cli.messages import cli_message

    print(f"dilatancy: error: {cli_message(message)}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dilatancy`` console script; returns the exit status."""
    # SIGTERM unwinds like Ctrl-C, so a running LAMMPS child is stopped as well.
    signal.signal(signal.SIGTERM, _terminate)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(_command(argv) or "")
        try:
            args = parser.parse_args(argv)
        except UsageError as exc:
            _error(str(exc))
            return EXIT_USAGE
        import numpy as np

        # Floating-point overflow is not reported as numpy's warnings (several lines on
        # stderr): the solvers check that what they return is finite and say so.
        from dilatancy.conventions import set_command_line

        # The files the command writes record it (their NetCDF history).
        set_command_line(argv)
        try:
            with np.errstate(all="ignore"):
                import_module(COMMANDS[args.command][0]).run(args)
        finally:
            set_command_line(None)
    except MissingParameterError as exc:  # a malformed command line, as argparse's own
        _error(str(exc))
        return EXIT_USAGE
    except DilatancyError as exc:
        _error(str(exc))
        return EXIT_FAILURE
    except OSError as exc:  # a file the user named that cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"dilatancy: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        # Children (LAMMPS, workers) are stopped where they were started; finished work
        # (DEM segments, restart files) is kept for --resume.
        print("dilatancy: error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ImportError as exc:
        # Ctrl-C while an extension module initialises: numpy reports it as an ImportError
        # raised from the KeyboardInterrupt.
        if not isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            raise
        print("dilatancy: error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
