"""``python -m mjswim.cli``: the ``mjswim`` command."""

import sys

from . import main

sys.exit(main())
