"""``python -m symgait.cli``: the ``symgait`` command."""

import sys

from symgait.cli import main

sys.exit(main())
