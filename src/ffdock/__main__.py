"""``python -m ffdock``: the same as the ``ffdock`` console script."""

import sys

from .cli import main

sys.exit(main())
