"""``python -m fmu_switch.cli``: the same as the ``fmu-switch`` command."""

import sys

from . import main

if __name__ == "__main__":          # importing the module (a docs build, pkgutil) runs nothing
    sys.exit(main())
