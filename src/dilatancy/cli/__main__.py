"""``python -m dilatancy.cli``: the ``dilatancy`` command."""

import sys

from dilatancy.cli import main

sys.exit(main())
