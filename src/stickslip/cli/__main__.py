"""``python -m stickslip.cli``: the same as the ``stickslip`` console script."""

import sys

from . import main

sys.exit(main())
