"""``python -m flexarm``: the command line (see :mod:`flexarm.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
