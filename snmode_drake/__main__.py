"""Allow ``python -m snmode_drake``, same as the ``snmode`` console script."""

import sys

from snmode_drake.cli import main

if __name__ == "__main__":
    sys.exit(main())
