"""``python -m granular_clock``: the ``granular-clock`` command
([`granular_clock.cli.main`][granular_clock.cli.main])."""

import sys

from granular_clock.cli import main

if __name__ == "__main__":
    sys.exit(main())
