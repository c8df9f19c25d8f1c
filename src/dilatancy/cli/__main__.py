"""``python -m dilatancy.cli``: the ``dilatancy`` command."""

import sys

from dilatancy.cli.main import main

sys.exit(main())
