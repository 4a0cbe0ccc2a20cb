"""``python -m aarwake.cli``: the ``aarwake`` command."""

import sys

from . import main

sys.exit(main())
