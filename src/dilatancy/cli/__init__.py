"""The command line of dilatancy (``dilatancy --help``): :func:`main` is the console script.

:mod:`dilatancy.cli.main` holds the subcommands by name and the exit statuses; each
subcommand is a module here (``steady`` for every flow of the registry, ``start_up``,
``sweep``, ``fit``, ``compare``, ``figures``, ``dem``) with ``add_arguments`` and ``run``;
:mod:`~dilatancy.cli.arguments` spells options and :mod:`~dilatancy.cli.messages` turns
the library's parameter names into them.  Only this package knows ``--option`` spellings.
"""

from dilatancy.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
