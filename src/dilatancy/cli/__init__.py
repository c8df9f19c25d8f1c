"""The command line of dilatancy (``dilatancy --help``): :func:`main` is the console script.

:mod:`dilatancy.cli.program` holds the subcommands by name and the exit statuses; each
subcommand is a module here (``steady`` for every flow of the registry, ``start_up``,
``sweep``, ``fit``, ``compare``, ``figures``, ``dem``) with ``add_arguments`` and ``run``;
:mod:`~dilatancy.cli.arguments` spells options and :mod:`~dilatancy.cli.messages` turns
the library's parameter names into them.  Only this package knows ``--option`` spellings.

This module imports nothing itself, so that Ctrl-C from the first moments of a command
(while its modules load) is the clean exit 130 of :func:`dilatancy.cli.program.main`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

__all__ = ["build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dilatancy`` console script; returns the exit status."""
    try:
        from dilatancy.cli.program import EXIT_INTERRUPTED
        from dilatancy.cli.program import main as run
    except KeyboardInterrupt:
        print("dilatancy: error: interrupted", file=sys.stderr)
        return 130
    try:
        return run(argv)
    except KeyboardInterrupt:  # between the handlers of run (its last statements)
        print("dilatancy: error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def build_parser(command: str | None = None) -> Any:
    """The argument parser (see :func:`dilatancy.cli.program.build_parser`)."""
    from dilatancy.cli.program import build_parser as build

    return build(command)
