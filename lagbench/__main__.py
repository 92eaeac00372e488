"""``python -m lagbench``: the same as the ``lagbench`` command."""

import sys

from .cli import main

# The guard matters: study workers are spawned processes, and spawn imports the parent's
# main module (this one, under ``python -m lagbench``) in every worker.
if __name__ == "__main__":
    sys.exit(main())
