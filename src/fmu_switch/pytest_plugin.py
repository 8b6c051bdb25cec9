"""pytest plugin of fmu_switch (registered through the ``pytest11`` entry point)."""
