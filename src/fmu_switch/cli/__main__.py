"""``python -m fmu_switch.cli``: the same as the ``fmu-switch`` command."""

from . import run

if __name__ == "__main__":          # importing the module (a docs build, pkgutil) runs nothing
    run()
