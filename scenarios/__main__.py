"""``python -m scenarios`` is the same as the ``testbed`` command."""

import sys

from .cli import main

sys.exit(main())
