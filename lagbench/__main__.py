"""``python -m lagbench``: the same as the ``lagbench`` command."""

import sys

from .cli import main

sys.exit(main())
