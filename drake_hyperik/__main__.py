"""``python -m drake_hyperik``: the ``hyperik`` command."""

import sys

from drake_hyperik.app._cli import main

sys.exit(main())
