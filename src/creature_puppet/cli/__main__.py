"""``python -m creature_puppet.cli``: the ``creature-puppet`` command."""

import sys

from . import main

sys.exit(main())
