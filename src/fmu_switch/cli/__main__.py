"""``python -m fmu_switch.cli``: the same as the ``fmu-switch`` command."""

import sys

from . import main

sys.exit(main())
