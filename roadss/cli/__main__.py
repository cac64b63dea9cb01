"""``python -m roadss.cli``: the ``roadss`` command."""

import sys

from roadss.cli import main

sys.exit(main())
